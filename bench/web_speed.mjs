// The web app's interactive speed in Debian's headless Chromium at 1920 x 1080: a line
// query on the unseen phantom (mouse up to SOIs shown, then to the full DVR frame), slice
// scrolling on the real CT's 512 x 512 DICOM series (the quarter view's three slices
// redrawn from the raw voxels per wheel step), and the DVR while dragging (small shaded
// frames, and how many arrive per second) against the full frame after release, measured
// in the same page. Writes a Markdown table. Usage: node web_speed.mjs URL OUT.md
import { writeFileSync } from 'node:fs';
import { cpus, loadavg } from 'node:os';
import { defineDvrIdle, launchChromium } from '../tests/e2e/browser.mjs';

const [url, outPath] = process.argv.slice(2);
const median = (xs) => { const s = [...xs].sort((a, b) => a - b); return s.length % 2 ? s[(s.length - 1) / 2] : (s[s.length / 2 - 1] + s[s.length / 2]) / 2; };
const browser = await launchChromium();
const page = await browser.newPage({ viewport: { width: 1920, height: 1080 } });
page.setDefaultTimeout(120000);
await defineDvrIdle(page);
await page.goto(url);
await page.waitForFunction(() => window.cbrtf?.state.volume && Number(document.querySelector('#dvr').dataset.frames) >= 1 && dvrIdle());
const dims = await page.evaluate(() => window.cbrtf.state.volume.dims);

// 0. Line queries on the phantom: on each of five axial slices through the trunk, a line
// along the middle row from the body's edge to the other (the first and last voxel above
// -500 HU, 3 voxels in); timed from mouse up to the SOIs shown, and on to the full DVR
// frame of the new TF.
const axial = page.locator('#axial');
const queryMs = [], queryFullMs = [], querySent = [], queryRequest = [];
for (const at of [0.35, 0.45, 0.5, 0.55, 0.65]) {
  const k = await page.evaluate((f) => {
    const c = [...window.cbrtf.state.cursor];
    c[2] = Math.round(f * (window.cbrtf.state.volume.dims[2] - 1));
    window.cbrtf.slices[0].events.onCursor(c);
    return c[2];
  }, at);
  await page.waitForFunction((kk) => window.cbrtf.slices[0].slice === kk, k);
  const ends = await page.evaluate((k) => {
    const v = window.cbrtf.slices[0], vol = window.cbrtf.state.volume, [nx, ny] = vol.dims, j = Math.round(ny / 2);
    let first = -1, last = -1;
    for (let i = 0; i < nx; ++i) if (vol.at(i, j, k) > -500) { if (first < 0) first = i; last = i; }
    return [v.indexToCanvas([first + 3, j, k]), v.indexToCanvas([last - 3, j, k])];
  }, k);
  const box = await axial.boundingBox(), scale = box.width / (await axial.evaluate((c) => c.width));
  const [a, b] = ends.map(([x, y]) => [box.x + x * scale, box.y + y * scale]);
  await page.evaluate(() => {
    window.shownBefore = window.cbrtf.state.results.at(-1);
    window.upAt = null;
    addEventListener('pointerup', () => { window.upAt = performance.now(); }, { once: true, capture: true });
  });
  await page.mouse.move(a[0], a[1]);
  await page.mouse.down();
  await page.mouse.move(b[0], b[1], { steps: 8 });
  await page.mouse.up();
  // In the page's clock: shown when the chips of the new answer are in the document, the
  // request's own span from the browser's resource timing.
  await page.waitForFunction(() => {
    if (window.cbrtf.state.results.at(-1) === window.shownBefore || !document.querySelector('#found .soi-found')) return false;
    window.shownAt = performance.now();
    return true;
  }, null, { polling: 'raf' });
  await page.waitForFunction(() => dvrIdle(), null, { polling: 'raf' });
  const t = await page.evaluate(() => {
    const r = performance.getEntriesByType('resource').filter((e) => e.name.endsWith('/api/query')).at(-1);
    return { shown: window.shownAt - window.upAt, full: performance.now() - window.shownAt, sent: r.startTime - window.upAt,
             request: r.responseEnd - r.startTime };
  });
  queryMs.push(t.shown);
  queryFullMs.push(t.full);
  querySent.push(t.sent);
  queryRequest.push(t.request);
}

// Slices are measured on the real CT's DICOM series: 512 x 512 slices.
await page.locator('#volume').selectOption('realct/example_ct_dicom');
await page.waitForFunction(() => window.cbrtf.state.volume?.id === 'realct/example_ct_dicom' && dvrIdle());
const sliceDims = await page.evaluate(() => window.cbrtf.state.volume.dims);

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

