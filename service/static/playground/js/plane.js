// 4. 2D: one angle shown on the unit circle as the API expresses it: the wrapped
// angle (and the whole turns beyond it), the unit complex number, the matrix's
// two columns, and the spinor (half-angle) form with both of its signs, s and -s,
// all from one POST /v1/convert-many.

import { ApiError, convertMany, latestOnly } from "./api.js";
import { announce, el, formatNumber, formatValue, plainWords } from "./format.js";

const TARGETS = {
  angle: { format: "angle_2d", unit: "deg" },
  complex: { format: "complex_2d" },
  matrix: { format: "matrix_2d", convention: "column_vectors" },
  spinor: { format: "spinor_2d" },
};
const COLOURS = { angle: "#4a5260", complex: "#1f6fb4", column0: "#d94f3d", column1: "#3f9e4d", spinor: "#8e44ad" };

/**
 * Text labels that keep clear of each other: each goes to the first of its
 * candidate centres where its box overlaps no label placed before it. The
 * boxes are kept on the canvas (data-labels, JSON) for the tests.
 */
class Labels {
  constructor(g) {
    this.g = g;
    this.boxes = [];
  }

  /** Draw `text` centred at the first free point of `along(k)`, k = 0, 1, ... (at most 12 tries). */
  place(text, along) {
    const width = this.g.measureText(text).width + 4;
    const height = 16;
    let box = null;
    for (let k = 0; k < 12; k++) {
      const [x, y] = along(k);
      box = { text, left: x - width / 2, top: y - height / 2, right: x + width / 2, bottom: y + height / 2 };
      if (!this.boxes.some((other) => overlaps(box, other))) break;
    }
    this.boxes.push(box);
    this.g.textAlign = "center";
    this.g.textBaseline = "middle";
    this.g.fillText(text, (box.left + box.right) / 2, (box.top + box.bottom) / 2);
    this.g.textAlign = "start";
    this.g.textBaseline = "alphabetic";
  }
}

const overlaps = (a, b) => a.left < b.right && b.left < a.right && a.top < b.bottom && b.top < a.bottom;

/** Points from (x, y) outward along `angle` (canvas radians), stepping by `step`, then alternately to each side. */
const outward = (x, y, angle, first, step) => (k) => {
  const distance = first + step * Math.floor(k / 3);
  const side = [0, 1, -1][k % 3] * 14 * Math.ceil(k / 3);
  return [x + distance * Math.cos(angle) - side * Math.sin(angle), y + distance * Math.sin(angle) + side * Math.cos(angle)];
};

/**
 * The unit circle with the rotation drawn on it. Its cost does not depend on
 * the angle: the arc is the wrapped angle, and whole turns are a label.
 */
