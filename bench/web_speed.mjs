// The web app's interactive speed in Debian's headless Chromium: slice scrolling (the
// quarter view's three slices redrawn from the raw voxels per wheel step) and the DVR
// while dragging (small shaded frames) against the full frame after release, measured
// in the same page. Writes a Markdown table. Usage: node web_speed.mjs URL OUT.md
import { writeFileSync } from 'node:fs';
import { cpus, loadavg } from 'node:os';
import { launchChromium } from '../tests/e2e/browser.mjs';

const [url, outPath] = process.argv.slice(2);
const median = (xs) => { const s = [...xs].sort((a, b) => a - b); return s.length % 2 ? s[(s.length - 1) / 2] : (s[s.length / 2 - 1] + s[s.length / 2]) / 2; };
const browser = await launchChromium();
const page = await browser.newPage({ viewport: { width: 1500, height: 1000 } });
await page.goto(url);
await page.waitForFunction(() => window.cbrtf?.state.volume && Number(document.querySelector('#dvr').dataset.frames) >= 1);
const dims = await page.evaluate(() => window.cbrtf.state.volume.dims);

// 1. Redraw cost of the three slice views after a scroll step, inside the page: the
// frame budget at 20 frames/s is 50 ms.
const draws = await page.evaluate(() => {
  const { slices } = window.cbrtf;
  const out = [];
  for (let n = 0; n < 120; ++n) {
    const t = performance.now();
    slices[n % 3].scroll(n % 6 < 3 ? 1 : -1);
    for (const s of slices) s.draw();
    out.push(performance.now() - t);
  }
  return out;
});

// 2. Frames per second while scrolling: for two seconds, one wheel event on the axial
// canvas per animation frame (the browser's own event path and frame pacing), counting
// the frames the view drew.
const scrollFps = await page.evaluate(() => new Promise((resolve) => {
  const view = window.cbrtf.slices[0], canvas = document.querySelector('#axial');
  const r = canvas.getBoundingClientRect();
  const start = performance.now(), drawn0 = view.framesDrawn;
  let n = 0;
  const tick = () => {
    const now = performance.now();
    if (now - start >= 2000) { resolve((view.framesDrawn - drawn0) / ((now - start) / 1000)); return; }
    canvas.dispatchEvent(new WheelEvent('wheel', { deltaY: n++ % 40 < 20 ? 100 : -100, clientX: r.x + 10, clientY: r.y + 10, cancelable: true }));
    requestAnimationFrame(tick);
  };
  requestAnimationFrame(tick);
}));

// 3. DVR: drag to rotate (preview frames), release (full frame); the page times each frame
// from request to drawn.
await page.evaluate(() => {
  window.frameTimes = [];
  const dvr = window.cbrtf.dvr, original = dvr.events.onFrame;
  dvr.events.onFrame = (kind, ms) => { window.frameTimes.push({ kind, ms }); original(kind, ms); };
});
const d = await page.locator('#dvr').boundingBox();
for (let round = 0; round < 5; ++round) {
  await page.mouse.move(d.x + 100, d.y + 200);
  await page.mouse.down();
  for (let s = 0; s < 30; ++s) {
    await page.mouse.move(d.x + 100 + s * 6, d.y + 200 + (round % 2 ? s : -s));
    await page.waitForTimeout(30);
  }
  await page.mouse.up();
  await page.waitForFunction(() => !window.cbrtf.dvr.inFlight && !window.cbrtf.dvr.pending);
  await page.waitForTimeout(200);
}
const times = await page.evaluate(() => window.frameTimes);
// The canvases size to the window (1500 x 1000 here), so the report says what they were.
const [sliceSide, dvrSide] = await page.evaluate(() => [document.querySelector('#axial').width, document.querySelector('#dvr').width]);
await browser.close();
const preview = times.filter((t) => t.kind === 'preview').map((t) => t.ms);
const full = times.filter((t) => t.kind === 'full').map((t) => t.ms);

const fmt = (x) => x.toFixed(1);
const md = `# The web app's interactive speed

Written by \`bash bench/web_speed.sh\` on ${new Date().toISOString().slice(0, 10)}, ${cpus().length} cores, load average at
the end ${loadavg().map((x) => x.toFixed(2)).join(' ')}. Debian's Chromium, headless, no GPU; \`cbrtf serve\` on
the same machine. Volume: the unseen phantom of the e2e test (${dims.join(' x ')} voxels), quarter view
of ${sliceSide} x ${sliceSide} canvases (a 1500 x 1000 window), DVR canvas ${dvrSide} x ${dvrSide} (previews 128 x 128 and
full frames, both shaded).

| what | median | n | target |
|---|---|---|---|
| redraw of the three slice views after a scroll step (in the page) | ${fmt(median(draws))} ms (${fmt(1000 / median(draws))} frames/s) | ${draws.length} | 20 frames/s (50 ms) |
| slice frames per second while scrolling (a wheel event every animation frame, 2 s) | ${fmt(scrollFps)} frames/s | | 20 frames/s |
| DVR preview frame while dragging, request to drawn | ${fmt(median(preview))} ms | ${preview.length} | 100 ms |
| DVR full frame after release, request to drawn (baseline) | ${fmt(median(full))} ms | ${full.length} | |
| ratio full / preview | ${fmt(median(full) / median(preview))} | | |

Headless Chromium paces animation frames at about 60 per second, so the scrolling rate
cannot exceed that; the redraw cost says how much headroom is left within each frame.
`;
writeFileSync(outPath, md);
console.log(md);
