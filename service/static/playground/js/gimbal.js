// 3. Gimbal lock: three Euler sliders in a chosen sequence and frame. Each
// slider's arrow is the world axis it currently turns the box about (from
// POST /v1/apply); at a middle angle of ±90° (0° or 180° for proper Euler
// sequences) the first and third arrows line up and the API warns.

import { ApiError, convertMany, latestOnly, postJson } from "./api.js";
import { announce, el, formatNumber, formatValue, plainWords } from "./format.js";
import { RotationView } from "./view3d.js";

const HUB = { format: "quaternion", order: "wxyz" };
/** Each slider's colour, for its label and its arrow: dark enough for 4.5:1 contrast on white. */
const SLIDER_COLOURS = ["#b35400", "#8e44ad", "#0e7c66"];
const BASIS = { X: [1, 0, 0], Y: [0, 1, 0], Z: [0, 0, 1] };
/** |cos| of the angle between two axes above which they count as the same axis. */
const SAME_AXIS = 1 - 1e-9;

const isProper = (sequence) => sequence[0] === sequence[2];

/**
 * The partial rotations whose images of the sequence's basis axes are the
 * sliders' world axes. Intrinsic R = Ra Rb Rc: slider 1 turns about a, slider 2
 * about Ra b, slider 3 about Ra Rb c. Extrinsic R = Rc Rb Ra: slider 3 about c,
 * slider 2 about Rc b, slider 1 about Rc Rb a.
 */
function partialAngles([a0, a1, a2], frame) {
  return frame === "intrinsic" ? [[0, 0, 0], [a0, 0, 0], [a0, a1, 0]] : [[0, a1, a2], [0, 0, a2], [0, 0, 0]];
}

export function setupGimbal(catalogue) {
  const euler = catalogue.formats.find((f) => f.name === "euler");
  const sequenceSelect = document.getElementById("gimbal-sequence");
  const frameSelect = document.getElementById("gimbal-frame");
  sequenceSelect.replaceChildren(...euler.conventions.sequence.values.map((v) => el("option", { value: v, textContent: v, selected: v === "ZYX" })));
  frameSelect.replaceChildren(...euler.conventions.frame.values.map((v) => el("option", { value: v, textContent: v, selected: v === "intrinsic" })));
  const notice = document.getElementById("gimbal-notice");
  const warning = document.getElementById("gimbal-warning");
  const table = document.getElementById("gimbal-axes");
  const section = document.getElementById("gimbal");
  const view = new RotationView(document.getElementById("gimbal-3d"));
  view.setBodies([{}]);

  const sliders = [0, 1, 2].map((i) => {
    const range = el("input", { type: "range", step: 1, value: [30, 20, 40][i], "data-slider": i });
    const number = el("output", { textContent: "" });
    const name = el("span", { className: "slider-name" });
    name.style.color = SLIDER_COLOURS[i];
    range.addEventListener("input", () => update());
    return { range, number, name, node: el("label", { className: "slider" }, name, range, number) };
  });
  document.getElementById("gimbal-sliders").replaceChildren(...sliders.map((s) => s.node));
  const snaps = document.getElementById("gimbal-snaps");

  function configure() {
    const sequence = sequenceSelect.value;
    const proper = isProper(sequence);
    sliders.forEach((s, i) => {
      const [min, max] = i === 1 ? (proper ? [0, 180] : [-90, 90]) : [-180, 180];
      s.range.min = String(min);
      s.range.max = String(max);
      s.range.value = String(Math.min(max, Math.max(min, Number(s.range.value))));
      s.name.textContent = `angles[${i}] about ${sequence[i]}`;
    });
    snaps.replaceChildren(...(proper ? [0, 60, 180] : [-90, 30, 90]).map((value) => {
      const button = el("button", { type: "button", textContent: `middle = ${value}°`, "data-snap": value });
      button.addEventListener("click", () => { sliders[1].range.value = String(value); update(); });
      return button;
    }));
  }

  const run = latestOnly(async (angles, sequence, frame) => {
    const conventions = { sequence, frame, unit: "deg" };
    const rotation = { format: "euler", angles, ...conventions };
    const [converted, applied] = await Promise.all([
      convertMany(rotation, [HUB, { format: "euler", ...conventions }]),
      postJson("/v1/apply", {
        rotation: { format: "euler", angles: partialAngles(angles, frame), ...conventions },
        vectors: [...sequence].map((axis) => BASIS[axis]),
      }),
    ]);
    return [...converted.results, applied];
  });

  async function update() {
    const sequence = sequenceSelect.value;
    const frame = frameSelect.value;
    const angles = sliders.map((s) => Number(s.range.value));
    sliders.forEach((s, i) => { s.number.textContent = `${angles[i]}°`; });
    section.dataset.state = "pending";
    let answer;
    try {
      answer = await run(angles, sequence, frame);
    } catch (error) {
      if (!(error instanceof ApiError)) throw error;
      warning.hidden = false;
      warning.textContent = plainWords(error.message);
      return;
    }
    if (!answer) return;
    const [hub, readBack, applied] = answer.result;
    const axes = applied.vectors;
    view.setQuaternions([hub.rotation.quaternion]);
    view.setArrows(axes.map((direction, i) => ({ direction, colour: SLIDER_COLOURS[i], text: String(i + 1) })));

    const cosine = Math.abs(axes[0].reduce((sum, x, k) => sum + x * axes[2][k], 0));
    const locked = cosine > SAME_AXIS;
    table.replaceChildren(el("tr", {}, ["slider", "turns about world axis", ""].map((text) => el("th", { textContent: text }))),
      ...axes.map((axis, i) => el("tr", { "data-slider": i, "data-same-axis": locked && i !== 1 ? "true" : "false" },
        el("td", { textContent: `${i + 1}: angles[${i}] about ${sequence[i]}` }),
        el("td", { textContent: formatValue(axis) }),
        el("td", { textContent: locked && i !== 1 ? `same axis as slider ${i === 0 ? 3 : 1}` : "" }))));
    notice.hidden = !locked;
    notice.textContent = locked
      ? `Gimbal lock: sliders 1 and 3 now turn the box about the same axis ${formatValue(axes[0])}`
        + ` (${axes[0].every((x, k) => Math.abs(x - axes[2][k]) < 1e-6) ? "same" : "opposite"} sense). `
        + "Only their sum or difference matters; one degree of freedom is gone."
      : "";
    const lock = readBack.warnings.filter((w) => w.code === "gimbal_lock");
    warning.hidden = lock.length === 0;
    warning.textContent = lock.length
      ? `API: ${lock.map((w) => plainWords(w.message).replace(/\.?$/, ".")).join(" ")} It reads these angles back as ${formatValue(readBack.rotation.angles)}.`
      : "";
    section.dataset.state = locked ? "locked" : "free";
    announce(locked ? notice.textContent : `Euler ${sequence} ${frame} (${angles.join(", ")}) degrees: no gimbal lock`);
    section.dataset.angles = angles.map(formatNumber).join(",");
  }

  sequenceSelect.addEventListener("change", () => { configure(); update(); });
  frameSelect.addEventListener("change", update);
  configure();
  update();
  return { view };
}
