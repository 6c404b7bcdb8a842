// 5. Frames: one physical rotation seen in two ecosystems' frames. Pick a
// preset A (the input's: its quaternion order and frame) and a preset B; the
// same box is drawn twice, each time with one frame's axes, and the numbers of
// both frames sit side by side. Every number comes from the API: each edit is
// one POST /v1/convert-many (the quaternions and Euler angles of both presets,
// and the box for the drawing) and one POST /v1/change-frame (the point and
// the change of basis); each frame's axes are a POST /v1/change-frame of the
// three unit vectors, once per preset.

import { ApiError, convertMany, latestOnly, postJson } from "./api.js";
import { announce, el, formatValue, plainWords } from "./format.js";
import { AXIS_COLOURS, RotationView } from "./view3d.js";

/** The drawing's frame: the 3D views' world is x forward, y left, z up (the camera's up is +z). */
const DRAWN = { format: "quaternion", order: "wxyz", axes: "FLU" };
const START = { a: "unity", b: "ros", quaternion: [0, 0.7071068, 0, 0.7071068], point: [1, 2, 3] };
const UNIT_VECTORS = [[1, 0, 0], [0, 1, 0], [0, 0, 1]];
const ARROW_COLOURS = [AXIS_COLOURS.X, AXIS_COLOURS.Y, AXIS_COLOURS.Z];
const DEBOUNCE_MS = 60;

/** The text of an input as a number when it is one; otherwise the raw text, for the API to refuse. */
function readNumber(input) {
  const text = input.value.trim();
  const number = Number(text);
  return text !== "" && Number.isFinite(number) ? number : text;
}

function numberInputs(root, labels, onInput) {
  const inputs = labels.map((text) => el("input", {
    type: "text", inputmode: "decimal", "aria-label": text, "aria-describedby": "frames-error",
  }));
  inputs.forEach((input) => input.addEventListener("input", onInput));
  root.replaceChildren(...inputs.map((input, i) => el("label", {}, labels[i].split(" ").pop(), input)));
  return inputs;
}

