// One slice view of the quarter view: the volume's slices scrolled client-side from the raw
// voxels (a 64 Ki-entry window/level lookup table makes a frame one pass over the slice),
// the linked crosshair, the rubber-band line that starts a query, and the query line with
// its per-sample labels, the patient directions at the edges, the value under the pointer,
// and the view's own zoom and pan.
import { DRAG_PIXELS, canvasPoint } from './pointer.js';

export class SliceView {
  // `worldAxis`: 2 axial, 1 coronal, 0 sagittal. `events`: { onCursor(idx), onLine(fromMm, toMm,
  // add), onWindow(level, width) }; `add`: the line joins the current query (Shift held).
  constructor(canvas, worldAxis, state, events) {
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d');
    this.worldAxis = worldAxis;
    this.state = state;   // shared: volume, cursor (voxel index), window, lut, lines
    this.events = events;
    this.band = null;     // the rubber band being drawn, in canvas pixels
    this.zoom = 1;        // over the fit of the whole slice
    this.pan = [0, 0];    // canvas pixels
    this.hover = null;    // voxel index under the pointer, when over the image
    this.framesDrawn = 0;
    this.drawQueued = false;
    this.attach();
  }

  setVolume(volume) {
    this.volume = volume;
    this.frame = volume.frame(this.worldAxis);
    const { ax, ay } = this.frame;
    this.cols = volume.dims[ax];
    this.rows = volume.dims[ay];
    this.image = new ImageData(this.cols, this.rows);
    this.offscreen = new OffscreenCanvas(this.cols, this.rows);
    this.resize();
  }

  resize() {
    if (!this.volume) return;
    const { ax, ay } = this.frame;
    const s = this.volume.spacing;
    const wmm = this.cols * s[ax], hmm = this.rows * s[ay];
    const scale = Math.min(this.canvas.width / wmm, this.canvas.height / hmm) * this.zoom;
    this.sx = scale * s[ax];
    this.sy = scale * s[ay];
    this.ox = (this.canvas.width - this.cols * this.sx) / 2 + this.pan[0];
    this.oy = (this.canvas.height - this.rows * this.sy) / 2 + this.pan[1];
  }

  // Zoom by `factor` keeping what is under canvas point (x, y) there.
  zoomAt(factor, x, y) {
    const before = this.canvasToIndex(x, y);
    this.zoom = Math.max(1, Math.min(16, this.zoom * factor));
    this.resize();
    const [nx, ny] = this.indexToCanvas(before);
    this.pan = [this.pan[0] + x - nx, this.pan[1] + y - ny];
    if (this.zoom === 1) this.pan = [0, 0];
    this.resize();
    this.requestDraw();
  }

  resetView() {
    this.zoom = 1;
    this.pan = [0, 0];
    this.resize();
    this.requestDraw();
  }

  requestDraw() {
    if (this.drawQueued) return;
    this.drawQueued = true;
    requestAnimationFrame(() => { this.drawQueued = false; this.draw(); });
  }

  get slice() { return Math.round(this.state.cursor[this.frame.normal]); }

  // Continuous voxel index of canvas point (x, y) on the current slice.
  canvasToIndex(x, y) {
    const { ax, ay, normal, flipX, flipY } = this.frame;
    const c = (x - this.ox) / this.sx - 0.5, r = (y - this.oy) / this.sy - 0.5;
    const idx = [0, 0, 0];
    idx[normal] = this.slice;
    idx[ax] = flipX ? this.cols - 1 - c : c;
    idx[ay] = flipY ? this.rows - 1 - r : r;
    return idx;
  }

  indexToCanvas(idx) {
    const { ax, ay, flipX, flipY } = this.frame;
    const c = flipX ? this.cols - 1 - idx[ax] : idx[ax];
    const r = flipY ? this.rows - 1 - idx[ay] : idx[ay];
    return [this.ox + (c + 0.5) * this.sx, this.oy + (r + 0.5) * this.sy];
  }

  draw() {
    const ctx = this.ctx;
    ctx.fillStyle = '#000';
    ctx.fillRect(0, 0, this.canvas.width, this.canvas.height);
    if (!this.volume) return;
    this.fillSlice();
    this.offscreen.getContext('2d').putImageData(this.image, 0, 0);
    ctx.imageSmoothingEnabled = true;
    ctx.drawImage(this.offscreen, this.ox, this.oy, this.cols * this.sx, this.rows * this.sy);
    this.drawQueryLine();
    this.drawCrosshair();
    if (this.band) {
      ctx.strokeStyle = '#ffdd00';
      ctx.lineWidth = 2;
      ctx.beginPath();
      ctx.moveTo(this.band[0], this.band[1]);
      ctx.lineTo(this.band[2], this.band[3]);
      ctx.stroke();
    }
    ctx.fillStyle = '#ddd';
    ctx.font = '12px sans-serif';
    ctx.textAlign = 'left';
    ctx.fillText(`${['sagittal', 'coronal', 'axial'][this.worldAxis]} ${this.slice + 1}/${this.volume.dims[this.frame.normal]}`, 6, 16);
    const w = this.state.window;
    ctx.fillText(`W ${Math.round(w.width)} L ${Math.round(w.level)}`, 6, this.canvas.height - 8);
    this.drawOrientation();
    this.drawHover();
    ++this.framesDrawn;
  }

