// The 3-D view: the wasm Viewer on the canvas, pointer controls, the colour modes, the votes, the
// fit toggle, the camera images, all read from a `PredictionRecord` (web/src/protocol.rs) as it is,
// or from a dense step's `DenseStepRecord` (web/src/protocol/dense.rs): its points, the gripper
// after the step, the gripper's path so far (the canvas's `data-path-points` says how many positions
// are drawn) and the direction of motion as an arrow. It redraws only when something changed.
import { Viewer, weightColors, viridisCss } from './pkg/sgrv2_web.js';

const VOTES = 32;
// The direction arrow's length (metres): longer than a step (3 cm at most), so that it reads.
const ARROW_M = 0.1;
const empty = { f32: new Float32Array(0), f64: new Float64Array(0), u8: new Uint8Array(0) };
const pose = (g) => (g ? [...g.position, ...g.quaternion, g.gripperOpen ? 1 : 0] : []);

export class View {
  constructor(canvas, camerasElement, bounds) {
    this.canvas = canvas;
    this.camerasElement = camerasElement;
    this.bounds = bounds;
    this.viewer = new Viewer(canvas);
    this.prediction = null;
    this.colorMode = 'rgb';
    this.showVotes = false;
    this.fitApplied = true;
    this.frameRequested = false;
    this.drawn = 0;
    document.getElementById('scale-bar').style.background = viridisCss();
    this.bindPointer();
    new ResizeObserver(() => this.resize()).observe(canvas);
    this.resize();
  }

  bindPointer() {
    let last = null;
    this.canvas.addEventListener('contextmenu', (e) => e.preventDefault());
    this.canvas.addEventListener('pointerdown', (e) => {
      last = { x: e.clientX, y: e.clientY, pan: e.shiftKey || e.button === 2 };
      this.canvas.setPointerCapture(e.pointerId);
    });
    this.canvas.addEventListener('pointermove', (e) => {
      if (!last) return;
      const [dx, dy] = [e.clientX - last.x, e.clientY - last.y];
      last.x = e.clientX;
      last.y = e.clientY;
      if (last.pan) this.viewer.pan(dx, dy);
      else this.viewer.orbit(dx, dy);
      this.requestFrame();
    });
    const end = () => { last = null; };
    this.canvas.addEventListener('pointerup', end);
    this.canvas.addEventListener('pointercancel', end);
    this.canvas.addEventListener('wheel', (e) => {
      e.preventDefault();
      this.viewer.zoom(e.deltaY);
      this.requestFrame();
    }, { passive: false });
  }

  resize() {
    const ratio = window.devicePixelRatio || 1;
    const width = Math.max(1, Math.round(this.canvas.clientWidth * ratio));
    const height = Math.max(1, Math.round(this.canvas.clientHeight * ratio));
    if (this.canvas.width !== width || this.canvas.height !== height) {
      this.canvas.width = width;
      this.canvas.height = height;
    }
    this.viewer.resize(width, height);
    this.requestFrame();
  }

  resetView() {
    this.viewer.resetView();
    this.requestFrame();
  }

  requestFrame() {
    if (this.frameRequested) return;
    this.frameRequested = true;
    requestAnimationFrame(() => {
      this.frameRequested = false;
      this.viewer.render();
      this.drawn += 1;
      this.onDrawn?.();
    });
  }

  show(prediction) {
    this.prediction = prediction;
    // A fitted scan is drawn in its own frame when the fit is undone: the viewer draws everything
    // through the fit's inverse (the crate computes it: `fit.undoMatrix`).
    const fit = prediction.fit;
    this.viewer.setFrame(new Float64Array(fit && !this.fitApplied ? fit.undoMatrix : []));
    this.viewer.setPoints(prediction.cloud.xyz, prediction.cloud.colors);
    this.viewer.setGrippers(new Float64Array(pose(prediction)), new Float64Array(pose(prediction.truth)));
    this.viewer.setBounds(new Float64Array(this.bounds.min), new Float64Array(this.bounds.max));
    this.setPath(empty.f32);
    this.viewer.setDirection(empty.f64, empty.f64, 0);
    this.applyColors();
    this.applyVotes();
    this.showCameras(prediction.cameras);
  }

