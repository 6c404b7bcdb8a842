// 2. Interpolation: keyframes, several methods played side by side or overlaid,
// and each method's angular speed against t. Samples come from POST
// /v1/interpolate; the speed from POST /v1/distance between consecutive samples.
// Every edit recomputes (debounced); until the new results arrive the old ones
// are marked stale. The keyframes are checked once (a two-sample slerp) before
// the methods run, so an error in them is shown at its field, once.

import { ApiError, convert, postJson } from "./api.js";
import { announce, el, formatValue, plainWords } from "./format.js";
import { DEGREES_HINT, RotationForm, showIn } from "./forms.js";
import { drawPlot } from "./plot.js";
import { RotationView } from "./view3d.js";

const HUB = { format: "quaternion", order: "wxyz" };
const RECOMPUTE_MS = 300;
/** Warnings about the keyframes as given: shown at each keyframe's form, not on every method's row. */
const INPUT_WARNINGS = new Set([DEGREES_HINT, "normalized"]);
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
    const form = new RotationForm(formRoot, catalogue, {
      onInput: () => edited(),
      onFormatChange: async (_, previous) => { stale(); await showIn(form, previous); edited(); },
    });
    const row = { node, timeInput, timeError, form };
    row.form.setRotation(rotation);
    timeInput.addEventListener("input", () => edited());
    remove.addEventListener("click", () => {
      if (rows.length <= 2) return;
      rows.splice(rows.indexOf(row), 1);
      node.remove();
      edited();
    });
    rows.push(row);
    list.append(node);
  }
  document.getElementById("interp-add").addEventListener("click", () => {
    const last = rows[rows.length - 1];
    addRow(Number(last.timeInput.value) + 1 || rows.length, last.form.rotation());
    edited();
  });

  // Method checkboxes, from the catalogue.
  const checks = Object.fromEntries(variants.map((v) => [v.id, el("input", { type: "checkbox", value: v.id, "data-method": v.id })]));
  const methodLabels = {};
  document.getElementById("interp-methods").replaceChildren(...variants.map((v) => {
    methodLabels[v.id] = el("span", { textContent: v.id });
    checks[v.id].addEventListener("change", () => edited());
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
    stale();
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

  const generalError = el("p", { className: "error field-error", "data-error-for": "keyframes", hidden: true });
  list.after(generalError);
  const samplesInput = document.getElementById("interp-samples");
  const samplesError = document.getElementById("interp-samples-error");
  const statusLine = document.getElementById("interp-status");

  function clearInputErrors() {
    rows.forEach((row) => {
      row.form.clearErrors();
      row.timeError.hidden = true;
      row.timeError.textContent = "";
      row.timeInput.removeAttribute("aria-invalid");
    });
    generalError.hidden = true;
    generalError.textContent = "";
    samplesError.hidden = true;
    samplesError.textContent = "";
    samplesInput.removeAttribute("aria-invalid");
  }

  /** `samples` as typed, if it is an integer within the box's limits; else its message is shown at the box. */
  function readSamples() {
    const text = samplesInput.value.trim();
    const [min, max] = [Number(samplesInput.dataset.min), Number(samplesInput.dataset.max)];
    if (/^\d+$/.test(text) && Number(text) >= min && Number(text) <= max) return Number(text);
    samplesError.hidden = false;
    samplesError.textContent = `Expected an integer from ${min} to ${max} (this page's limit), got ${text === "" ? "nothing" : JSON.stringify(text)}`;
    samplesInput.setAttribute("aria-invalid", "true");
    return null;
  }

  /** Put each error of the keyframes' check at its keyframe's field (each message once), or under the list. */
  function showKeyframeErrors(errors) {
    for (const error of errors) {
      const [body, key, index, part] = error.loc || [];
      const row = body === "body" && key === "keyframes" ? rows[index] : undefined;
      const text = plainWords(error.message);
      if (row && part === "rotation") {
        row.form.showErrors([error], ["body", "keyframes", index, "rotation"]);
      } else if (row) { // its time, or its place in the order of times
        row.timeError.hidden = false;
        row.timeError.textContent = text;
        row.timeInput.setAttribute("aria-invalid", "true");
      } else if (!generalError.textContent.split("\n").includes(text)) {
        generalError.textContent = generalError.textContent ? `${generalError.textContent}\n${text}` : text;
        generalError.hidden = false;
      }
    }
  }

  /** Each keyframe's own warnings (a radian angle that looks like degrees), at its form. */
  function showKeyframeWarnings(warnings) {
    rows.forEach((row, i) => row.form.showWarnings(warnings.filter((w) => w.index === i || w.index === null)));
  }

  function showResults(outcomes) {
    const head = el("tr", {}, ["", "method", "result", "speed (deg per unit t)", "halfway"].map((text) => el("th", { textContent: text })));
    results.replaceChildren(head, ...outcomes.map((outcome) => {
      const swatch = el("span", { className: "swatch" });
      swatch.style.background = COLOURS[outcome.variant.id];
      const row = el("tr", { "data-method": outcome.variant.id, "data-ok": outcome.error ? "false" : "true" },
        el("td", {}, swatch), el("td", { textContent: labelOf(outcome.variant) }));
      if (outcome.error) {
        row.append(el("td", { colSpan: 3 }, el("span", { className: "error method-error", textContent: plainWords(outcome.error.message) })));
      } else {
        const speeds = outcome.speeds.map((p) => p[1]);
        const field = Object.keys(catalogueFields[outcome.middle.rotation.format])
          .map((name) => `${name} = ${formatValue(outcome.middle.rotation[name])}`).join(", ");
        const own = outcome.warnings.filter((w) => !INPUT_WARNINGS.has(w.code)).map((w) => plainWords(w.message));
        row.append(el("td", { textContent: `${outcome.quaternions.length} samples${own.length ? "; " + own.join(" ") : ""}` }),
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
      const tag = el("span", { className: "viewport-label", textContent: labelOf(o.variant), "data-method": o.variant.id });
      // The method's colour marks the label; its text keeps the page's ink, for contrast.
      tag.style.borderLeftColor = COLOURS[o.variant.id];
      tag.style.left = `${(column / columns) * 100}%`;
      tag.style.maxWidth = `${100 / columns}%`;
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

  let generation = 0; // of the newest computation: an older one's results are dropped
  let current = false; // whether the results shown are those of the inputs as they are now
  let timer = null;

  /** Mark the results as out of date. */
  function stale() {
    current = false;
    generation++;
    cancelAnimationFrame(animation);
    section.dataset.state = "stale";
    [results, plotCanvas, labels].forEach((node) => node.classList.add("stale"));
    statusLine.textContent = "Results are out of date: recomputing…";
  }

  /** An edit: mark the results stale, and recompute once the edits pause. */
  function edited() {
    stale();
    clearTimeout(timer);
    timer = setTimeout(() => compute(), RECOMPUTE_MS);
  }

  /** Check the inputs, run every selected method, and show the results; false if they were not shown. */
  async function compute() {
    clearTimeout(timer);
    stale();
    const mine = generation;
    section.dataset.state = "running";
    relabel();
    clearInputErrors();
    const samples = readSamples();
    const given = await keyframes();
    if (mine !== generation) return false;
    let check;
    try {
      check = await postJson("/v1/interpolate", { keyframes: given, method: "slerp", samples: 2, to: HUB });
    } catch (error) {
      if (!(error instanceof ApiError)) throw error;
      check = { error };
    }
    if (mine !== generation) return false;
    if (check.error || samples === null) {
      if (check.error) showKeyframeErrors(check.error.errors);
      section.dataset.state = "error";
      statusLine.textContent = "Not computed: fix the marked fields.";
      announce(`Interpolation not computed: ${[...section.querySelectorAll(".field-error:not([hidden])")].map((n) => n.textContent).join("; ")}`);
      return false;
    }
    showKeyframeWarnings(check.warnings);
    const path = document.getElementById("interp-path").value;
    const selected = variants.filter((v) => checks[v.id].checked);
    const outcomes = await Promise.all(selected.map((v) => runMethod(v, samples, path)));
    if (mine !== generation) return false;
    showResults(outcomes);
    shown = outcomes.filter((o) => !o.error);
    placeBodies();
    [results, plotCanvas, labels].forEach((node) => node.classList.remove("stale"));
    current = true;
    const failed = outcomes.length - shown.length;
    statusLine.textContent = outcomes.length ? "" : "Pick at least one method.";
    announce(`Interpolated with ${shown.length} method${shown.length === 1 ? "" : "s"}${failed ? `; ${failed} refused` : ""}`);
    showSample(Number(slider.value) / 1000);
    if (!shown.length) redrawPlot();
    section.dataset.state = "done";
    return true;
  }

  /** Compute if the results are not current, then play them from t = 0. */
  async function play() {
    if (!current && !(await compute())) return;
    if (!shown.length) return;
    section.dataset.state = "running";
    const mine = generation;
    const duration = Number(document.getElementById("interp-duration").value);
    const start = performance.now();
    const step = (now) => {
      if (mine !== generation) return;
      const fraction = Math.min(1, (now - start) / duration);
      showSample(fraction);
      if (fraction < 1) animation = requestAnimationFrame(step);
      else section.dataset.state = "done";
    };
    animation = requestAnimationFrame(step);
  }

  document.getElementById("interp-play").addEventListener("click", play);
  samplesInput.addEventListener("input", () => edited());
  document.getElementById("interp-path").addEventListener("change", () => edited());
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
