// Rotation inputs built from GET /v1/formats: a format select, one select per
// convention and one number input per component, so the form follows the API.

import { ApiError, convertMany } from "./api.js";
import { componentLabels, el, fieldShape, plainWords } from "./format.js";

const IDENTITY = { 2: { format: "angle_2d", angle: 0, unit: "deg" }, 3: { format: "quaternion", quaternion: [1, 0, 0, 0] } };

/** Conventions this page starts with where the API has no default (Euler) or a less readable one (rad). */
const PAGE_DEFAULTS = { unit: "deg", sequence: "ZYX", frame: "intrinsic" };

export function defaultConventions(formatInfo) {
  const out = {};
  for (const [name, info] of Object.entries(formatInfo.conventions)) {
    out[name] = info.values.includes(PAGE_DEFAULTS[name]) ? PAGE_DEFAULTS[name] : (info.default ?? info.values[0]);
  }
  return out;
}

/** A labelled select per convention of `formatInfo`; `onChange(name, value)` on each change. */
export function conventionSelects(formatInfo, values, onChange) {
  return Object.entries(formatInfo.conventions).map(([name, info]) => {
    const select = el("select", { name, title: info.description, "data-convention": name },
      info.values.map((value) => el("option", { value, textContent: value, selected: value === values[name] })));
    select.addEventListener("change", () => onChange(name, select.value));
    return el("label", { className: "convention", title: info.description }, `${name} `, select);
  });
}

/**
 * Fill `form` with `source` re-expressed by the API in the form's format and
 * conventions; with the identity when `source` is null or cannot be (say, a 3D
 * rotation not about z into a 2D format).
 */
export async function showIn(form, source) {
  const target = { format: form.format, ...form.conventions };
  let result = null;
  try {
    if (source) [result] = (await convertMany(source, [target])).results;
  } catch (error) {
    if (!(error instanceof ApiError)) throw error;
  }
  if (!result || result.problem) [result] = (await convertMany(IDENTITY[form.dimension], [target])).results;
  form.setRotation(result.rotation);
}

/** The text of an input as a number when it is one; otherwise the raw text, for the API to refuse. */
function readNumber(input) {
  const text = input.value.trim();
  const number = Number(text);
  return text !== "" && Number.isFinite(number) ? number : text;
}

export class RotationForm {
  /**
   * @param {HTMLElement} root  Container (emptied).
   * @param {object} catalogue  The GET /v1/formats body.
   * @param {object} options  format, conventions, formats (names offered), onInput(form), onFormatChange(form, previous).
   */
  constructor(root, catalogue, options = {}) {
    this.root = root;
    this.catalogue = catalogue;
    this.infos = Object.fromEntries(catalogue.formats.map((f) => [f.name, f]));
    this.offered = options.formats || catalogue.formats.map((f) => f.name);
    this.onInput = options.onInput || (() => {});
    this.onFormatChange = options.onFormatChange || (() => {});
    this.format = options.format || this.offered[0];
    this.values = {};
    this.conventions = { ...defaultConventions(this.info), ...(options.conventions || {}) };
    this.render();
  }

  get info() {
    return this.infos[this.format];
  }

  get dimension() {
    return this.info.dimension;
  }

  /** The rotation as a request object: format, conventions and value fields. */
  rotation() {
    const rotation = { format: this.format, ...this.conventions };
    for (const [field, description] of Object.entries(this.info.fields)) {
      const shape = fieldShape(description);
      const numbers = this.inputs[field].map(readNumber);
      rotation[field] = shape.length === 0 ? numbers[0]
        : shape.length === 1 ? numbers
          : Array.from({ length: shape[0] }, (_, i) => numbers.slice(i * shape[1], (i + 1) * shape[1]));
    }
    return rotation;
  }

  /** Show `rotation` (a response's rotation object) without firing onInput. */
  setRotation(rotation) {
    const formatChanged = rotation.format !== this.format;
    this.format = rotation.format;
    for (const name of Object.keys(this.info.conventions)) {
      if (rotation[name] !== undefined) this.conventions[name] = rotation[name];
    }
    if (formatChanged) this.conventions = { ...defaultConventions(this.info), ...pick(rotation, Object.keys(this.info.conventions)) };
    this.values = {};
    for (const field of Object.keys(this.info.fields)) this.values[field] = [rotation[field]].flat(2).map(inputNumber);
    this.render();
  }

