// 2. Interpolation: keyframes, several methods played side by side or overlaid,
// and each method's angular speed against t. Samples come from POST
// /v1/interpolate; the speed from POST /v1/distance between consecutive samples.

import { ApiError, convert, postJson } from "./api.js";
import { el, formatValue } from "./format.js";
import { RotationForm, showIn } from "./forms.js";
import { drawPlot } from "./plot.js";
import { RotationView } from "./view3d.js";

const HUB = { format: "quaternion", order: "wxyz" };
const COLOURS = {
  slerp: "#1f6fb4", nlerp: "#e8800c", nlerp_blow: "#2a9d3a", lerp_euler: "#d62728",
  lerp_matrix: "#8e5cc4", squad: "#8c564b", spline: "#d84ea8", bezier: "#139fb0",
};

/** The lerp spaces: keyframes are converted there first (unless already in it), since lerp works on their values. */
const LERP_SPACES = {
  lerp_euler: {
    label: { 3: "lerp of Euler angles", 2: "lerp of the angle" },
    target: (first, dimension) => dimension === 3
      ? (first.format === "euler" ? first : { format: "euler", sequence: "ZYX", frame: "intrinsic", unit: "deg" })
      : (first.format === "angle_2d" ? first : { format: "angle_2d", unit: "deg" }),
  },
  lerp_matrix: {
    label: { 3: "lerp of matrices", 2: "lerp of matrices" },
    target: (first, dimension) => {
      const format = dimension === 3 ? "matrix" : "matrix_2d";
      return first.format === format ? first : { format, convention: "column_vectors" };
    },
  },
};

/** The methods the API lists, with lerp split into its Euler (or angle) and matrix spaces. */
function methodVariants(catalogue) {
  return catalogue.interpolation_methods.flatMap((method) => method === "lerp"
    ? Object.keys(LERP_SPACES).map((id) => ({ id, method, space: LERP_SPACES[id] }))
    : [{ id: method, method }]);
}

const euler = (angles) => ({ format: "euler", angles, sequence: "ZYX", frame: "intrinsic", unit: "deg" });
const PRESETS = [
  {
    id: "angle-wrap", label: "30° → 390° in 2D",
    note: "390° is 30°: the API wraps the angle step of lerp, so no method spins round. Every speed is 0.",
    keyframes: [[0, { format: "angle_2d", angle: 30, unit: "deg" }], [1, { format: "angle_2d", angle: 390, unit: "deg" }]],
    methods: ["lerp_euler", "lerp_matrix", "slerp", "nlerp"],
  },
  {
    id: "euler-lerp", label: "(0, 90, 0) → (90, 45, 90) Euler ZYX",
    note: "Halfway, lerp of the Euler angles gives (45, 67.5, 45); the true midpoint, 22.5° from each key, is "
      + "(90, 67.5, 90). Euler lerp leaves the great circle (its trail bends away) and its speed is not constant.",
    keyframes: [[0, euler([0, 90, 0])], [1, euler([90, 45, 90])]],
    methods: ["slerp", "nlerp", "nlerp_blow", "lerp_euler", "lerp_matrix"],
  },
  {
    id: "matrix-lerp", label: "−90° → +90° matrix lerp",
    note: "Lerping the matrices of −90° and +90° passes through the zero matrix at t = 0.5, which no "
      + "orthonormalisation can turn into a rotation: the API refuses it with a 422, shown below. nlerp of "
      + "unit complex numbers 180° apart meets zero too. Lerp of the angle and slerp pass through 0°.",
    keyframes: [[0, { format: "matrix_2d", matrix: [[0, 1], [-1, 0]], convention: "column_vectors" }],
      [1, { format: "matrix_2d", matrix: [[0, -1], [1, 0]], convention: "column_vectors" }]],
    methods: ["lerp_matrix", "lerp_euler", "slerp", "nlerp"],
  },
  {
    id: "blow", label: "nlerp vs Blow: 0° → 160°",
    note: "nlerp speeds up in the middle; Blow's correction of t flattens its speed almost to slerp's constant.",
    keyframes: [[0, { format: "axis_angle", axis: [0, 0, 1], angle: 0, unit: "deg" }],
      [1, { format: "axis_angle", axis: [0.57735027, 0.57735027, 0.57735027], angle: 160, unit: "deg" }]],
    methods: ["slerp", "nlerp", "nlerp_blow"],
  },
  {
    id: "four-keys", label: "Four keyframes: squad, spline, bezier",
    note: "Piecewise slerp jumps in speed at every keyframe; squad and the spline are smooth through them. "
      + "Bezier uses the keyframes as control points, so it passes only through the first and last.",
    keyframes: [[0, euler([0, 0, 0])], [1, euler([90, 0, 0])], [2, euler([90, 60, 0])], [3, euler([160, 60, 80])]],
    methods: ["slerp", "squad", "spline", "bezier"],
  },
];

