// 5. Skinning: a cylinder on two bones, twisted, skinned by the linear blend of
// matrices and by dual-quaternion linear blending (DLB) side by side, so the
// linear blend's "candy-wrapper" collapse shows as the twist grows. Every
// skinned vertex and every determinant comes from POST /v1/transforms/blend;
// the page only draws the points and sums the mesh's volume and the middle
// ring's area from them.
//
// Drawing cost is bounded: the mesh is fixed (RINGS x SIDES vertices), new
// points are written into the existing buffers, a frame is drawn at most once
// per animation frame, and at most one pair of requests is in flight (a
// slider dragged meanwhile sends only its latest twist when they return).

import * as THREE from "../vendor/three.module.js";
import { ApiError, postJson } from "./api.js";
import { announce, el, plainWords } from "./format.js";
import { CellStage } from "./view3d.js";

const RINGS = 29; // odd, so that one ring sits at x = 0, where both weights are 1/2
const SIDES = 24;
const LENGTH = 4;
const RADIUS = 0.55;
const MIDDLE = (RINGS - 1) / 2;
const METHODS = [
  { method: "linear", title: "Linear blend of matrices", colour: 0xd9822b, css: "#d9822b" },
  { method: "dlb", title: "Dual-quaternion blend (DLB)", colour: 0x2f7fd1, css: "#2f7fd1" },
];
/** Narrowest cell of the two, in CSS pixels; a narrower canvas stacks them. */
const MIN_CELL_WIDTH = 300;

/**
 * The rest mesh: RINGS rings of SIDES vertices along x from -2 to 2 and a
 * centre vertex closing each end, outward-facing triangles, and each vertex's
 * weights [bone 0, bone 1]: bone 1's rises smoothly over the middle half.
 */
function restMesh() {
  const points = [];
  for (let i = 0; i < RINGS; i++) {
    const x = -LENGTH / 2 + (LENGTH * i) / (RINGS - 1);
    for (let j = 0; j < SIDES; j++) {
      const a = (2 * Math.PI * j) / SIDES;
      points.push([x, RADIUS * Math.cos(a), RADIUS * Math.sin(a)]);
    }
  }
  points.push([-LENGTH / 2, 0, 0], [LENGTH / 2, 0, 0]);
  const weights = points.map(([x]) => {
    const s = Math.min(1, Math.max(0, (x + 1) / 2));
    const w = Number((s * s * (3 - 2 * s)).toFixed(6));
    return [1 - w, w];
  });
  const triangles = [];
  for (let i = 0; i < RINGS - 1; i++) {
    for (let j = 0; j < SIDES; j++) {
      const a = i * SIDES + j;
      const b = i * SIDES + ((j + 1) % SIDES);
      triangles.push([a, b, a + SIDES], [b, b + SIDES, a + SIDES]);
    }
  }
  const first = RINGS * SIDES;
  const top = (RINGS - 1) * SIDES;
  for (let k = 0; k < SIDES; k++) {
    triangles.push([first, (k + 1) % SIDES, k], [first + 1, top + k, top + ((k + 1) % SIDES)]);
  }
  // The wireframe: each ring and each line along the cylinder.
  const edges = [];
  for (let i = 0; i < RINGS; i++) {
    for (let j = 0; j < SIDES; j++) {
      edges.push(i * SIDES + j, i * SIDES + ((j + 1) % SIDES));
      if (i + 1 < RINGS) edges.push(i * SIDES + j, (i + 1) * SIDES + j);
    }
  }
  return { points, weights, triangles, edges };
}

/** The volume enclosed by a closed, outward-facing triangle mesh (divergence theorem). */
export function volume(points, triangles) {
  let total = 0;
  for (const [a, b, c] of triangles) {
    const [p, q, r] = [points[a], points[b], points[c]];
    total += p[0] * (q[1] * r[2] - q[2] * r[1]) - p[1] * (q[0] * r[2] - q[2] * r[0]) + p[2] * (q[0] * r[1] - q[1] * r[0]);
  }
  return total / 6;
}