  // Patient directions at the screen's edges: the display frames are fixed (volume.js), so
  // the letters are too.
  drawOrientation() {
    const [left, right, top, bottom] = ORIENTATION[this.worldAxis];
    const ctx = this.ctx, W = this.canvas.width, H = this.canvas.height;
    ctx.font = 'bold 13px sans-serif';
    ctx.fillStyle = '#fc6';
    ctx.textAlign = 'center';
    ctx.fillText(top, W / 2, W < 260 ? 32 : 16);  // below the view's name when they would meet
    ctx.fillText(bottom, W / 2, H - 6);
    ctx.textAlign = 'left';
    ctx.fillText(left, 4, H / 2 + 5);
    ctx.textAlign = 'right';
    ctx.fillText(right, W - 4, H / 2 + 5);
    ctx.textAlign = 'left';
  }

  // The intensity of the voxel under the pointer, bottom right (also in data-hu for tests).
  drawHover() {
    const h = this.hover;
    if (!h) { delete this.canvas.dataset.hu; return; }
    h[this.frame.normal] = this.slice;  // scrolling under a still pointer
    const hu = this.volume.at(h[0], h[1], h[2]);
    this.canvas.dataset.hu = String(hu);
    const ctx = this.ctx;
    ctx.font = '12px sans-serif';
    ctx.fillStyle = '#ddd';
    ctx.textAlign = 'right';
    ctx.fillText(`${hu} HU · (${h.join(', ')})`, this.canvas.width - 6, this.canvas.height - 8);
    ctx.textAlign = 'left';
  }

  // The voxel under canvas point (x, y), or null outside the volume.
  voxelAt(x, y) {
    const idx = this.canvasToIndex(x, y).map(Math.round);
    return idx.every((v, a) => v >= 0 && v < this.volume.dims[a]) ? idx : null;
  }

  fillSlice() {
    const { ax, ay, normal, flipX, flipY } = this.frame;
    const v = this.volume, dims = v.dims, lut = this.state.lut, data = this.image.data, vox = v.voxels;
    const stride = [1, dims[0], dims[0] * dims[1]];
    const base = this.slice * stride[normal];
    const sx = flipX ? -stride[ax] : stride[ax], sy = flipY ? -stride[ay] : stride[ay];
    const x0 = flipX ? (this.cols - 1) * stride[ax] : 0, y0 = flipY ? (this.rows - 1) * stride[ay] : 0;
    let o = 0;
    for (let r = 0; r < this.rows; ++r) {
      let i = base + y0 + r * sy + x0;
      for (let c = 0; c < this.cols; ++c, i += sx, o += 4) {
        const g = lut[vox[i] + 32768];
        data[o] = g; data[o + 1] = g; data[o + 2] = g; data[o + 3] = 255;
      }
    }
  }

  // Each query line: samples within half a slice of this one, coloured by label; the rest
  // of the line faint.
  drawQueryLine() {
    for (const line of this.state.lines) this.drawLine(line);
  }

  drawLine(line) {
    const ctx = this.ctx;
    const n = this.frame.normal;
    const from = this.volume.physicalToIndex(line.from), to = this.volume.physicalToIndex(line.to);
    const a = this.indexToCanvas(from), b = this.indexToCanvas(to);
    ctx.strokeStyle = 'rgba(255,221,0,0.35)';
    ctx.lineWidth = 1;
    ctx.setLineDash([4, 4]);
    ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.stroke();
    ctx.setLineDash([]);
    const count = line.labels.length;
    const size = Math.max(2, Math.min(this.sx, this.sy) * line.step / Math.min(...this.volume.spacing));
    for (let s = 0; s < count; ++s) {
      const t = count > 1 ? s / (count - 1) : 0;
      const idx = [0, 1, 2].map((k) => from[k] + t * (to[k] - from[k]));
      if (Math.abs(idx[n] - this.slice) > 0.5) continue;
      const [x, y] = this.indexToCanvas(idx);
      ctx.fillStyle = line.colourOf(line.labels[s]);
      ctx.fillRect(x - size / 2 - 1, y - size / 2 - 1, size + 2, size + 2);
    }
  }

