// The TF's gradient dimension (issue 16), under the tent panel and on its intensity axis:
// gradient magnitude up, on the renderer's square-root scale (transfer_lut.h: level 255 is
// 1000 HU/mm), so organ interiors (a few HU/mm) get as much room as borders (hundreds).
// Each component's owned regions are drawn in its colour, those bounded in gradient as
// rectangles and those over every gradient as full-height bands, so the user sees which
// SOI draws which (intensity, gradient) cell. The selected component's gradient opacity (a
// factor over gradient, linear between points, the end values held beyond) is drawn over
// the whole width, factor 0 at the left and 1 at the right; its points drag in gradient and
// factor, kept in increasing gradient HIT pixels apart; a double-click adds a point, or
// removes one of more than two. The select under the panel picks the component (grabbing
// a tent does too), and its button adds a gradient opacity of 1 to start from, or removes
// it. The panel is shown only for a TF with a gradient dimension, so a 1D TF looks as it did.
import { canvasPoint } from './pointer.js';
import { PAD, HIT, rgb } from './tf_editor.js';

const GRADIENT_TOP = 1000;  // HU/mm at the top of the axis, as the renderer's top level
const TICKS = [0, 10, 50, 100, 250, 500, 1000];
const TOP = 22;  // room above the plot for the factor axis
const FLAT = [[0, 1], [GRADIENT_TOP, 1]];  // a gradient opacity that changes nothing, to start from

// Owned regions in the TF JSON: [lo, hi] over every gradient, [lo, hi, gLo, gHi] (gHi null:
// no bound) over a band.
const bounded = (o) => o.length === 4 && (o[2] > 0 || o[3] !== null);
const hasGradientDimension = (tf) =>
  Boolean(tf?.components.some((c) => c.gradientOpacity?.length || c.owned?.some(bounded)));

const levelOf = (g) => Math.sqrt(Math.min(1, Math.max(0, g) / GRADIENT_TOP));
const gradientOfLevel = (u) => GRADIENT_TOP * u * u;

export class GradientPanel {
  // controls: { canvas, soi (the component select), toggle (add / remove its gradient opacity) }
  constructor(editor, controls) {
    this.editor = editor;
    this.canvas = controls.canvas;
    this.ctx = this.canvas.getContext('2d');
    this.soi = controls.soi;
    this.toggle = controls.toggle;
    this.drag = -1;  // the gradient-opacity point being dragged
    this.soi.onchange = () => editor.select(this.soi.value);
    this.toggle.onclick = () => {
      const comp = this.component;
      if (!comp) return;
      if (comp.gradientOpacity?.length) delete comp.gradientOpacity;
      else comp.gradientOpacity = FLAT.map((p) => [...p]);
      editor.draw();
      editor.events.onCommit(editor.tf);
    };
    this.attach();
  }

  get component() { return this.editor.tf?.components[this.editor.selected]; }

  get plot() {
    const c = this.canvas;
    return { x0: PAD.left, x1: c.width - PAD.right, y0: TOP, y1: c.height - PAD.bottom };
  }
  // Intensity as the tent panel has it (same pads, same width on the page).
  xOf(hu) { const p = this.plot, e = this.editor; return p.x0 + (hu - e.lo) / (e.hi - e.lo) * (p.x1 - p.x0); }
  yOf(g) { const p = this.plot; return p.y1 - levelOf(g) * (p.y1 - p.y0); }
  levelAt(y) { const p = this.plot; return (p.y1 - y) / (p.y1 - p.y0); }
  factorX(f) { const p = this.plot; return p.x0 + f * (p.x1 - p.x0); }
  factorAt(x) { const p = this.plot; return Math.max(0, Math.min(1, (x - p.x0) / (p.x1 - p.x0))); }

  draw() {
    const tf = this.editor.tf;
    this.controls(tf);
    this.canvas.hidden = !hasGradientDimension(tf);
    if (this.canvas.hidden) return;
    const ctx = this.ctx, c = this.canvas, p = this.plot;
    ctx.fillStyle = '#111';
    ctx.fillRect(0, 0, c.width, c.height);
    ctx.font = '11px sans-serif';
    let boundedRegions = 0;  // drawn, in data-bounded for the e2e test
    // Filled, not outlined, on whole pixels: a region is one rectangle per gradient band, and
    // outlines or antialiased seams would stripe a component's shape band by band.
    for (const comp of tf.components) {
      ctx.fillStyle = rgb(comp.colour).replace('rgb', 'rgba').replace(')', ',0.45)');
      const owned = comp.owned?.length ? comp.owned : [[comp.points[0].hu, comp.points.at(-1).hu]];
      for (const o of owned) {
        const top = Math.round(bounded(o) ? this.yOf(o[3] ?? Infinity) : p.y0);
        const bottom = Math.round(bounded(o) ? this.yOf(o[2]) : p.y1);
        const x0 = Math.max(p.x0, this.xOf(o[0])), x1 = Math.min(p.x1, this.xOf(o[1]));
        if (x1 < x0 || bottom <= top) continue;  // off the axis, or a band above its top
        const x = Math.round(x0);
        ctx.fillRect(x, top, Math.max(1, Math.round(x1) - x), bottom - top);
        if (bounded(o)) ++boundedRegions;
      }
    }
    c.dataset.bounded = String(boundedRegions);
    this.axes();
    this.curve();
  }