/** The area of ring `i` seen along x (the shoelace formula in the yz plane; both blends keep x). */
function ringArea(points, i) {
  let twice = 0;
  for (let j = 0; j < SIDES; j++) {
    const p = points[i * SIDES + j];
    const q = points[i * SIDES + ((j + 1) % SIDES)];
    twice += p[1] * q[2] - p[2] * q[1];
  }
  return Math.abs(twice) / 2;
}

/** The two bones: the identity, and a turn of `twist` degrees about the cylinder's axis. */
const bones = (twist) => ({
  format: "pose",
  rotation: { format: "axis_angle", axis: [[1, 0, 0], [1, 0, 0]], angle: [0, twist], unit: "deg" },
  translation: [[0, 0, 0], [0, 0, 0]],
});

class Stage extends CellStage {
  constructor(canvas, mesh) {
    super(canvas, { ambient: 1.2, direct: 2.4, light: [2, -3, 5], fov: 30, eye: [2.4, -6.2, 2.6] });
    const index = mesh.triangles.flat();
    this.bodies = METHODS.map(({ colour }) => {
      // One position buffer per body, shared by its surface and its wireframe, rewritten in place.
      const position = new THREE.Float32BufferAttribute(mesh.points.flat(), 3);
      position.setUsage(THREE.DynamicDrawUsage);
      const surface = new THREE.BufferGeometry();
      surface.setAttribute("position", position);
      surface.setIndex(index);
      surface.computeVertexNormals();
      const wire = new THREE.BufferGeometry();
      wire.setAttribute("position", position);
      wire.setIndex(mesh.edges);
      const body = new THREE.Mesh(surface, new THREE.MeshLambertMaterial({ color: colour, side: THREE.DoubleSide }));
      body.add(new THREE.LineSegments(wire, new THREE.LineBasicMaterial({ color: 0x1d2330, transparent: true, opacity: 0.25 })));
      this.scene.add(body);
      return body;
    });
  }

  setPoints(i, points) {
    const surface = this.bodies[i].geometry;
    const position = surface.getAttribute("position");
    points.forEach(([x, y, z], k) => position.setXYZ(k, x, y, z));
    position.needsUpdate = true;
    surface.computeVertexNormals();
    surface.computeBoundingSphere();
    this.requestRender();
  }

  /** Cells as [column, row, columns, rows]: side by side, or stacked on a narrow canvas. */
  cells() {
    const columns = this.canvas.clientWidth >= 2 * MIN_CELL_WIDTH ? 2 : 1;
    return METHODS.map((_, i) => (columns === 2 ? [i, 0, 2, 1] : [0, i, 1, 2]));
  }

  showCell(i, count, w, h) {
    // A tall cell zooms out to keep the whole length of the cylinder in view; a wide, low one zooms in.
    this.camera.zoom = Math.min(1.4, (w / h) / 1.35);
    this.bodies.forEach((body, j) => { body.visible = i === j; });
  }
}

/** How many rows a warning says are no rigid transform: 1 for `not_rigid`, the count of its `more_warnings`. */
function notRigidCount(warning) {
  if (warning.code === "not_rigid") return 1;
  const more = /^(\d+) more `not_rigid`/.exec(warning.message);
  return warning.code === "more_warnings" && more ? Number(more[1]) : 0;
}

const percent = (x) => `${(100 * x).toFixed(1)} %`;