// 3. DVR, back on the phantom: drag to rotate (preview frames), release (full frame); the
// page times each frame from request to drawn, and counts the previews drawn per second of
// dragging.
await page.locator('#volume').selectOption(await page.evaluate(() => document.querySelector('#volume').options[0].value));
await page.waitForFunction(() => window.cbrtf.state.volume?.id === document.querySelector('#volume').options[0].value && dvrIdle());
await page.evaluate(() => {
  window.frameTimes = [];
  const dvr = window.cbrtf.dvr, original = dvr.events.onFrame;
  dvr.events.onFrame = (kind, ms) => { window.frameTimes.push({ kind, ms }); original(kind, ms); };
});
const d = await page.locator('#dvr').boundingBox();
const dragFps = [];
for (let round = 0; round < 5; ++round) {
  await page.mouse.move(d.x + 100, d.y + 200);
  await page.mouse.down();
  const [n0, t0] = await page.evaluate(() => [window.frameTimes.length, performance.now()]);
  for (let s = 0; s < 30; ++s) {
    await page.mouse.move(d.x + 100 + s * 6, d.y + 200 + (round % 2 ? s : -s));
    await page.waitForTimeout(30);
  }
  dragFps.push(await page.evaluate(([n, t]) => window.frameTimes.slice(n).filter((f) => f.kind === 'preview').length / ((performance.now() - t) / 1000),
    [n0, t0]));
  await page.mouse.up();
  await page.waitForFunction(() => !window.cbrtf.dvr.inFlight && !window.cbrtf.dvr.pending);
  await page.waitForTimeout(200);
}
const times = await page.evaluate(() => window.frameTimes);
// The canvases size to the window, so the report says what they were.
const [sliceSide, dvrSide] = await page.evaluate(() => [document.querySelector('#axial').width, document.querySelector('#dvr').width]);
await browser.close();
const preview = times.filter((t) => t.kind === 'preview').map((t) => t.ms);
const full = times.filter((t) => t.kind === 'full').map((t) => t.ms);

const fmt = (x) => x.toFixed(1);
const md = `# The web app's interactive speed

Written by \`bash bench/web_speed.sh\` on ${new Date().toISOString().slice(0, 10)}, ${cpus().length} cores, load average at
the end ${loadavg().map((x) => x.toFixed(2)).join(' ')}. Debian's Chromium, headless, no GPU; \`cbrtf serve\` on
the same machine, a 1920 x 1080 window: quarter-view canvases of ${sliceSide} x ${sliceSide}, DVR canvas
${dvrSide} x ${dvrSide} (previews 128 x 128 and full frames, both shaded). Queries and the DVR: the unseen
phantom of the e2e test (${dims.join(' x ')} voxels) against its ten-phantom KB with MobileNet
features; slices: the real CT's DICOM series (${sliceDims.join(' x ')} voxels).

| what | median | n | target |
|---|---|---|---|
| line query, mouse up to the SOIs shown | ${fmt(median(queryMs))} ms | ${queryMs.length} | 1000 ms |
| of which: mouse up to the request sent | ${fmt(median(querySent))} ms | ${querySent.length} | |
| of which: \`/api/query\`, request sent to answer received (retrieval, design, optimisation; the answer with its match images) | ${fmt(median(queryRequest))} ms | ${queryRequest.length} | |
| full DVR frame of the new TF after the SOIs are shown | ${fmt(median(queryFullMs))} ms | ${queryFullMs.length} | 300 ms |
| redraw of the three slice views after a scroll step (in the page) | ${fmt(median(draws))} ms (${fmt(1000 / median(draws))} frames/s) | ${draws.length} | 16 ms |
| slice frames per second while scrolling (a wheel event every animation frame, 2 s) | ${fmt(scrollFps)} frames/s | | |
| DVR preview frame while dragging, request to drawn | ${fmt(median(preview))} ms | ${preview.length} | |
| DVR preview frames drawn per second of dragging | ${fmt(median(dragFps))} frames/s | ${dragFps.length} | 15 frames/s |
| DVR full frame after release, request to drawn | ${fmt(median(full))} ms | ${full.length} | 300 ms |
| ratio full / preview | ${fmt(median(full) / median(preview))} | | |

Headless Chromium paces animation frames at about 60 per second, so the scrolling rate
cannot exceed that; the redraw cost says how much headroom is left within each frame. The
drag moves the pointer every 30 ms; only the newest preview request waits, so the frames
per second count what the server and page deliver, not the pointer's rate.
`;
writeFileSync(outPath, md);
console.log(md);