function draw(canvas, values, turns) {
  const ratio = Math.min(window.devicePixelRatio || 1, 2);
  const size = Math.min(canvas.clientWidth, canvas.clientHeight);
  if (!size) return;
  canvas.width = Math.round(canvas.clientWidth * ratio);
  canvas.height = Math.round(canvas.clientHeight * ratio);
  const g = canvas.getContext("2d");
  g.setTransform(ratio, 0, 0, ratio, 0, 0);
  const cx = canvas.clientWidth / 2;
  const cy = canvas.clientHeight / 2;
  const r = size * 0.34;
  const P = ([x, y]) => [cx + x * r, cy - y * r];
  g.fillStyle = "#ffffff";
  g.fillRect(0, 0, canvas.clientWidth, canvas.clientHeight);
  g.font = "13px system-ui, sans-serif";
  const labels = new Labels(g);

  // Axes and the unit circle.
  g.strokeStyle = "#c9ced6";
  g.lineWidth = 1;
  g.beginPath(); g.moveTo(cx - r * 1.3, cy); g.lineTo(cx + r * 1.3, cy); g.moveTo(cx, cy - r * 1.3); g.lineTo(cx, cy + r * 1.3); g.stroke();
  g.fillStyle = "#5b6474";
  labels.place("re (x)", (k) => [cx + r * 1.22, cy - 12 - 14 * k]);
  labels.place("im (y)", (k) => [cx + 26 + 8 * k, cy - r * 1.24]);
  g.strokeStyle = "#4a5260";
  g.beginPath(); g.arc(cx, cy, r, 0, 2 * Math.PI); g.stroke();
  if (!values) {
    canvas.dataset.labels = JSON.stringify(labels.boxes);
    return;
  }

  // The wrapped angle as an arc (canvas angles run clockwise), and the whole turns as a label.
  const wrapped = (values.angle.angle * Math.PI) / 180;
  g.strokeStyle = COLOURS.angle;
  g.fillStyle = COLOURS.angle;
  g.lineWidth = 1.5;
  g.setLineDash([4, 4]);
  g.beginPath();
  g.arc(cx, cy, r * 0.3, 0, -wrapped, wrapped > 0);
  g.stroke();
  g.setLineDash([]);
  const theta = turns ? `θ ${turns > 0 ? "+" : "−"} ${formatNumber(Math.abs(turns))} turn${Math.abs(turns) === 1 ? "" : "s"}` : "θ";
  labels.place(theta, outward(cx, cy, -wrapped / 2, r * 0.3 + 16, 14));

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
    // By the middle of the shaft, off to its left (then further off).
    labels.place(text, outward((cx + x) / 2, (cy + y) / 2, heading + Math.PI / 2, 14, 14));
  };
  const dot = (at, colour, text, filled) => {
    const [x, y] = P(at);
    g.strokeStyle = colour;
    g.fillStyle = colour;
    g.lineWidth = 2;
    g.beginPath(); g.arc(x, y, 7, 0, 2 * Math.PI);
    if (filled) g.fill(); else g.stroke();
    // Just outside the circle, along the point's direction (then further out).
    labels.place(text, outward(x, y, Math.atan2(y - cy, x - cx), 24, 16));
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
  canvas.dataset.labels = JSON.stringify(labels.boxes);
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
    const answer = await convertMany(rotation, names.map((name) => TARGETS[name]));
    return Object.fromEntries(names.map((name, i) => [name, answer.results[i].rotation]));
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
      error.textContent = plainWords(failure.errors.map((e) => e.message).join("\n"));
      number.setAttribute("aria-invalid", "true");
      section.dataset.state = "error";
      announce(`Not converted: ${error.textContent}`);
      return;
    }
    if (!answer) return;
    error.hidden = true;
    number.removeAttribute("aria-invalid");
    const values = answer.result;
    // Whole turns between the angle as typed and the API's wrapped one; the drawing shows them as a label.
    const turns = Math.round((angle - values.angle.angle) / 360);
    last = { values, turns };
    // Which sign of the spinor is the half angle of the angle as typed: it flips every full turn, so take the
    // half of the wrapped angle plus the parity of the turns (exact, where cos of a huge angle is not).
    const half = ((values.angle.angle + 360 * Math.abs(turns % 2)) * Math.PI) / 360;
    const s = values.spinor.spinor;
    const typedSign = s[0] * Math.cos(half) + s[1] * Math.sin(half) >= 0 ? "+s" : "−s";
    const rows = [
      ["angle (wrapped)", `${formatNumber(values.angle.angle)}° (typed ${formatNumber(angle)}°)`, "angle"],
      ["whole turns", formatNumber(turns), "turns"],
      ["complex [re, im]", formatValue(values.complex.complex), "complex"],
      ["matrix (column vectors)", formatValue(values.matrix.matrix), "matrix"],
      ["spinor +s", formatValue(s), "spinor"],
      ["spinor −s", formatValue(s.map((x) => -x)), "spinor-negative"],
      ["half angle of the typed angle", `${formatNumber(angle / 2)}°, which is ${typedSign}`, "half"],
    ];
    list.replaceChildren(...rows.flatMap(([term, value, key]) => [el("dt", { textContent: term }), el("dd", { "data-value": key }, el("output", { textContent: value }))]));
    draw(canvas, values, turns);
    section.dataset.state = "ok";
    announce(`${formatNumber(angle)}° is ${formatNumber(values.angle.angle)}° plus ${formatNumber(turns)} whole turns`);
  }

  slider.addEventListener("input", () => { number.value = slider.value; update(slider.value); });
  number.addEventListener("input", () => {
    if (Number.isFinite(Number(number.value)) && number.value !== "") slider.value = number.value;
    update(number.value);
  });
  new ResizeObserver(() => draw(canvas, last?.values, last?.turns ?? 0)).observe(canvas);
  update(number.value);
}
