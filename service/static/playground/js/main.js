// The playground's entry point: fetch the catalogue, build the views, and
// switch between them with tabs (and the URL's #hash).

import { getJson } from "./api.js";
import { setupConverter } from "./converter.js";
import { setupFrames } from "./frames.js";
import { setupGimbal } from "./gimbal.js";
import { setupInterpolation } from "./interpolation.js";
import { setupPlane } from "./plane.js";
import { setupSkinning } from "./skinning.js";
import { setupTabs } from "./tabs.js";

/**
 * The views, in tab order. A view is a <section id=...> in index.html and a
 * setup function given the GET /v1/formats body; adding one is a row here.
 */
const VIEWS = [
  { id: "converter", label: "Converter", setup: setupConverter },
  { id: "interpolation", label: "Interpolation", setup: setupInterpolation },
  { id: "gimbal", label: "Gimbal lock", setup: setupGimbal },
  { id: "plane", label: "2D", setup: setupPlane },
  { id: "frames", label: "Frames", setup: setupFrames },
  { id: "skinning", label: "Skinning", setup: setupSkinning },
];

async function main() {
  setupTabs(document.getElementById("tabs"), VIEWS);
  let catalogue;
  try {
    catalogue = await getJson("/v1/formats");
  } catch (error) {
    const slot = document.getElementById("boot-error");
    slot.hidden = false;
    slot.textContent = `Could not read GET /v1/formats: ${error.message}`;
    return;
  }
  for (const view of VIEWS) view.setup(catalogue);
  document.body.dataset.ready = "true";
}

main();
