// 4. 2D: one angle shown on the unit circle as the API expresses it: the wrapped
// angle, the unit complex number, the matrix's two columns, and the spinor
// (half-angle) form with both of its signs, s and -s.

import { ApiError, convert, latestOnly } from "./api.js";
import { el, formatNumber, formatValue } from "./format.js";

const TARGETS = {
  angle: { format: "angle_2d", unit: "deg" },
  complex: { format: "complex_2d" },
  matrix: { format: "matrix_2d", convention: "column_vectors" },
  spinor: { format: "spinor_2d" },
};
const COLOURS = { angle: "#4a5260", complex: "#1f6fb4", column0: "#d94f3d", column1: "#3f9e4d", spinor: "#8e44ad" };

function draw(canvas, inputDegrees, values) {
  const ratio = Math.min(window.devicePixelRatio || 1, 2);
  const size = Math.min(canvas.clientWidth, canvas.clientHeight);
  if (!size) return;
  canvas.width = Math.round(canvas.clientWidth * ratio);
  canvas.height = Math.round(canvas.clientHeight * ratio);
  const g = canvas.getContext("2d");
  g.setTransform(ratio, 0, 0, ratio, 0, 0);
  const cx = canvas.clientWidth / 2;
  const cy = canvas.clientHeight / 2;
  const r = size * 0.36;
  const P = ([x, y]) => [cx + x * r, cy - y * r];
  g.fillStyle = "#ffffff";
  g.fillRect(0, 0, canvas.clientWidth, canvas.clientHeight);
  g.font = "13px system-ui, sans-serif";

  // Axes and the unit circle.
  g.strokeStyle = "#c9ced6";
  g.lineWidth = 1;
  g.beginPath(); g.moveTo(cx - r * 1.3, cy); g.lineTo(cx + r * 1.3, cy); g.moveTo(cx, cy - r * 1.3); g.lineTo(cx, cy + r * 1.3); g.stroke();
  g.fillStyle = "#6b7280";
  g.fillText("re (x)", cx + r * 1.18, cy - 6);
  g.fillText("im (y)", cx + 6, cy - r * 1.22);
  g.strokeStyle = "#4a5260";
  g.beginPath(); g.arc(cx, cy, r, 0, 2 * Math.PI); g.stroke();
  if (!values) return;

  // The input angle as an arc (it can wind more than once; canvas angles run clockwise).
  const turns = inputDegrees * Math.PI / 180;
  g.strokeStyle = COLOURS.angle;
  g.lineWidth = 1.5;
  g.setLineDash([4, 4]);
  g.beginPath();
  const steps = Math.max(8, Math.ceil(Math.abs(inputDegrees) / 3));
  for (let k = 0; k <= steps; k++) {
    const a = (turns * k) / steps;
    const radius = r * (0.3 + 0.06 * Math.abs(a) / (2 * Math.PI));
    const x = cx + radius * Math.cos(a);
    const y = cy - radius * Math.sin(a);
    if (k) g.lineTo(x, y); else g.moveTo(x, y);
  }
  g.stroke();
  g.setLineDash([]);
  g.fillStyle = COLOURS.angle;
  g.fillText("θ", cx + r * 0.36 * Math.cos(turns / 2) - 4, cy - r * 0.36 * Math.sin(turns / 2) + 4);

  const arrow = (to, colour, text, width = 2.5) => {
    const [x, y] = P(to);
    g.strokeStyle = colour;
    g.fillStyle = colour;
    g.lineWidth = width;
    g.beginPath(); g.moveTo(cx, cy); g.lineTo(x, y); g.stroke();
    const heading = Math.atan2(y - cy, x - cx);
    g.beginPath();
    g.moveTo(x, y);
    g.lineTo(x - 11 * Math.cos(heading - 0.35), y - 11 * Math.sin(heading - 0.35));
    g.lineTo(x - 11 * Math.cos(heading + 0.35), y - 11 * Math.sin(heading + 0.35));
    g.fill();
    // The label sits by the middle of the shaft, off to its left.
    const mx = (cx + x) / 2 - 16 * Math.sin(heading);
    const my = (cy + y) / 2 + 16 * Math.cos(heading);
    g.textAlign = "center";
    g.fillText(text, mx, my);
    g.textAlign = "start";
  };
  const dot = (at, colour, text, filled) => {
    const [x, y] = P(at);
    g.strokeStyle = colour;
    g.fillStyle = colour;
    g.lineWidth = 2;
    g.beginPath(); g.arc(x, y, 7, 0, 2 * Math.PI);
    if (filled) g.fill(); else g.stroke();
    // The label sits just outside the circle, along the point's direction.
    const outward = Math.atan2(y - cy, x - cx);
    g.textAlign = "center";
    g.textBaseline = "middle";
    g.fillText(text, x + 30 * Math.cos(outward), y + 18 * Math.sin(outward));
    g.textAlign = "start";
    g.textBaseline = "alphabetic";
  };

  const [c0, c1] = [0, 1].map((j) => values.matrix.matrix.map((row) => row[j]));
  arrow(c1, COLOURS.column1, "M e_y", 2);
  arrow(c0, COLOURS.column0, "M e_x", 2);
  dot(values.complex.complex, COLOURS.complex, "z = e^iθ", true);
  const s = values.spinor.spinor;
  dot(s, COLOURS.spinor, "+s", true);
  dot([-s[0], -s[1]], COLOURS.spinor, "−s", false);
  g.strokeStyle = COLOURS.spinor;
  g.lineWidth = 1;
  g.setLineDash([2, 3]);
  g.beginPath(); g.moveTo(...P(s)); g.lineTo(...P([-s[0], -s[1]])); g.stroke();
  g.setLineDash([]);
}