  // A dense run's `DenseStartRecord` (no points yet) or `DenseStepRecord`.
  showDense(record) {
    this.prediction = record;
    this.viewer.setFrame(empty.f64);
    const { cloud } = record;
    this.viewer.setPoints(cloud ? cloud.xyz : empty.f32, cloud ? cloud.colors : empty.u8);
    this.viewer.setGrippers(new Float64Array(pose(record.gripper)), empty.f64);
    this.viewer.setBounds(new Float64Array(this.bounds.min), new Float64Array(this.bounds.max));
    this.setPath(record.path);
    this.viewer.setDirection(new Float64Array(record.from ?? []), new Float64Array(record.direction ?? []), ARROW_M);
    this.applyColors();
    this.applyVotes();
    this.showCameras(record.cameras);
  }

  setPath(xyz) {
    this.canvas.dataset.pathPoints = this.viewer.setPath(xyz);
  }

  setColorMode(mode) {
    this.colorMode = mode;
    this.applyColors();
  }

  setVotes(on) {
    this.showVotes = on;
    this.applyVotes();
  }

  setFitApplied(on) {
    this.fitApplied = on;
    if (this.prediction && !this.prediction.path) this.show(this.prediction);
  }

  // RGB, a head's weights (viridis, with the scale), or the semantic features' principal
  // components as RGB (RGB itself for a model without a semantic branch, said in the legend).
  applyColors() {
    const p = this.prediction;
    const semantic = this.colorMode === 'semantic';
    document.getElementById('scale').hidden = this.colorMode === 'rgb' || semantic;
    const note = document.getElementById('semantic-note');
    if (!p?.cloud) return;
    const { xyz, colors, weights } = p.cloud;
    const hasSemantic = p.cloud.semantic?.length === xyz.length;
    note.hidden = !semantic || hasSemantic;
    if (semantic) {
      this.viewer.setColors(hasSemantic ? p.cloud.semantic : colors);
    } else {
      const head = weights[this.colorMode];
      const usable = head && head.length * 3 === xyz.length;
      this.viewer.setColors(this.colorMode === 'rgb' || !usable ? colors : weightColors(head));
    }
    this.requestFrame();
  }

  applyVotes() {
    const p = this.prediction;
    if (!p?.cloud || !this.showVotes || p.cloud.targets.length !== p.cloud.xyz.length || (p.path && !p.from)) {
      this.viewer.setVotes(new Float32Array(0));
      this.requestFrame();
      return;
    }
    const { xyz, targets, weights } = p.cloud;
    // A keyframe model's translation votes: from each point to its target. A dense model's direction
    // votes: rays from the gripper towards each point's target, shorter than the arrow (the direction
    // the weights aggregate them into), so that its head shows.
    const dense = !weights.translation;
    const w = dense ? weights.direction : weights.translation;
    const order = [...w.keys()].sort((a, b) => w[b] - w[a]).slice(0, VOTES);
    const segments = new Float32Array(order.length * 6);
    order.forEach((i, k) => {
      const start = dense ? p.from : [0, 1, 2].map((a) => xyz[i * 3 + a]);
      const ray = [0, 1, 2].map((a) => targets[i * 3 + a] - start[a]);
      const scale = dense ? (0.6 * ARROW_M) / Math.max(Math.hypot(...ray), 1e-9) : 1;
      for (let a = 0; a < 3; a++) {
        segments[k * 6 + a] = start[a];
        segments[k * 6 + 3 + a] = start[a] + ray[a] * scale;
      }
    });
    this.viewer.setVotes(segments);
    this.requestFrame();
  }

  showCameras(cameras) {
    this.camerasElement.replaceChildren(...(cameras || []).map((camera) => {
      const figure = document.createElement('figure');
      const canvas = document.createElement('canvas');
      canvas.width = camera.width;
      canvas.height = camera.height;
      const rgba = new Uint8ClampedArray(camera.rgba.buffer, camera.rgba.byteOffset, camera.rgba.byteLength);
      canvas.getContext('2d').putImageData(new ImageData(rgba, camera.width, camera.height), 0, 0);
      const caption = document.createElement('figcaption');
      caption.textContent = camera.name;
      figure.append(canvas, caption);
      return figure;
    }));
  }
}