  axes() {
    const ctx = this.ctx, p = this.plot, e = this.editor;
    ctx.strokeStyle = '#666';
    ctx.fillStyle = '#aaa';
    ctx.lineWidth = 1;
    ctx.beginPath();
    const tick = [50, 100, 250, 500, 1000].find((t) => (e.hi - e.lo) / t <= 8);
    for (let hu = Math.ceil(e.lo / tick) * tick; hu <= e.hi; hu += tick) {
      const x = this.xOf(hu);
      ctx.moveTo(x, p.y1); ctx.lineTo(x, p.y1 + 4);
      ctx.fillText(String(hu), x - 12, p.y1 + 16);
    }
    for (const g of TICKS) {
      ctx.moveTo(p.x0 - 4, this.yOf(g)); ctx.lineTo(p.x0, this.yOf(g));
      ctx.fillText(String(g), 4, this.yOf(g) + 4);
    }
    ctx.rect(p.x0, p.y0, p.x1 - p.x0, p.y1 - p.y0);
    ctx.stroke();
    ctx.fillText('HU/mm', 4, 12);
  }

  // The selected component's gradient opacity: factor across, gradient up, held beyond its ends.
  curve() {
    const comp = this.component, g = comp?.gradientOpacity;
    if (!g?.length) return;
    const ctx = this.ctx, p = this.plot, colour = rgb(comp.colour);
    ctx.fillStyle = colour;
    ctx.fillText(`${comp.name} gradient opacity: factor 0 to 1 across`, p.x0 + 40, 12);
    ctx.fillText('0', p.x0 - 3, p.y0 - 3);
    ctx.fillText('1', p.x1 - 6, p.y0 - 3);
    ctx.strokeStyle = colour;
    ctx.lineWidth = 2;
    ctx.setLineDash([5, 3]);
    ctx.beginPath();
    ctx.moveTo(this.factorX(g[0][1]), p.y1);
    for (const [gradient, factor] of g) ctx.lineTo(this.factorX(factor), this.yOf(gradient));
    ctx.lineTo(this.factorX(g.at(-1)[1]), p.y0);
    ctx.stroke();
    ctx.setLineDash([]);
    ctx.strokeStyle = '#000';
    ctx.lineWidth = 1;
    for (const [gradient, factor] of g) {
      ctx.beginPath();
      ctx.arc(this.factorX(factor), this.yOf(gradient), 4, 0, 2 * Math.PI);
      ctx.fill();
      ctx.stroke();
    }
  }

  // The select names the components, the button says what it will do to the selected one.
  controls(tf) {
    const names = tf ? tf.components.map((c) => c.name) : [];
    if ([...this.soi.options].map((o) => o.value).join('\n') !== names.join('\n'))
      this.soi.replaceChildren(...names.map((n) => new Option(n, n)));
    const comp = this.component;
    if (comp) this.soi.value = comp.name;
    this.soi.disabled = this.toggle.disabled = !comp;
    this.toggle.textContent = comp?.gradientOpacity?.length ? 'Remove gradient opacity' : 'Add gradient opacity';
  }

  hit(x, y) {
    const g = this.component?.gradientOpacity || [];
    let best = -1, bestD = HIT;
    g.forEach(([gradient, factor], i) => {
      const d = Math.hypot(this.factorX(factor) - x, this.yOf(gradient) - y);
      if (d < bestD) { bestD = d; best = i; }
    });
    return best;
  }

  // Where point i may go in level (square-root) terms: HIT pixels from its neighbours, within
  // 0..1000 HU/mm; null when its neighbours are closer than that (an imported TF).
  levelRange(g, i) {
    const gap = HIT / (this.plot.y1 - this.plot.y0);
    const lo = i > 0 ? levelOf(g[i - 1][0]) + gap : 0, hi = i < g.length - 1 ? levelOf(g[i + 1][0]) - gap : 1;
    return lo <= hi ? [lo, hi] : null;
  }

  attach() {
    const c = this.canvas;
    c.addEventListener('pointerdown', (e) => {
      const [x, y] = canvasPoint(c, e);
      this.drag = this.hit(x, y);
      if (this.drag >= 0) c.setPointerCapture(e.pointerId);
    });
    c.addEventListener('pointermove', (e) => {
      const [x, y] = canvasPoint(c, e);
      c.style.cursor = this.drag >= 0 || this.hit(x, y) >= 0 ? 'grab' : 'default';
      if (this.drag < 0) return;
      const g = this.component.gradientOpacity, i = this.drag, range = this.levelRange(g, i);
      if (range) g[i][0] = gradientOfLevel(Math.max(range[0], Math.min(range[1], this.levelAt(y))));
      g[i][1] = this.factorAt(x);
      this.editor.draw();
      this.editor.events.onChange(this.editor.tf);
    });
    c.addEventListener('pointerup', () => {
      if (this.drag < 0) return;
      this.drag = -1;
      this.editor.events.onCommit(this.editor.tf);
    });
    c.addEventListener('dblclick', (e) => {
      const g = this.component?.gradientOpacity;
      if (!g) return;
      const [x, y] = canvasPoint(c, e), i = this.hit(x, y);
      if (i >= 0) {
        if (g.length <= 2) return;  // a curve keeps two points; Remove drops it all
        g.splice(i, 1);
      } else {
        const level = Math.max(0, Math.min(1, this.levelAt(y))), gap = HIT / (this.plot.y1 - this.plot.y0);
        if (g.some(([gradient]) => Math.abs(levelOf(gradient) - level) < gap)) return;  // too close to a point
        const at = g.findIndex(([gradient]) => levelOf(gradient) > level);
        g.splice(at < 0 ? g.length : at, 0, [gradientOfLevel(level), this.factorAt(x)]);
      }
      this.editor.draw();
      this.editor.events.onCommit(this.editor.tf);
    });
  }
}