export function setupFrames(catalogue) {
  const presets = Object.fromEntries(catalogue.presets.map((p) => [p.name, p]));
  const letters = catalogue.frame_letters;
  const selects = { a: document.getElementById("frames-a"), b: document.getElementById("frames-b") };
  for (const [side, select] of Object.entries(selects)) {
    select.replaceChildren(...catalogue.presets.map((p) =>
      el("option", { value: p.name, textContent: p.name, selected: p.name === START[side] })));
  }
  const views = {
    a: new RotationView(document.getElementById("frames-a-3d"), { triad: false }),
    b: new RotationView(document.getElementById("frames-b-3d"), { triad: false }),
  };
  Object.values(views).forEach((view) => view.setBodies([{}]));
  const error = document.getElementById("frames-error");
  const section = document.getElementById("frames");
  const point = numberInputs(document.getElementById("frames-point"), ["point x", "point y", "point z"], () => schedule());
  let quaternion = [];
  let shownA = START.a; // the preset the input's numbers are in

  const preset = (side) => presets[selects[side].value];

  /** The quaternion inputs, labelled in preset A's order (xyzw or wxyz). */
  function quaternionInputs(values) {
    const order = preset("a").conventions.order;
    quaternion = numberInputs(document.getElementById("frames-quaternion"), [...order].map((c) => `quaternion ${c}`),
      () => schedule());
    quaternion.forEach((input, i) => { input.value = String(values[i]); });
  }

  const rotation = () => ({ format: "quaternion", quaternion: quaternion.map(readNumber), preset: selects.a.value });
  const targets = (side) => [
    { format: "quaternion", preset: preset(side).name },
    ...("sequence" in preset(side).conventions ? [{ format: "euler", preset: preset(side).name }] : []),
  ];

  // Each preset's axes in the drawing's frame, asked once: change-frame of the unit vectors.
  const axes = new Map();
  function axesOf(name) {
    if (!axes.has(name)) {
      axes.set(name, postJson("/v1/change-frame", {
        rotation: { format: "rotation_vector", rotation_vector: [0, 0, 0], preset: name },
        vectors: UNIT_VECTORS,
        to: { format: "rotation_vector", axes: DRAWN.axes },
      }).then((body) => body.vectors));
    }
    return axes.get(name);
  }

  const run = latestOnly(async (input, a, b, p) => Promise.all([
    convertMany(input, [DRAWN, ...targets("a"), ...targets("b")]),
    postJson("/v1/change-frame", { rotation: input, points: [p], to: { format: "quaternion", preset: b } }),
    axesOf(a),
    axesOf(b),
  ]));

  /** Mark the inputs the API's errors name: one component where its loc gives an index, else the whole field. */
  function showErrors(errors) {
    const wrong = (name, i) => errors.some((e) => {
      const at = e.loc.indexOf(name);
      if (at < 0) return false;
      const index = e.loc[at + (name === "points" ? 2 : 1)]; // points: [point, component]
      return typeof index !== "number" || index === i;
    });
    quaternion.forEach((input, i) => input.setAttribute("aria-invalid", String(wrong("quaternion", i))));
    point.forEach((input, i) => input.setAttribute("aria-invalid", String(wrong("points", i))));
    error.hidden = false;
    error.textContent = plainWords(errors.map((e) => e.message).join("\n"));
  }

  function describe(side, frameAxes) {
    const p = preset(side);
    const frame = p.conventions.axes;
    const directions = [...frame].map((letter, i) => `+${"xyz"[i]} ${letters[letter]}`).join(", ");
    document.getElementById(`frames-${side}-caption`).textContent =
      `${p.name}: ${frame}, ${p.handedness}-handed (${directions})`;
    const view = views[side];
    view.setArrows(frameAxes.map((direction, i) =>
      ({ direction, colour: ARROW_COLOURS[i], text: `+${"xyz"[i]}`, length: 2.0 })));
    view.canvas.dataset.axes = JSON.stringify(frameAxes);
  }

  function cell(side, row, value) {
    document.querySelector(`#frames-numbers [data-side=${side}][data-row=${row}]`).textContent = value;
  }

  function fill(side, results, movedPoint) {
    const p = preset(side);
    const [q, euler] = results;
    document.querySelector(`#frames-numbers th[data-side=${side}]`).textContent = `${side.toUpperCase()}: ${p.name}`;
    cell(side, "frame", `${p.conventions.axes} (${p.handedness}-handed)`);
    cell(side, "quaternion", `${p.conventions.order} = ${formatValue(q.rotation.quaternion)}`);
    cell(side, "euler", euler
      ? `${euler.rotation.sequence} ${euler.rotation.frame}${euler.rotation.signs ? ` signs ${euler.rotation.signs}` : ""}, `
        + `${euler.rotation.unit} = ${formatValue(euler.rotation.angles)}`
      : `none: ${p.name} has no default Euler sequence`);
    cell(side, "point", formatValue(movedPoint));
  }

  async function update() {
    const input = rotation();
    const p = point.map(readNumber);
    let answer;
    try {
      answer = await run(input, selects.a.value, selects.b.value, p);
    } catch (failure) {
      if (!(failure instanceof ApiError)) throw failure;
      showErrors(failure.errors);
      document.getElementById("frames-numbers").classList.add("stale");
      section.dataset.state = "error";
      announce(`Frames not converted: ${plainWords(failure.errors.map((e) => e.message).join("; "))}`);
      return;
    }
    if (!answer) return;
    const [many, changed, axesA, axesB] = answer.result;
    error.hidden = true;
    [...quaternion, ...point].forEach((node) => node.setAttribute("aria-invalid", "false"));
    const [drawn, ...rest] = many.results;
    const countA = targets("a").length;
    Object.values(views).forEach((view) => view.setQuaternions([drawn.rotation.quaternion]));
    describe("a", axesA);
    describe("b", axesB);
    fill("a", rest.slice(0, countA), p);
    fill("b", rest.slice(countA), changed.points[0]);
    document.getElementById("frames-basis").textContent = formatValue(changed.change_of_basis);
    document.getElementById("frames-numbers").classList.remove("stale");
    section.dataset.state = "ok";
    announce(`${selects.a.value} to ${selects.b.value}: quaternion ${formatValue(rest[countA].rotation.quaternion)}, `
      + `point ${formatValue(changed.points[0])}`);
  }

  let timer = null;
  function schedule() {
    clearTimeout(timer);
    section.dataset.state = "pending";
    document.getElementById("frames-numbers").classList.add("stale");
    timer = setTimeout(update, DEBOUNCE_MS);
  }

  // A new preset A keeps the physical rotation and point: the API re-expresses the input in it.
  selects.a.addEventListener("change", async () => {
    section.dataset.state = "pending";
    const before = { ...rotation(), preset: shownA };
    let moved = null;
    try {
      moved = await postJson("/v1/change-frame", {
        rotation: before, points: [point.map(readNumber)], to: { format: "quaternion", preset: selects.a.value },
      });
    } catch (failure) {
      if (!(failure instanceof ApiError)) throw failure;
    }
    shownA = selects.a.value;
    // Input the API refused stays as typed (in the new order's boxes), for the update to show its error.
    quaternionInputs(moved ? moved.rotation.quaternion : before.quaternion);
    if (moved) moved.points[0].forEach((value, i) => { point[i].value = String(value); });
    schedule();
  });
  selects.b.addEventListener("change", () => schedule());

  quaternionInputs(START.quaternion);
  START.point.forEach((value, i) => { point[i].value = String(value); });
  schedule();
}
