// The TF as tents over the volume's intensity histogram (log counts). Each component's
// points can be dragged: inner points (a tent's apex) in intensity and opacity, the end
// points (the feet) in intensity only, always kept in increasing order. A tent is filled
// where it draws (its owned intervals, at any gradient for a 2D TF); moving one of its
// points in intensity drops them. Changes are reported while dragging (`onChange`) and
// when the drag ends (`onCommit`). Neighbouring points keep HIT pixels apart, so an apex
// dragged onto a foot leaves a tent, not a step, and both points stay separately
// grabbable. The intensity axis is the span of the KB's tents (setRange) and only grows, to
// take in a TF that reaches past it: it does not jump with each query, and a dragged point
// stays under the pointer. Grabbing a tent selects its component, the one the gradient
// panel (tf_gradient.js, drawn on `onDraw`) edits.
import { canvasPoint } from './pointer.js';

const HU_FLOOR = -1024, HU_CEIL = 3071, MARGIN = 250, MIN_SPAN = 600;
export const PAD = { left: 40, right: 10, top: 10, bottom: 24 };
export const HIT = 8;

export class TfEditor {
  constructor(canvas, events) {
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d');
    this.events = events;
    this.tf = null;
    this.histogram = null;
    this.lo = HU_FLOOR;
    this.hi = HU_CEIL;
    this.range = null;  // intensities the axis has had to show, before the margin
    this.selectedName = null;  // by name: components are deleted and added under it
    this.attach();
  }

  // The axis from intensity spans [lo, hi] (HU), with a margin; forgets earlier growth.
  setRange(lo, hi) {
    this.range = null;
    this.cover(lo, hi);
    this.draw();
  }

  set(tf) {
    this.tf = tf;
    const hus = tf ? tf.components.flatMap((c) => c.points.map((p) => p.hu)) : [];
    if (hus.length) this.cover(Math.min(...hus), Math.max(...hus));
    this.draw();
  }

  cover(lo, hi) {
    if (this.range) { lo = Math.min(lo, this.range[0]); hi = Math.max(hi, this.range[1]); }
    this.range = [lo, hi];
    lo -= MARGIN;
    hi += MARGIN;
    if (hi - lo < MIN_SPAN) { const mid = (lo + hi) / 2; lo = mid - MIN_SPAN / 2; hi = mid + MIN_SPAN / 2; }
    this.lo = Math.max(HU_FLOOR, lo);
    this.hi = Math.min(HU_CEIL, hi);
  }
  setHistogram(h) { this.histogram = h; this.draw(); }

  // The selected component's index: the one named, else the first.
  get selected() { return Math.max(0, this.tf?.components.findIndex((c) => c.name === this.selectedName) ?? 0); }
  select(name) { this.selectedName = name; this.draw(); }

  get plot() {
    const c = this.canvas;
    return { x0: PAD.left, x1: c.width - PAD.right, y0: PAD.top, y1: c.height - PAD.bottom };
  }
  xOf(hu) { const p = this.plot; return p.x0 + (hu - this.lo) / (this.hi - this.lo) * (p.x1 - p.x0); }
  huOf(x) { const p = this.plot; return this.lo + (x - p.x0) / (p.x1 - p.x0) * (this.hi - this.lo); }
  yOf(opacity) { const p = this.plot; return p.y1 - opacity * (p.y1 - p.y0); }
  opacityOf(y) { const p = this.plot; return Math.max(0, Math.min(1, (p.y1 - y) / (p.y1 - p.y0))); }

  draw() {
    this.drawTents();
    this.events.onDraw?.();
  }