  drawCrosshair() {
    const [x, y] = this.indexToCanvas(this.state.cursor);
    const ctx = this.ctx;
    ctx.strokeStyle = 'rgba(80,200,255,0.6)';
    ctx.lineWidth = 1;
    ctx.beginPath();
    ctx.moveTo(x, this.oy); ctx.lineTo(x, this.oy + this.rows * this.sy);
    ctx.moveTo(this.ox, y); ctx.lineTo(this.ox + this.cols * this.sx, y);
    ctx.stroke();
  }

  scroll(delta) {
    if (!this.volume) return;
    const n = this.frame.normal;
    const cursor = [...this.state.cursor];
    cursor[n] = Math.max(0, Math.min(this.volume.dims[n] - 1, Math.round(cursor[n]) + delta));
    this.events.onCursor(cursor);
  }

  attach() {
    const c = this.canvas;
    c.addEventListener('wheel', (e) => {
      e.preventDefault();
      if (e.ctrlKey) {
        const [x, y] = canvasPoint(this.canvas, e);
        this.zoomAt(e.deltaY > 0 ? 1 / 1.2 : 1.2, x, y);
        return;
      }
      this.scroll(e.deltaY > 0 ? 1 : -1);
    }, { passive: false });
    c.addEventListener('contextmenu', (e) => e.preventDefault());
    // Arrow keys and Page Up/Down scroll the focused view (click it, or Tab to it), a slice
    // or ten at a time; Home and End go to the first and last slice.
    c.tabIndex = 0;
    c.addEventListener('keydown', (e) => {
      if (!this.volume) return;
      const last = this.volume.dims[this.frame.normal] - 1;
      const delta = { ArrowUp: -1, ArrowDown: 1, PageUp: -10, PageDown: 10, Home: -last - 1, End: last + 1 }[e.key];
      if (delta === undefined) return;
      e.preventDefault();
      this.scroll(delta);
    });
    c.addEventListener('pointerleave', () => { this.hover = null; this.requestDraw(); });
    c.addEventListener('pointerdown', (e) => {
      if (!this.volume) return;
      c.setPointerCapture(e.pointerId);
      const [x, y] = canvasPoint(this.canvas, e);
      this.press = { x, y, button: e.button, add: e.shiftKey, window: { ...this.state.window }, pan: [...this.pan], moved: false };
      if (e.button === 1) e.preventDefault();  // no autoscroll on a middle press
    });
    c.addEventListener('pointermove', (e) => {
      const [x, y] = canvasPoint(this.canvas, e);
      const p = this.press;
      if (!p) {
        if (!this.volume) return;
        const v = this.voxelAt(x, y);
        if (String(v) !== String(this.hover)) { this.hover = v; this.requestDraw(); }
        return;
      }
      if (Math.hypot(x - p.x, y - p.y) >= DRAG_PIXELS) p.moved = true;
      if (!p.moved) return;
      if (p.button === 2) {  // right-drag: width across, level up and down, as DICOM viewers do
        this.events.onWindow(p.window.level + (y - p.y) * 2, Math.max(1, p.window.width + (x - p.x) * 4));
      } else if (p.button === 1) {  // middle-drag: pan
        this.pan = [p.pan[0] + x - p.x, p.pan[1] + y - p.y];
        this.resize();
        this.requestDraw();
      } else {
        this.band = [p.x, p.y, x, y];
        this.draw();
      }
    });
    c.addEventListener('pointerup', (e) => {
      const p = this.press;
      this.press = null;
      if (!p) return;
      const [x, y] = canvasPoint(this.canvas, e);
      if (p.button !== 0) return;
      if (!p.moved) {
        this.events.onCursor(this.canvasToIndex(x, y));
        return;
      }
      this.band = null;
      this.draw();
      const from = this.volume.indexToPhysical(this.canvasToIndex(p.x, p.y));
      const to = this.volume.indexToPhysical(this.canvasToIndex(x, y));
      this.events.onLine(from, to, p.add);
    });
  }
}

// Screen left, right, top, bottom per view (world axis 0 sagittal, 1 coronal, 2 axial).
const ORIENTATION = [['A', 'P', 'S', 'I'], ['R', 'L', 'S', 'I'], ['R', 'L', 'A', 'P']];

// Grey value per int16 intensity for a window, indexed by value + 32768.
export function windowLut(level, width) {
  const lut = new Uint8ClampedArray(65536);
  const lo = level - width / 2;
  for (let i = 0; i < 65536; ++i) lut[i] = ((i - 32768 - lo) / width) * 255;
  return lut;
}
