// The playground's entry point: fetch the catalogue, build the four views, and
// switch between them with the URL's #hash.

import { getJson } from "./api.js";
import { setupConverter } from "./converter.js";
import { setupGimbal } from "./gimbal.js";
import { setupInterpolation } from "./interpolation.js";
import { setupPlane } from "./plane.js";

const VIEWS = ["converter", "interpolation", "gimbal", "plane"];

function showView() {
  const wanted = location.hash.slice(1);
  const current = VIEWS.includes(wanted) ? wanted : VIEWS[0];
  for (const name of VIEWS) {
    document.getElementById(name).hidden = name !== current;
    const tab = document.querySelector(`nav [data-view="${name}"]`);
    tab.setAttribute("aria-selected", String(name === current));
  }
  document.body.dataset.currentView = current;
}

async function main() {
  window.addEventListener("hashchange", showView);
  showView();
  let catalogue;
  try {
    catalogue = await getJson("/v1/formats");
  } catch (error) {
    const slot = document.getElementById("boot-error");
    slot.hidden = false;
    slot.textContent = `Could not read GET /v1/formats: ${error.message}`;
    return;
  }
  setupConverter(catalogue);
  setupInterpolation(catalogue);
  setupGimbal(catalogue);
  setupPlane();
  document.body.dataset.ready = "true";
}

main();
