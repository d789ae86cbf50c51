// The DVR quarter: frames rendered by the server for the current TF and camera. Dragging
// rotates (azimuth, elevation) with small frames, shaded like the full one (at 128 x 128
// shading adds a few ms), so each arrives quickly; on release, and after a wheel zoom
// settles, the full-size frame follows. Only the newest
// request waits: an older frame still in flight is shown but nothing queues behind it. A
// click (no drag) picks the viewing ray under the pointer.
import { DRAG_PIXELS, canvasPoint } from './pointer.js';

const PREVIEW_SIZE = 128;

export class DvrView {
  // events: { onPick(x, y, camera), onFrame(kind, ms) }
  constructor(canvas, render, events) {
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

  request(preview) {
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
        this.ctx.imageSmoothingEnabled = true;
        this.ctx.drawImage(bitmap, 0, 0, this.canvas.width, this.canvas.height);
        this.canvas.dataset.frames = String(Number(this.canvas.dataset.frames || 0) + 1);
        this.canvas.dataset.lastFrame = job.kind;
        this.events.onFrame(job.kind, performance.now() - start);
      }
    } catch (e) {
      this.events.onError(e);
    } finally {
      this.inFlight = false;
      this.pump();
    }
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