export function setupPlane() {
  const slider = document.getElementById("plane-slider");
  const number = document.getElementById("plane-angle");
  const error = document.getElementById("plane-error");
  const list = document.getElementById("plane-values");
  const canvas = document.getElementById("plane-canvas");
  const section = document.getElementById("plane");
  let last = null;

  const run = latestOnly(async (angle) => {
    const rotation = { format: "angle_2d", angle, unit: "deg" };
    const names = Object.keys(TARGETS);
    const answers = await Promise.all(names.map((name) => convert(rotation, TARGETS[name])));
    return Object.fromEntries(names.map((name, i) => [name, answers[i].rotation]));
  });

  async function update(text) {
    const parsed = Number(text);
    const angle = text.trim() !== "" && Number.isFinite(parsed) ? parsed : text;
    let answer;
    try {
      answer = await run(angle);
    } catch (failure) {
      if (!(failure instanceof ApiError)) throw failure;
      error.hidden = false;
      error.textContent = failure.message;
      section.dataset.state = "error";
      return;
    }
    if (!answer) return;
    error.hidden = true;
    const values = answer.result;
    last = { angle, values };
    // Which sign of the spinor is the half angle of the angle as typed (it flips every full turn).
    const half = (angle * Math.PI) / 360;
    const s = values.spinor.spinor;
    const typedSign = s[0] * Math.cos(half) + s[1] * Math.sin(half) >= 0 ? "+s" : "−s";
    const rows = [
      ["angle (wrapped)", `${formatNumber(values.angle.angle)}° (typed ${formatNumber(angle)}°)`, "angle"],
      ["complex [re, im]", formatValue(values.complex.complex), "complex"],
      ["matrix (column vectors)", formatValue(values.matrix.matrix), "matrix"],
      ["spinor +s", formatValue(s), "spinor"],
      ["spinor −s", formatValue(s.map((x) => -x)), "spinor-negative"],
      ["half angle of the typed angle", `${formatNumber(angle / 2)}°, which is ${typedSign}`, "half"],
    ];
    list.replaceChildren(...rows.flatMap(([term, value, key]) => [el("dt", { textContent: term }), el("dd", { "data-value": key }, el("output", { textContent: value }))]));
    draw(canvas, angle, values);
    section.dataset.state = "ok";
  }

  slider.addEventListener("input", () => { number.value = slider.value; update(slider.value); });
  number.addEventListener("input", () => {
    if (Number.isFinite(Number(number.value)) && number.value !== "") slider.value = number.value;
    update(number.value);
  });
  new ResizeObserver(() => draw(canvas, last?.angle ?? 0, last?.values)).observe(canvas);
  update(number.value);
}
