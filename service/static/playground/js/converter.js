// 1. Converter: a rotation in any format and convention, shown live in every
// format (each card with its own conventions) and in 3D.

import { ApiError, convert, latestOnly } from "./api.js";
import { el, formatValue } from "./format.js";
import { RotationForm, conventionSelects, defaultConventions, showIn } from "./forms.js";
import { RotationView } from "./view3d.js";

const HUB = { format: "quaternion", order: "wxyz" };
const START = { format: "euler", angles: [30, 40, 20], sequence: "ZYX", frame: "intrinsic", unit: "deg" };
const DEBOUNCE_MS = 60;
/** |(x, y)| of a unit quaternion above which it is certainly not a turn about z. */
const TILTED = 1e-4;
const NOT_PLANAR = "No 2D form: the API converts a 3D rotation to 2D only when it is a turn about the z axis.";

class OutputCard {
  constructor(info, onChange) {
    this.info = info;
    this.conventions = defaultConventions(info);
    this.valueSlot = el("div", { className: "value-slot" });
    this.warnings = el("ul", { className: "warnings" });
    this.error = el("p", { className: "error card-error", hidden: true });
    const selects = conventionSelects(info, this.conventions, (name, value) => {
      this.conventions[name] = value;
      onChange(this);
    });
    this.title = el("h3", {}, el("code", { textContent: info.name }), ` ${info.dimension}D`);
    this.node = el("article", { className: "card", "data-format": info.name },
      this.title, el("div", { className: "row conventions" }, selects), this.valueSlot, this.warnings, this.error,
      el("p", { className: "hint", textContent: Object.entries(info.output_ranges).map(([k, v]) => `${k}: ${v}`).join("; ") }));
  }

  target() {
    return { format: this.info.name, ...this.conventions };
  }

  show(rotation, warnings) {
    this.error.hidden = true;
    this.node.classList.remove("unavailable");
    this.valueSlot.replaceChildren(...Object.keys(this.info.fields).map((field) =>
      el("div", { className: "value", "data-field": field },
        el("code", { textContent: `${field} = ` }), el("output", { textContent: formatValue(rotation[field]) }))));
    this.warnings.replaceChildren(...warnings.map((w) =>
      el("li", { className: "warning", "data-code": w.code, textContent: w.message })));
  }

  fail(error) {
    this.valueSlot.replaceChildren();
    this.warnings.replaceChildren();
    this.node.classList.add("unavailable");
    this.error.hidden = false;
    this.error.textContent = error.message;
  }
}

export function setupConverter(catalogue) {
  const view = new RotationView(document.getElementById("converter-3d"));
  view.setBodies([{}]);
  const cards = catalogue.formats.map((info) => new OutputCard(info, (card) => refreshCard(card)));
  document.getElementById("converter-outputs").replaceChildren(...cards.map((card) => card.node));
  let valid = null; // the last rotation the API accepted
  let tilted = false; // whether it is a 3D rotation certainly not about z
  let orderedFor = null; // the dimension the cards are ordered for

  const form = new RotationForm(document.getElementById("converter-input"), catalogue, {
    format: START.format,
    onInput: () => schedule(),
    onFormatChange: () => reexpress(),
  });

  const run = latestOnly(async (rotation) => {
    const hub = await convert(rotation, HUB);
    // The API gives a 3D rotation a 2D form only when it turns about z. When x or y of the
    // quaternion is clearly non-zero, skip the request that would be refused; near zero, ask.
    const [, x, y] = hub.rotation.quaternion;
    const offAxis = form.dimension === 3 && Math.hypot(x, y) > TILTED;
    // Each card's target as asked: a card whose conventions change meanwhile is asked again.
    const targets = cards.map((card) => card.target());
    const outputs = await Promise.allSettled(cards.map((card, i) => (offAxis && card.info.dimension === 2
      ? Promise.reject(new Error(NOT_PLANAR)) : convert(rotation, targets[i]))));
    return { hub, outputs, tilted: offAxis, targets: targets.map((target) => JSON.stringify(target)) };
  });

  async function update() {
    const rotation = form.rotation();
    let answer;
    try {
      answer = await run(rotation);
    } catch (error) {
      if (!(error instanceof ApiError)) throw error;
      form.showErrors(error.errors);
      cards.forEach((card) => card.node.classList.add("stale"));
      document.body.dataset.converter = "error";
      return;
    }
    if (!answer) return;
    const { hub, outputs } = answer.result;
    valid = rotation;
    tilted = answer.result.tilted;
    form.clearErrors();
    form.showWarnings(hub.warnings.filter((w) => w.code !== "gimbal_lock"));
    view.setQuaternions([hub.rotation.quaternion]);
    // Formats of the input's dimension first.
    if (orderedFor !== form.dimension) {
      orderedFor = form.dimension;
      const order = [...cards].sort((a, b) => (b.info.dimension === orderedFor) - (a.info.dimension === orderedFor));
      document.getElementById("converter-outputs").replaceChildren(...order.map((card) => card.node));
    }
    outputs.forEach((outcome, i) => {
      cards[i].node.classList.remove("stale");
      cards[i].node.classList.toggle("same-format", cards[i].info.name === rotation.format);
      if (JSON.stringify(cards[i].target()) !== answer.result.targets[i]) refreshCard(cards[i]);
      else if (outcome.status === "fulfilled") cards[i].show(outcome.value.rotation, outcome.value.warnings);
      else cards[i].fail(outcome.reason);
    });
    document.body.dataset.converter = "ok";
  }

  // One newest-only refresh per card: an older answer never overwrites a newer one.
  const refreshes = new Map(cards.map((card) => [card, latestOnly((rotation, target) => convert(rotation, target))]));

  async function refreshCard(card) {
    if (!valid || (tilted && card.info.dimension === 2)) return;
    try {
      const answer = await refreshes.get(card)(valid, card.target());
      if (answer) card.show(answer.result.rotation, answer.result.warnings);
    } catch (error) {
      card.fail(error);
    }
  }

  let timer = null;
  function schedule() {
    clearTimeout(timer);
    document.body.dataset.converter = "pending";
    timer = setTimeout(update, DEBOUNCE_MS);
  }

  /** Show the last valid rotation (or the identity) in the form's new format. */
  async function reexpress() {
    document.body.dataset.converter = "pending";
    // A 3D rotation not about z has no 2D form: start from the identity rather than ask for a 422.
    await showIn(form, tilted && form.dimension === 2 ? null : valid);
    schedule();
  }

  form.setRotation(START);
  schedule();
  return { view, form };
}
