// A three.js view of rotations: a labelled world axis triad and one coloured box
// per rotation. Rotations arrive as wxyz quaternions from the API; the page does
// no rotation math of its own. It renders on demand, not in a loop.

import * as THREE from "../vendor/three.module.js";
import { OrbitControls } from "../vendor/OrbitControls.js";

// BoxGeometry's material order: +x, -x, +y, -y, +z, -z.
const FACE_COLOURS = [0xd94f3d, 0x6e241b, 0x3f9e4d, 0x1d4d25, 0x2f7fd1, 0x163c66];
export const AXIS_COLOURS = { X: 0xc0392b, Y: 0x27ae60, Z: 0x2471a3 };
const BOX_SIZE = [1.6, 1.0, 0.5];
/** The point whose path is drawn as a trail: the tip of the box's +x half-axis, a little beyond it. */
const NOSE = new THREE.Vector3(1.5, 0, 0);
/** Narrowest cell of the side-by-side grid, in CSS pixels. */
const MIN_CELL_WIDTH = 170;

function label(text, colour, scale = 0.32) {
  const canvas = document.createElement("canvas");
  canvas.width = 128;
  canvas.height = 64;
  const context = canvas.getContext("2d");
  context.font = "bold 44px system-ui, sans-serif";
  context.textAlign = "center";
  context.textBaseline = "middle";
  context.fillStyle = `#${new THREE.Color(colour).getHexString()}`;
  context.fillText(text, 64, 34);
  const texture = new THREE.CanvasTexture(canvas);
  texture.colorSpace = THREE.SRGBColorSpace;
  const sprite = new THREE.Sprite(new THREE.SpriteMaterial({ map: texture, depthTest: false }));
  sprite.scale.set(scale * 2, scale, 1);
  sprite.renderOrder = 10;
  return sprite;
}

function toQuaternion([w, x, y, z]) {
  return new THREE.Quaternion(x, y, z, w);
}

class Body {
  constructor(scene, { tint = null, translucent = false } = {}) {
    this.group = new THREE.Group();
    const geometry = new THREE.BoxGeometry(...BOX_SIZE);
    const materials = translucent && tint !== null
      ? new THREE.MeshLambertMaterial({ color: tint, transparent: true, opacity: 0.28, depthWrite: false })
      : FACE_COLOURS.map((color) => new THREE.MeshLambertMaterial({ color }));
    this.box = new THREE.Mesh(geometry, materials);
    const edges = new THREE.LineSegments(new THREE.EdgesGeometry(geometry),
      new THREE.LineBasicMaterial({ color: tint ?? 0x222222 }));
    this.box.add(edges);
    this.group.add(this.box);
    this.trail = null;
    this.tint = tint ?? 0x222222;
    scene.add(this.group);
  }

  setQuaternion(wxyz) {
    this.box.quaternion.copy(toQuaternion(wxyz));
  }

  /** Draw the path of the box's nose over `quaternions` (a motion's samples). */
  setTrail(quaternions) {
    if (this.trail) {
      this.group.remove(this.trail);
      this.trail.geometry.dispose();
    }
    const points = quaternions.map((q) => NOSE.clone().applyQuaternion(toQuaternion(q)));
    this.trail = new THREE.Line(new THREE.BufferGeometry().setFromPoints(points),
      new THREE.LineBasicMaterial({ color: this.tint }));
    this.group.add(this.trail);
  }

  dispose(scene) {
    scene.remove(this.group);
    this.group.traverse((node) => {
      node.geometry?.dispose();
      [node.material].flat().forEach((m) => { m?.map?.dispose(); m?.dispose(); });
    });
  }
}

/**
 * A scene drawn on demand in one canvas, in cells that share its camera: a renderer, the lights, an orbiting
 * camera (z up) and at most one frame per animation frame. Subclasses give their cells (`cells`) and, for each,
 * its zoom and what it shows (`showCell`).
 */
export class CellStage {
  /**
   * @param {HTMLCanvasElement} canvas
   * @param {{ambient: number, direct: number, light: number[], fov: number, eye: number[]}} setup
   *   the lights' intensities, the directional light's position, the camera's field of view and position.
   */
  constructor(canvas, { ambient, direct, light, fov, eye }) {
    this.canvas = canvas;
    // preserveDrawingBuffer keeps the last frame readable for screenshots and pixel checks.
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
    this.renderer.setClearColor(0xf4f6f9);
    this.renderer.setScissorTest(true);
    this.scene = new THREE.Scene();
    this.scene.add(new THREE.AmbientLight(0xffffff, ambient));
    const sun = new THREE.DirectionalLight(0xffffff, direct);
    sun.position.set(...light);
    this.scene.add(sun);
    this.camera = new THREE.PerspectiveCamera(fov, 1, 0.1, 100);
    this.camera.up.set(0, 0, 1);
    this.camera.position.set(...eye);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.addEventListener("change", () => this.requestRender());
    this.pending = false;
    new ResizeObserver(() => this.requestRender()).observe(canvas);
  }