export function setupSkinning() {
  const mesh = restMesh();
  const restVolume = volume(mesh.points, mesh.triangles);
  const restArea = ringArea(mesh.points, MIDDLE);
  const slider = document.getElementById("skin-twist");
  const readout = document.getElementById("skin-twist-value");
  const results = document.getElementById("skin-results");
  const labels = document.getElementById("skin-labels");
  const error = document.getElementById("skin-error");
  const section = document.getElementById("skinning");
  let stage = null;
  let busy = false;
  let waiting = false; // the slider moved while a pair of requests was in flight

  const blend = (twist) => Promise.all(METHODS.map(({ method }) =>
    postJson("/v1/transforms/blend", { bones: bones(twist), weights: mesh.weights, method, points: mesh.points })));

  function placeLabels() {
    const cells = stage.cells();
    labels.replaceChildren(...METHODS.map(({ method, title, css }, i) => {
      const [column, row, columns, rows] = cells[i];
      const tag = el("span", { className: "viewport-label", textContent: title, "data-method": method });
      // The method's colour marks the label; its text keeps the page's ink, for contrast.
      tag.style.borderLeftColor = css;
      tag.style.left = `${(column / columns) * 100}%`;
      tag.style.maxWidth = `${100 / columns}%`;
      tag.style.top = `${(row / rows) * 100}%`;
      return tag;
    }));
  }

  function show(twist, replies, final) {
    const rows = replies.map((reply, i) => {
      stage.setPoints(i, reply.points);
      const kept = volume(reply.points, mesh.triangles) / restVolume;
      const middle = ringArea(reply.points, MIDDLE) / restArea;
      const determinants = reply.determinants;
      const smallest = determinants ? Math.min(...determinants) : 1;
      const notRigid = reply.warnings.reduce((n, w) => n + notRigidCount(w), 0);
      return { ...METHODS[i], kept, middle, smallest, notRigid };
    });
    results.replaceChildren(...rows.map(({ method, title, kept, middle, smallest, notRigid }) => {
      const detail = method === "linear"
        ? `smallest det ${smallest.toFixed(3)}; ${notRigid} of ${mesh.points.length} vertices' blends are not rigid`
        : "every blend is rigid (det 1)";
      return el("tr", { "data-method": method },
        el("td", { textContent: title }),
        el("td", { textContent: percent(kept), "data-volume": kept.toFixed(4) }),
        el("td", { textContent: percent(middle), "data-middle": middle.toFixed(4) }),
        el("td", { textContent: detail, "data-det": smallest.toFixed(4) }));
    }));
    const [linear, dlb] = rows;
    results.closest("table").dataset.twist = String(twist);
    if (!final) return;
    announce(`Twist ${twist}°: the linear blend keeps ${percent(linear.kept)} of the volume and ${percent(linear.middle)} `
      + `of the middle ring; DLB keeps ${percent(dlb.kept)} and ${percent(dlb.middle)}`);
  }

  /**
   * Blend for the slider's twist. While a pair of requests is in flight, a
   * slider move only marks the results stale; when the pair returns, its
   * results are drawn and the slider's twist of that moment is sent.
   */
  async function update() {
    const twist = Number(slider.value);
    readout.textContent = `${twist}°`;
    section.dataset.state = "pending";
    [results.closest("table"), labels].forEach((node) => node.classList.add("stale"));
    if (busy) {
      waiting = true;
      return;
    }
    busy = true;
    waiting = false;
    stage ??= new Stage(document.getElementById("skin-3d"), mesh);
    placeLabels();
    let replies = null;
    try {
      replies = await blend(twist);
      error.hidden = true;
    } catch (caught) {
      if (!(caught instanceof ApiError)) throw caught;
      error.hidden = false;
      error.textContent = plainWords(caught.errors.map((e) => e.message).join("\n"));
    } finally {
      busy = false;
    }
    if (replies) show(twist, replies, !waiting);
    if (waiting) {
      update();
      return;
    }
    if (!replies) {
      section.dataset.state = "error";
      announce(`Not blended: ${error.textContent}`);
      return;
    }
    [results.closest("table"), labels].forEach((node) => node.classList.remove("stale"));
    section.dataset.state = "ok";
  }

  slider.addEventListener("input", update);
  // A hidden canvas has no size: the first blend waits until the tab is shown, and a resize lays out again.
  const canvas = document.getElementById("skin-3d");
  new ResizeObserver(() => {
    if (!canvas.clientWidth) return;
    if (!stage) update();
    else { placeLabels(); stage.requestRender(); }
  }).observe(canvas);
}
