// The DVR quarter: frames rendered by the server for the current TF and camera. Dragging
// rotates (azimuth, elevation) with small frames, shaded like the full one (at 128 x 128
// shading adds a few ms), so each arrives quickly; on release, and after a wheel zoom
// settles, the full-size frame follows. Only the newest
// request waits: an older frame still in flight is shown but nothing queues behind it. A
// click (no drag) picks the viewing ray under the pointer. A small marker shows the
// patient's axes as the camera sees them.
import { DRAG_PIXELS, canvasPoint } from './pointer.js';

const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
// v rotated by angle a about unit axis k (Rodrigues), as render/camera.cpp does.
function rotate(v, k, a) {
  const c = Math.cos(a), s = Math.sin(a), kv = dot(k, v);
  const cross = [k[1] * v[2] - k[2] * v[1], k[2] * v[0] - k[0] * v[2], k[0] * v[1] - k[1] * v[0]];
  return [0, 1, 2].map((i) => c * v[i] + s * cross[i] + (1 - c) * kv * k[i]);
}

const PREVIEW_SIZE = 128;

export class DvrView {
  // events: { onPick(x, y, camera), onFrame(kind, ms) }
  constructor(canvas, render, events, marker) {
    this.marker = marker;   // canvas for the orientation marker
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d');
    this.render = render;   // (camera, shading) -> Promise<Blob>
    this.events = events;
    this.camera = { azimuth: 0, elevation: 0, zoom: 1 };
    this.inFlight = false;
    this.pending = null;
    this.settle = null;
    this.attach();
  }

  fullCamera() {
    return { ...this.camera, width: this.canvas.width, height: this.canvas.height };
  }

  // After the canvas's backing size changed: the last frame stretched at once, a new one
  // when the size settles.
  resized() {
    if (this.bitmap) this.ctx.drawImage(this.bitmap, 0, 0, this.canvas.width, this.canvas.height);
    clearTimeout(this.settle);
    this.settle = setTimeout(() => this.request(false), 200);
  }

  request(preview) {
    this.drawMarker();
    const size = preview ? PREVIEW_SIZE : null;
    const camera = { ...this.camera, width: size || this.canvas.width, height: size || this.canvas.height };
    this.pending = { camera, shading: true, kind: preview ? 'preview' : 'full' };
    this.pump();
  }

  async pump() {
    if (this.inFlight || !this.pending) return;
    const job = this.pending;
    this.pending = null;
    this.inFlight = true;
    const start = performance.now();
    try {
      const blob = await this.render(job.camera, job.shading);
      if (blob) {
        const bitmap = await createImageBitmap(blob);
        this.bitmap?.close();
        this.bitmap = bitmap;
        this.ctx.imageSmoothingEnabled = true;
        this.ctx.drawImage(bitmap, 0, 0, this.canvas.width, this.canvas.height);
        this.canvas.dataset.frames = String(Number(this.canvas.dataset.frames || 0) + 1);
        this.canvas.dataset.lastFrame = job.kind;
        this.canvas.dataset.frameSize = `${job.camera.width}x${job.camera.height}`;
        this.events.onFrame(job.kind, performance.now() - start);
      }
    } catch (e) {
      this.events.onError(e);
    } finally {
      this.inFlight = false;
      this.pump();
    }
  }

  // The patient's axes (LPS: +x left, +y posterior, +z superior) on the screen, as
  // render/camera.cpp turns the anterior view by elevation, then azimuth (no roll here).
  // Letters: the end of each axis nearer the viewer drawn bright, the far one dim.
  drawMarker() {
    const m = this.marker;
    if (!m) return;
    const ctx = m.getContext('2d'), half = m.width / 2, len = half - 12;
    const el = this.camera.elevation * Math.PI / 180, az = this.camera.azimuth * Math.PI / 180;
    const turn = (v) => rotate(rotate(v, [1, 0, 0], -el), [0, 0, 1], az);
    const right = rotate([1, 0, 0], [0, 0, 1], az), up = turn([0, 0, 1]), forward = turn([0, 1, 0]);
    ctx.clearRect(0, 0, m.width, m.height);
    ctx.font = 'bold 11px sans-serif';
    ctx.textAlign = 'center';
    const ends = [];
    for (const [axis, plus, minus] of [[[1, 0, 0], 'L', 'R'], [[0, 1, 0], 'P', 'A'], [[0, 0, 1], 'S', 'I']])
      for (const [sign, letter] of [[1, plus], [-1, minus]]) {
        const v = axis.map((c) => c * sign);
        ends.push({ letter, x: dot(v, right), y: dot(v, up), depth: dot(v, forward) });
      }
    ends.sort((a, b) => b.depth - a.depth);  // far ends first, so near ones draw over them
    for (const e of ends) {
      const near = e.depth <= 0;
      ctx.strokeStyle = ctx.fillStyle = near ? '#fc6' : 'rgba(255,204,102,0.35)';
      ctx.beginPath();
      ctx.moveTo(half, half);
      ctx.lineTo(half + e.x * len, half - e.y * len);
      ctx.stroke();
      ctx.fillText(e.letter, half + e.x * (len + 6), half - e.y * (len + 6) + 4);
    }
    m.dataset.view = ends.filter((e) => Math.abs(e.x) < 1e-6 && Math.abs(e.y) < 1e-6 && e.depth < 0).map((e) => e.letter).join('');
  }

  attach() {
    const c = this.canvas;
    c.addEventListener('pointerdown', (e) => {
      c.setPointerCapture(e.pointerId);
      const [x, y] = canvasPoint(this.canvas, e);
      this.press = { x, y, camera: { ...this.camera }, moved: false };
    });
    c.addEventListener('pointermove', (e) => {
      const p = this.press;
      if (!p) return;
      const [x, y] = canvasPoint(this.canvas, e);
      if (Math.hypot(x - p.x, y - p.y) >= DRAG_PIXELS) p.moved = true;
      if (!p.moved) return;
      this.camera.azimuth = ((p.camera.azimuth + (x - p.x) * 0.5) % 360 + 540) % 360 - 180;
      this.camera.elevation = Math.max(-89, Math.min(89, p.camera.elevation + (y - p.y) * 0.5));
      this.request(true);
    });
    c.addEventListener('pointerup', (e) => {
      const p = this.press;
      this.press = null;
      if (!p) return;
      if (p.moved) {
        this.request(false);
        return;
      }
      const [x, y] = canvasPoint(this.canvas, e);
      this.events.onPick(x, y, this.fullCamera());
    });
    c.addEventListener('wheel', (e) => {
      e.preventDefault();
      this.camera.zoom = Math.max(0.25, Math.min(8, this.camera.zoom * (e.deltaY > 0 ? 1 / 1.1 : 1.1)));
      this.request(true);
      clearTimeout(this.settle);
      this.settle = setTimeout(() => this.request(false), 250);
    }, { passive: false });
  }
}