  /** Cells as [column, row, columns, rows]: one, the whole canvas. */
  cells() {
    return [[0, 0, 1, 1]];
  }

  /** Before cell `i` of `count` is drawn, `w` by `h` pixels: set the camera's zoom and what the cell shows. */
  showCell(i, count, w, h) {}

  requestRender() {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => {
      this.pending = false;
      this.render();
    });
  }

  render() {
    const width = this.canvas.clientWidth;
    const height = this.canvas.clientHeight;
    if (!width || !height) return;
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    this.renderer.setSize(width, height, false);
    // Clear the whole canvas first: a cell grid may not cover it all.
    this.renderer.setViewport(0, 0, width, height);
    this.renderer.setScissor(0, 0, width, height);
    this.renderer.clear();
    const cells = this.cells();
    cells.forEach(([column, row, columns, rows], i) => {
      const w = width / columns;
      const h = height / rows;
      const x = column * w;
      const y = height - (row + 1) * h;
      this.renderer.setViewport(x, y, w, h);
      this.renderer.setScissor(x, y, w, h);
      this.camera.aspect = w / h;
      this.showCell(i, cells.length, w, h);
      this.camera.updateProjectionMatrix();
      this.renderer.render(this.scene, this.camera);
    });
  }
}

export class RotationView extends CellStage {
  /**
   * @param {HTMLCanvasElement} canvas
   * @param {{triad?: boolean}} options  triad: draw the labelled world axes X, Y, Z (the frame view draws its own).
   */
  constructor(canvas, { triad = true } = {}) {
    super(canvas, { ambient: 1.6, direct: 2.2, light: [3, 2, 5], fov: 38, eye: [5.9, 4.3, 3.4] });
    this.controls.target.set(0, 0, 0.3);
    this.controls.update();
    if (triad) this.addTriad();
    this.bodies = [];
    this.arrows = [];
    this.layout = "overlay";
  }

  addTriad() {
    for (const [name, dir] of [["X", [1, 0, 0]], ["Y", [0, 1, 0]], ["Z", [0, 0, 1]]]) {
      const direction = new THREE.Vector3(...dir);
      this.scene.add(new THREE.ArrowHelper(direction, new THREE.Vector3(), 2.0, AXIS_COLOURS[name], 0.16, 0.08));
      const tag = label(name, AXIS_COLOURS[name]);
      tag.position.copy(direction.multiplyScalar(2.25));
      this.scene.add(tag);
    }
  }

  /** Replace the boxes: one per entry of `specs` ({tint, translucent}). */
  setBodies(specs) {
    this.bodies.forEach((body) => body.dispose(this.scene));
    this.bodies = specs.map((spec) => new Body(this.scene, spec));
    this.requestRender();
    return this.bodies;
  }

  /** Show each rotation (wxyz) on its box. */
  setQuaternions(quaternions) {
    quaternions.forEach((q, i) => q && this.bodies[i]?.setQuaternion(q));
    this.requestRender();
  }

  /** Arrows through the origin: [{direction: [x, y, z], colour, text, length?}]; by default each a little shorter. */
  setArrows(arrows) {
    this.arrows.forEach((node) => { this.scene.remove(node); node.traverse((n) => { n.geometry?.dispose(); n.material?.map?.dispose(); n.material?.dispose(); }); });
    this.arrows = arrows.flatMap(({ direction, colour, text, length: given }, i) => {
      const dir = new THREE.Vector3(...direction).normalize();
      const length = given ?? 1.75 - 0.12 * i;
      const arrow = new THREE.ArrowHelper(dir, new THREE.Vector3(), length, colour, 0.2, 0.11);
      const tag = label(text, colour, 0.26);
      tag.position.copy(dir.clone().multiplyScalar(length + 0.22));
      return [arrow, tag];
    });
    this.arrows.forEach((node) => this.scene.add(node));
    this.requestRender();
  }

  /** "overlay": every box in one picture. "side": a grid of cells, one box each. */
  setLayout(layout) {
    this.layout = layout;
    this.requestRender();
  }

  /** Cells of the side-by-side grid as [column, row, columns, rows], one per box. */
  cells() {
    const n = this.bodies.length;
    if (this.layout !== "side" || n < 2) return [[0, 0, 1, 1]];
    // Cells at least MIN_CELL_WIDTH wide, so that a narrow canvas (a phone) stacks them in more rows.
    const fit = Math.max(1, Math.floor(this.canvas.clientWidth / MIN_CELL_WIDTH));
    const columns = Math.min(fit, n <= 3 ? n : Math.ceil(n / 2));
    const rows = Math.ceil(n / columns);
    return this.bodies.map((_, i) => [i % columns, Math.floor(i / columns), columns, rows]);
  }

  showCell(i, count, w, h) {
    // Narrow cells zoom out to keep the triad in view; grid cells are small, so zoom in a little.
    this.camera.zoom = Math.min(1, (w / h) / 1.1) * (count > 1 ? 1.3 : 1);
    if (count > 1) this.bodies.forEach((body, j) => { body.group.visible = j === i; });
    else this.bodies.forEach((body) => { body.group.visible = true; });
  }
}
