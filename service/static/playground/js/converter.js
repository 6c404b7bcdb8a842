// 1. Converter: a rotation in any format and convention, shown live in every
// format (each card with its own conventions) and in 3D. One edit is one
// POST /v1/convert-many: the hub quaternion (for the 3D view) and every card's
// target, from the catalogue; changing one card's conventions asks for that card alone.

import { ApiError, convertMany, latestOnly } from "./api.js";
import { announce, el, formatValue, plainWords } from "./format.js";
import { RotationForm, conventionSelects, defaultConventions, showIn } from "./forms.js";
import { RotationView } from "./view3d.js";

const HUB = { format: "quaternion", order: "wxyz" };
const START = { format: "euler", angles: [30, 40, 20], sequence: "ZYX", frame: "intrinsic", unit: "deg" };
const DEBOUNCE_MS = 60;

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

  /** A convert-many result: its rotation and warnings, or its problem. */
  show(result) {
    this.node.classList.remove("stale");
    if (result.problem) {
      this.valueSlot.replaceChildren();
      this.warnings.replaceChildren();
      this.node.classList.add("unavailable");
      this.error.hidden = false;
      this.error.textContent = plainWords(result.problem.detail);
      return;
    }
    this.error.hidden = true;
    this.node.classList.remove("unavailable");
    this.valueSlot.replaceChildren(...Object.keys(this.info.fields).map((field) =>
      el("div", { className: "value", "data-field": field },
        el("code", { textContent: `${field} = ` }), el("output", { textContent: formatValue(result.rotation[field]) }))));
    this.warnings.replaceChildren(...result.warnings.map((w) =>
      el("li", { className: "warning", "data-code": w.code, textContent: plainWords(w.message) })));
  }
}

export function setupConverter(catalogue) {
  const view = new RotationView(document.getElementById("converter-3d"));
  view.setBodies([{}]);
  const cards = catalogue.formats.map((info) => new OutputCard(info, (card) => refreshCard(card)));
  const outputs = document.getElementById("converter-outputs");
  outputs.replaceChildren(...cards.map((card) => card.node));
  let valid = null; // the last rotation the API accepted
  let orderedFor = null; // the dimension the cards are ordered for

  const form = new RotationForm(document.getElementById("converter-input"), catalogue, {
    format: START.format,
    onInput: () => schedule(),
    onFormatChange: () => reexpress(),
  });

  // Each card's target as asked: a card whose conventions change meanwhile is asked again.
  const run = latestOnly(async (rotation, targets) => convertMany(rotation, [HUB, ...targets]));

  async function update() {
    const rotation = form.rotation();
    const targets = cards.map((card) => card.target());
    let answer;
    try {
      answer = await run(rotation, targets);
    } catch (error) {
      if (!(error instanceof ApiError)) throw error;
      form.showErrors(error.errors);
      cards.forEach((card) => card.node.classList.add("stale"));
      document.body.dataset.converter = "error";
      announce(`Not converted: ${plainWords(error.errors.map((e) => e.message).join("; "))}`);
      return;
    }
    if (!answer) return;
    const [hub, ...results] = answer.result.results;
    valid = rotation;
    form.clearErrors();
    form.showWarnings(answer.result.warnings);
    view.setQuaternions([hub.rotation.quaternion]);
    // Formats of the input's dimension first.
    if (orderedFor !== form.dimension) {
      orderedFor = form.dimension;
      const order = [...cards].sort((a, b) => (b.info.dimension === orderedFor) - (a.info.dimension === orderedFor));
      outputs.replaceChildren(...order.map((card) => card.node));
    }
    results.forEach((result, i) => {
      const card = cards[i];
      card.node.classList.toggle("same-format", card.info.name === rotation.format);
      if (JSON.stringify(card.target()) !== JSON.stringify(targets[i])) refreshCard(card);
      else card.show(result);
    });
    document.body.dataset.converter = "ok";
    const shown = results.filter((r) => !r.problem).length;
    announce(`Converted to ${shown} of ${results.length} formats: quaternion ${formatValue(hub.rotation.quaternion)}`);
  }

  // One newest-only refresh per card: an older answer never overwrites a newer one.
  const refreshes = new Map(cards.map((card) => [card, latestOnly((rotation, target) => convertMany(rotation, [target]))]));

  async function refreshCard(card) {
    if (!valid) return;
    const answer = await refreshes.get(card)(valid, card.target());
    if (answer) card.show(answer.result.results[0]);
  }

  let timer = null;
  function schedule() {
    clearTimeout(timer);
    document.body.dataset.converter = "pending";
    cards.forEach((card) => card.node.classList.add("stale"));
    timer = setTimeout(update, DEBOUNCE_MS);
  }

  /** Show the last valid rotation (or the identity) in the form's new format. */
  async function reexpress() {
    document.body.dataset.converter = "pending";
    await showIn(form, valid);
    schedule();
  }

  form.setRotation(START);
  schedule();
  return { view, form };
}
