// Small shared helpers: numbers for display, DOM building, the catalogue's shapes.

/** A number for display: at most 6 decimals, no trailing zeros, and never "-0". */
export function formatNumber(x) {
  if (typeof x !== "number") return String(x);
  const rounded = Number(x.toFixed(6));
  return String(Object.is(rounded, -0) ? 0 : rounded);
}

/** A value field (number, vector or matrix) as text. */
export function formatValue(value) {
  if (!Array.isArray(value)) return formatNumber(value);
  if (Array.isArray(value[0])) return value.map((row) => `[${row.map(formatNumber).join(", ")}]`).join("\n");
  return `(${value.map(formatNumber).join(", ")})`;
}

/** document.createElement with properties, attributes (data-*, aria-*) and children. */
export function el(tag, props = {}, ...children) {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(props)) {
    if (value === undefined || value === null || value === false) continue;
    if (key.startsWith("data-") || key.startsWith("aria-") || key === "for" || key === "role") node.setAttribute(key, value);
    else node[key] = value;
  }
  node.append(...children.flat().filter((child) => child !== undefined && child !== null));
  return node;
}

/**
 * The shape of one rotation's value field from the catalogue's description:
 * "number, or (N,) numbers" -> [], "(4,) or (N, 4), ..." -> [4], "(3, 3) or (N, 3, 3)" -> [3, 3].
 */
export function fieldShape(description) {
  const match = /^\((\d+),\s*(\d+)?\)/.exec(description);
  if (!match) return [];
  return match[2] ? [Number(match[1]), Number(match[2])] : [Number(match[1])];
}

/** Label for each component of a vector field, given the rotation's conventions. */
export function componentLabels(format, field, length, conventions) {
  if (format === "quaternion") return [...(conventions.order || "wxyz")];
  if (format === "euler") return [...(conventions.sequence || "???")].map((axis, i) => `[${i}] about ${axis}`);
  if (length === 2) return ["re", "im"];
  if (length === 3) return ["x", "y", "z"];
  return Array.from({ length }, (_, i) => `[${i}]`);
}

/** An API message in plain words: its `code` quotes dropped ("send `unit: deg`" -> "send unit: deg"). */
export function plainWords(message) {
  return String(message).replace(/`([^`]*)`/g, "$1");
}

/** Say `text` in the page's live region (role=status), for screen readers. */
export function announce(text) {
  const region = document.getElementById("announcer");
  if (region && region.textContent !== text) region.textContent = text;
}