export function setupInterpolation(catalogue) {
  const section = document.getElementById("interpolation");
  const view = new RotationView(document.getElementById("interp-3d"));
  const plotCanvas = document.getElementById("interp-plot");
  const labels = document.getElementById("interp-labels");
  const results = document.getElementById("interp-results");
  const slider = document.getElementById("interp-t");
  const tValue = document.getElementById("interp-t-value");
  const layout = document.getElementById("interp-layout");
  const variants = methodVariants(catalogue);
  const rows = [];
  let shown = []; // results of the last play that have samples
  let animation = null;

  // Keyframe rows: a time and a full rotation form each.
  const list = document.getElementById("interp-keyframes");
  function addRow(time, rotation) {
    const timeInput = el("input", { type: "text", inputMode: "decimal", size: 5, value: String(time), "aria-label": "time" });
    const timeError = el("p", { className: "error field-error", hidden: true });
    const formRoot = el("div", { className: "rotation-form" });
    const remove = el("button", { type: "button", className: "small", textContent: "remove", title: "Remove this keyframe" });
    const node = el("div", { className: "keyframe" },
      el("div", { className: "row" }, el("label", {}, "time ", timeInput), remove), timeError, formRoot);
    const form = new RotationForm(formRoot, catalogue, { onFormatChange: (_, previous) => showIn(form, previous) });
    const row = { node, timeInput, timeError, form };
    row.form.setRotation(rotation);
    remove.addEventListener("click", () => {
      if (rows.length <= 2) return;
      rows.splice(rows.indexOf(row), 1);
      node.remove();
    });
    rows.push(row);
    list.append(node);
  }
  document.getElementById("interp-add").addEventListener("click", () => {
    const last = rows[rows.length - 1];
    addRow(Number(last.timeInput.value) + 1 || rows.length, last.form.rotation());
  });

  // Method checkboxes, from the catalogue.
  const checks = Object.fromEntries(variants.map((v) => [v.id, el("input", { type: "checkbox", value: v.id, "data-method": v.id })]));
  const methodLabels = {};
  document.getElementById("interp-methods").replaceChildren(...variants.map((v) => {
    methodLabels[v.id] = el("span", { textContent: v.id });
    const swatch = el("span", { className: "swatch" });
    swatch.style.background = COLOURS[v.id] || "#555";
    return el("label", { className: "method" }, checks[v.id], swatch, methodLabels[v.id]);
  }));
  const dimension = () => rows[0].form.dimension;
  const labelOf = (v) => (v.space ? v.space.label[dimension()] : v.id);
  const relabel = () => variants.forEach((v) => { methodLabels[v.id].textContent = labelOf(v); });

  function loadPreset(preset) {
    rows.splice(0).forEach((row) => row.node.remove());
    preset.keyframes.forEach(([time, rotation]) => addRow(time, rotation));
    for (const [id, check] of Object.entries(checks)) check.checked = preset.methods.includes(id);
    document.getElementById("interp-note").textContent = preset.note;
    play();
  }
  const presetBar = document.getElementById("interp-presets");
  for (const preset of PRESETS) {
    const button = el("button", { type: "button", textContent: preset.label, "data-preset": preset.id });
    button.addEventListener("click", () => loadPreset(preset));
    presetBar.append(button);
  }

  /** Keyframes as the API wants them, optionally converted into a lerp space. */
  async function keyframes(space) {
    const given = rows.map((row) => {
      const text = row.timeInput.value.trim();
      return { time: text !== "" && Number.isFinite(Number(text)) ? Number(text) : text, rotation: row.form.rotation() };
    });
    if (!space) return given;
    const first = rows[0].form;
    const target = space.target({ format: first.format, ...first.conventions }, first.dimension);
    return Promise.all(given.map(async (k) => {
      const same = Object.entries(target).every(([name, value]) => k.rotation[name] === value);
      return same ? k : { time: k.time, rotation: (await convert(k.rotation, target)).rotation };
    }));
  }
  const catalogueFields = Object.fromEntries(catalogue.formats.map((f) => [f.name, f.fields]));

  async function runMethod(variant, samples, path) {
    try {
      const body = { keyframes: await keyframes(variant.space), method: variant.method, samples, path, to: HUB };
      const answer = await postJson("/v1/interpolate", body);
      const times = answer.times;
      const quaternions = answer.rotations.quaternion;
      const distance = await postJson("/v1/distance", {
        a: { format: "quaternion", quaternion: quaternions.slice(0, -1) },
        b: { format: "quaternion", quaternion: quaternions.slice(1) },
        unit: "deg",
      });
      const speeds = [distance.angle].flat().map((angle, i) => [(times[i] + times[i + 1]) / 2, angle / (times[i + 1] - times[i])]);
      const middle = Math.round((quaternions.length - 1) / 2);
      const first = rows[0].form;
      const at = await convert({ format: "quaternion", quaternion: quaternions[middle] }, { format: first.format, ...first.conventions });
      return { variant, times, quaternions, speeds, middle: { t: times[middle], rotation: at.rotation }, warnings: answer.warnings };
    } catch (error) {
      if (!(error instanceof ApiError)) throw error;
      return { variant, error };
    }
  }

  function showKeyframeErrors(outcomes) {
    rows.forEach((row) => { row.form.clearErrors(); row.timeError.hidden = true; });
    for (const outcome of outcomes) {
      for (const error of outcome.error?.errors || []) {
        const [body, keyframesKey, index, part] = error.loc || [];
        if (body !== "body" || keyframesKey !== "keyframes" || !rows[index]) continue;
        if (part === "time") {
          rows[index].timeError.hidden = false;
          rows[index].timeError.textContent = error.message;
        } else if (part === "rotation" && !outcome.variant.space) {
          rows[index].form.showErrors([error], ["body", "keyframes", index, "rotation"]);
        }
      }
    }
  }

  function showResults(outcomes) {
    const head = el("tr", {}, ["", "method", "result", "speed (deg per unit t)", "halfway"].map((text) => el("th", { textContent: text })));
    results.replaceChildren(head, ...outcomes.map((outcome) => {
      const swatch = el("span", { className: "swatch" });
      swatch.style.background = COLOURS[outcome.variant.id];
      const row = el("tr", { "data-method": outcome.variant.id, "data-ok": outcome.error ? "false" : "true" },
        el("td", {}, swatch), el("td", { textContent: labelOf(outcome.variant) }));
      if (outcome.error) {
        row.append(el("td", { colSpan: 3 }, el("span", { className: "error method-error", textContent: outcome.error.message })));
      } else {
        const speeds = outcome.speeds.map((p) => p[1]);
        const field = Object.keys(catalogueFields[outcome.middle.rotation.format])
          .map((name) => `${name} = ${formatValue(outcome.middle.rotation[name])}`).join(", ");
        row.append(el("td", { textContent: `${outcome.quaternions.length} samples${outcome.warnings.length ? "; " + outcome.warnings.map((w) => w.message).join(" ") : ""}` }),
          el("td", { textContent: `${formatValue(Math.min(...speeds))} to ${formatValue(Math.max(...speeds))}` }),
          el("td", { textContent: `t = ${formatValue(outcome.middle.t)}: ${field}` }));
      }
      return row;
    }));
  }

  function redrawPlot(cursor) {
    drawPlot(plotCanvas, shown.map((o) => ({ label: labelOf(o.variant), colour: COLOURS[o.variant.id], points: o.speeds })),
      { xLabel: "t", yLabel: "angular speed (deg / unit t)", cursor });
  }

  function placeBodies() {
    const overlay = layout.value === "overlay";
    view.setLayout(layout.value);
    view.setBodies(shown.map((o) => ({ tint: COLOURS[o.variant.id], translucent: overlay })))
      .forEach((body, i) => body.setTrail(shown[i].quaternions));
    const cells = view.cells();
    labels.replaceChildren(...shown.map((o, i) => {
      const [column, row, columns, rows] = cells[Math.min(i, cells.length - 1)];
      const tag = el("span", { className: "viewport-label", textContent: labelOf(o.variant) });
      tag.style.color = COLOURS[o.variant.id];
      tag.style.left = `${(column / columns) * 100}%`;
      tag.style.top = cells.length > 1 ? `${(row / rows) * 100}%` : `${i * 1.35}em`;
      return tag;
    }));
  }

  /** Show sample `k` of every method (the nearest to the slider's t). */
  function showSample(fraction) {
    if (!shown.length) return;
    const times = shown[0].times;
    const t = times[0] + fraction * (times[times.length - 1] - times[0]);
    view.setQuaternions(shown.map((o) => o.quaternions[Math.round(fraction * (o.quaternions.length - 1))]));
    slider.value = String(Math.round(fraction * 1000));
    tValue.textContent = t.toFixed(3);
    redrawPlot(t);
  }

  async function play() {
    cancelAnimationFrame(animation);
    section.dataset.state = "running";
    relabel();
    const samples = Number(document.getElementById("interp-samples").value) || 101;
    const path = document.getElementById("interp-path").value;
    const selected = variants.filter((v) => checks[v.id].checked);
    const outcomes = await Promise.all(selected.map((v) => runMethod(v, samples, path)));
    showKeyframeErrors(outcomes);
    showResults(outcomes);
    shown = outcomes.filter((o) => !o.error);
    placeBodies();
    redrawPlot();
    if (!shown.length) {
      section.dataset.state = "done";
      return;
    }
    const duration = Number(document.getElementById("interp-duration").value);
    const start = performance.now();
    const step = (now) => {
      const fraction = Math.min(1, (now - start) / duration);
      showSample(fraction);
      if (fraction < 1) animation = requestAnimationFrame(step);
      else section.dataset.state = "done";
    };
    animation = requestAnimationFrame(step);
  }

  document.getElementById("interp-play").addEventListener("click", play);
  slider.addEventListener("input", () => { cancelAnimationFrame(animation); showSample(Number(slider.value) / 1000); });
  layout.addEventListener("change", () => { placeBodies(); showSample(Number(slider.value) / 1000); });
  new ResizeObserver(() => redrawPlot(shown.length ? Number(tValue.textContent) : undefined)).observe(plotCanvas);

  // Start with the talk's Euler example loaded, not yet played.
  PRESETS[1].keyframes.forEach(([time, rotation]) => addRow(time, rotation));
  for (const [id, check] of Object.entries(checks)) check.checked = PRESETS[1].methods.includes(id);
  document.getElementById("interp-note").textContent = PRESETS[1].note;
  relabel();
  return { view, play };
}