  render() {
    this.clearErrors();
    const info = this.info;
    const formatSelect = el("select", { name: "format", "data-role": "format" },
      this.offered.map((name) => el("option", {
        value: name, textContent: `${name} (${this.infos[name].dimension}D)`, selected: name === this.format,
      })));
    formatSelect.addEventListener("change", () => {
      const previous = this.rotation();
      this.format = formatSelect.value;
      this.conventions = defaultConventions(this.info);
      this.values = {};
      this.render();
      this.onFormatChange(this, previous);
    });
    const conventions = conventionSelects(info, this.conventions, (name, value) => this.setConvention(name, value));

    this.inputs = {};
    this.fieldErrors = {};
    const fields = Object.entries(info.fields).map(([field, description]) => {
      const shape = fieldShape(description);
      const count = shape.reduce((a, b) => a * b, 1);
      const labels = shape.length === 2
        ? Array.from({ length: count }, (_, k) => `[${Math.floor(k / shape[1])}][${k % shape[1]}]`)
        : shape.length === 1 ? componentLabels(this.format, field, count, this.conventions) : [field];
      const old = this.values[field] || [];
      this.inputs[field] = labels.map((label, k) => el("input", {
        type: "text", inputMode: "decimal", size: 9, value: old[k] ?? "", title: `${field}${shape.length ? " " + label : ""}`,
        "data-field": field, "data-component": k, "aria-label": `${field} ${label}`,
      }));
      for (const input of this.inputs[field]) input.addEventListener("input", () => this.onInput(this));
      const grid = el("div", { className: `components shape-${shape.join("x") || "scalar"}` },
        labels.map((label, k) => el("label", {}, el("span", { className: "component-label", textContent: label }), this.inputs[field][k])));
      this.fieldErrors[field] = el("p", { className: "error field-error", "data-error-for": field, hidden: true });
      return el("fieldset", { className: "field", "data-field": field },
        el("legend", {}, el("code", { textContent: field }), el("span", { className: "shape", textContent: ` ${description}` })),
        grid, this.fieldErrors[field]);
    });

    this.conventionErrors = el("p", { className: "error field-error", "data-error-for": "conventions", hidden: true });
    this.formError = el("p", { className: "error form-error", "data-error-for": "rotation", hidden: true });
    this.warningSlot = el("ul", { className: "warnings", hidden: true });
    this.root.replaceChildren(
      el("div", { className: "row" }, el("label", {}, "format ", formatSelect), ...conventions),
      el("p", { className: "hint description", textContent: plainWords(info.description) }),
      this.conventionErrors, ...fields, this.formError, this.warningSlot,
    );
  }

  currentValues() {
    return Object.fromEntries(Object.entries(this.inputs).map(([field, inputs]) => [field, inputs.map((i) => i.value)]));
  }

  clearErrors() {
    this.root.querySelectorAll(".error").forEach((node) => { node.hidden = true; node.textContent = ""; });
    this.root.querySelectorAll("[aria-invalid]").forEach((node) => node.removeAttribute("aria-invalid"));
  }

  /** Put each API error next to the field its `loc` names (after `prefix`), or under the form. */
  showErrors(errors, prefix = ["body", "rotation"]) {
    this.clearErrors();
    const fields = Object.keys(this.info.fields);
    const conventions = Object.keys(this.info.conventions);
    for (const { loc = [], message } of errors) {
      const rest = startsWith(loc, prefix) ? loc.slice(prefix.length) : loc;
      const at = rest.findIndex((part) => fields.includes(part) || conventions.includes(part));
      let slot = this.formError;
      if (at >= 0 && fields.includes(rest[at])) {
        const field = rest[at];
        slot = this.fieldErrors[field];
        const indices = rest.slice(at + 1).filter((part) => Number.isInteger(part));
        const width = this.inputs[field].length > 1 && indices.length === 2 ? Math.sqrt(this.inputs[field].length) : 0;
        const k = indices.length === 0 ? null : width ? indices[0] * width + indices[1] : indices[0];
        const marked = k === null || !this.inputs[field][k] ? this.inputs[field] : [this.inputs[field][k]];
        marked.forEach((input) => input.setAttribute("aria-invalid", "true"));
      } else if (at >= 0) {
        slot = this.conventionErrors;
      }
      slot.hidden = false;
      const text = plainWords(message);
      if (slot.textContent.split("\n").includes(text)) continue;
      slot.textContent = slot.textContent ? `${slot.textContent}\n${text}` : text;
    }
  }

  /**
   * The API's warnings about this input, one per code, in plain words. A radian angle that looks like
   * degrees gets a button that reads the same numbers as degrees.
   */
  showWarnings(warnings) {
    const seen = new Set();
    const items = warnings.filter((w) => !seen.has(w.code) && seen.add(w.code)).map((w) => {
      const item = el("li", { className: "warning", "data-code": w.code, textContent: plainWords(w.message) });
      if (w.code === DEGREES_HINT && this.info.conventions.unit?.values.includes("deg")) {
        const button = el("button", { type: "button", className: "small", textContent: "Switch to degrees", "data-action": "switch-to-degrees" });
        button.addEventListener("click", () => this.setConvention("unit", "deg"));
        item.append(" ", button);
      }
      return item;
    });
    this.warningSlot.replaceChildren(...items);
    this.warningSlot.hidden = items.length === 0;
  }

  /** Set one convention, keeping the numbers typed (so they are read anew), and fire onInput. */
  setConvention(name, value) {
    this.values = this.currentValues();
    this.conventions[name] = value;
    this.render();
    this.onInput(this);
  }
}

/** The code of the API's warning that a radian angle looks like degrees. */
export const DEGREES_HINT = "angle_looks_like_degrees";

/** A number for an input box: 12 significant digits (no 0.30000000000000004), never "-0". */
function inputNumber(x) {
  if (typeof x !== "number") return x;
  const rounded = Number(x.toPrecision(12));
  return String(Object.is(rounded, -0) ? 0 : rounded);
}

function startsWith(loc, prefix) {
  return prefix.every((part, i) => loc[i] === part);
}

function pick(object, keys) {
  return Object.fromEntries(keys.filter((k) => object[k] !== undefined).map((k) => [k, object[k]]));
}