  drawTents() {
    const ctx = this.ctx, c = this.canvas, p = this.plot;
    ctx.fillStyle = '#111';
    ctx.fillRect(0, 0, c.width, c.height);
    if (this.histogram) {
      const h = this.histogram;
      const top = Math.log1p(Math.max(...h.counts));
      ctx.fillStyle = '#444';
      h.counts.forEach((n, i) => {
        const lo = h.lo_hu + i * h.bin_width_hu;
        if (lo + h.bin_width_hu < this.lo || lo > this.hi) return;
        const x = Math.max(p.x0, this.xOf(lo)), w = Math.max(1, Math.min(p.x1, this.xOf(lo + h.bin_width_hu)) - x);
        const y = p.y1 - (Math.log1p(n) / top) * (p.y1 - p.y0);
        ctx.fillRect(x, y, w, p.y1 - y);
      });
    }
    ctx.strokeStyle = '#666';
    ctx.fillStyle = '#aaa';
    ctx.font = '11px sans-serif';
    ctx.beginPath();
    const tick = [50, 100, 250, 500, 1000].find((t) => (this.hi - this.lo) / t <= 8);
    for (let hu = Math.ceil(this.lo / tick) * tick; hu <= this.hi; hu += tick) {
      const x = this.xOf(hu);
      ctx.moveTo(x, p.y1); ctx.lineTo(x, p.y1 + 4);
      ctx.fillText(String(hu), x - 12, p.y1 + 16);
    }
    for (const o of [0, 0.5, 1]) {
      ctx.moveTo(p.x0 - 4, this.yOf(o)); ctx.lineTo(p.x0, this.yOf(o));
      ctx.fillText(o.toFixed(1), 8, this.yOf(o) + 4);
    }
    ctx.rect(p.x0, p.y0, p.x1 - p.x0, p.y1 - p.y0);
    ctx.stroke();
    if (!this.tf) return;
    for (const comp of this.tf.components) {
      const colour = rgb(comp.colour);
      ctx.strokeStyle = colour;
      ctx.fillStyle = colour.replace('rgb', 'rgba').replace(')', ',0.25)');
      ctx.lineWidth = 2;
      ctx.beginPath();
      comp.points.forEach((q, i) => (i ? ctx.lineTo : ctx.moveTo).call(ctx, this.xOf(q.hu), this.yOf(q.opacity)));
      ctx.stroke();
      ctx.lineTo(this.xOf(comp.points.at(-1).hu), p.y1);
      ctx.lineTo(this.xOf(comp.points[0].hu), p.y1);
      // Filled only where the component draws: its owned intervals, when overlaps were resolved.
      ctx.save();
      if (comp.owned?.length) {
        const region = new Path2D();
        for (const [lo, hi] of comp.owned) region.rect(this.xOf(lo), p.y0, this.xOf(hi) - this.xOf(lo), p.y1 - p.y0);
        ctx.clip(region);
      }
      ctx.fill();
      ctx.restore();
      ctx.fillStyle = colour;
      for (const q of comp.points) {
        ctx.beginPath();
        ctx.arc(this.xOf(q.hu), this.yOf(q.opacity), 4, 0, 2 * Math.PI);
        ctx.fill();
      }
      const apex = comp.points[comp.apex ?? 1] || comp.points[0];
      ctx.fillText(comp.name, this.xOf(apex.hu) + 6, this.yOf(apex.opacity) - 6);
    }
  }

  hit(x, y) {
    let best = null, bestD = HIT;
    this.tf?.components.forEach((comp, ci) => comp.points.forEach((q, pi) => {
      const d = Math.hypot(this.xOf(q.hu) - x, this.yOf(q.opacity) - y);
      if (d < bestD) { bestD = d; best = { ci, pi }; }
    }));
    return best;
  }

  attach() {
    const c = this.canvas;
    c.addEventListener('pointerdown', (e) => {
      const [x, y] = canvasPoint(this.canvas, e);
      this.drag = this.hit(x, y);
      if (!this.drag) return;
      c.setPointerCapture(e.pointerId);
      this.select(this.tf.components[this.drag.ci].name);
    });
    c.addEventListener('pointermove', (e) => {
      const [x, y] = canvasPoint(this.canvas, e);
      c.style.cursor = this.drag || this.hit(x, y) ? 'grab' : 'default';
      if (!this.drag) return;
      const comp = this.tf.components[this.drag.ci];
      const pts = comp.points, i = this.drag.pi;
      const gap = Math.max(1, HIT * (this.hi - this.lo) / (this.plot.x1 - this.plot.x0));
      const lo = i > 0 ? pts[i - 1].hu + gap : -32768, hi = i < pts.length - 1 ? pts[i + 1].hu - gap : 32767;
      // Neighbours already closer than the gap (an imported TF) pin the point's intensity.
      const hu = lo <= hi ? Math.max(lo, Math.min(hi, this.huOf(x))) : pts[i].hu;
      if (hu !== pts[i].hu) delete comp.owned;  // a reshaped tent is no longer resolved against the others
      pts[i].hu = hu;
      if (i > 0 && i < pts.length - 1) pts[i].opacity = this.opacityOf(y);
      this.draw();
      this.events.onChange(this.tf);
    });
    c.addEventListener('pointerup', () => {
      if (!this.drag) return;
      this.drag = null;
      this.events.onCommit(this.tf);
    });
  }
}

export const rgb = (c) => `rgb(${c.map((v) => Math.round(v * 255)).join(",")})`;  // c in [0, 1]
