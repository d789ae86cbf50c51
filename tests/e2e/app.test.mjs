// End-to-end test of the web app in real headless Chromium (Debian's, never a downloaded
// one): open the page, scroll the axial view to the slice whose row crosses most SOIs
// (liver among them), draw a line along that row, and check the SOIs shown against the
// phantom's own labels along that line, that the labels are drawn on the line and that
// the DVR changed; then click the DVR and check a second result; then a 2D TF's gradient
// panel and gradient opacity; then a line through air, which must show a readable error.
// Then the real CTs of REALCT (../shared/data/realct): the NIfTI and the DICOM series load
// with every voxel (their sums against the files'), and a line across the NIfTI's
// labelled structures queries.
// Usage: node app.test.mjs URL LABELS.nii.gz OUTDIR [REALCT] (LABELS: of the page's first volume)
import { mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { createHash } from 'node:crypto';
import assert from 'node:assert/strict';
import { defineDvrIdle, launchChromium } from './browser.mjs';
import { readNifti } from './nifti.mjs';

const [url, labelsPath, outDir, realctDir] = process.argv.slice(2);
if (!outDir) throw new Error('usage: node app.test.mjs URL LABELS.nii.gz OUTDIR');
mkdirSync(outDir, { recursive: true });
const { vocabulary } = await (await fetch(new URL('api/kb', url))).json();
const labels = readNifti(labelsPath);
const MIN_RUN = 10;  // samples (voxels) of an SOI along the line for it to count as crossed

const step = (name) => console.log(`e2e: ${name}`);
const browser = await launchChromium();
const failures = [];
try {
  const page = await browser.newPage({ viewport: { width: 1500, height: 1000 } });
  page.on('pageerror', (e) => failures.push(`page error: ${e.message}`));
  page.setDefaultTimeout(120000);
  await defineDvrIdle(page);

  step('open the page');
  await page.goto(url);
  await page.waitForFunction(() => window.cbrtf?.state.volume && Number(document.querySelector('#dvr').dataset.frames) >= 1 && dvrIdle());
  await page.screenshot({ path: `${outDir}/01-opened.png` });
  const dvrHash = async () => createHash('sha1').update(await page.locator('#dvr').evaluate((c) => c.toDataURL())).digest('hex');
  const dvrBefore = await dvrHash();

  // The axial row that crosses most SOIs (runs of MIN_RUN voxels), liver among them, from
  // the body's edge to the other: a line a user would draw across several structures.
  const [nx, ny, nz] = labels.dims;
  const runsAlong = (j, k, i0, i1) => {
    const runs = {};
    let runLabel = -1, runLength = 0;
    for (let i = i0; i <= i1; ++i) {
      const l = labels.at(i, j, k);
      runLength = l === runLabel ? runLength + 1 : 1;
      runLabel = l;
      runs[l] = Math.max(runs[l] || 0, runLength);
    }
    return runs;
  };
  const crossed = (runs) => Object.entries(runs).filter(([l, n]) => Number(l) > 1 && n >= MIN_RUN).map(([l]) => vocabulary[Number(l)]);
  let best = null;
  for (let k = 0; k < nz; k += 2)
    for (let j = 0; j < ny; j += 2) {
      let first = -1, last = -1;
      for (let i = 0; i < nx; ++i) if (labels.at(i, j, k) !== 0) { if (first < 0) first = i; last = i; }
      if (last - first < 40) continue;
      const sois = crossed(runsAlong(j, k, first + 3, last - 3));
      if (sois.includes('liver') && (!best || sois.length > best.sois.length)) best = { j, k, first: first + 3, last: last - 3, sois };
    }
  assert.ok(best, 'some axial row crosses the liver');
  const { j: row, k: slice, sois: truth } = best;

  step(`scroll the axial view to slice ${slice + 1}`);
  const axial = page.locator('#axial');
  const box = await axial.boundingBox();
  await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
  const start = await page.evaluate(() => window.cbrtf.slices[0].slice);
  for (let n = 0; n < Math.abs(slice - start); ++n) await page.mouse.wheel(0, slice > start ? 100 : -100);
  await page.waitForFunction((k) => window.cbrtf.slices[0].slice === k, slice);
  await axial.focus();
  await page.keyboard.press('ArrowDown');
  await page.waitForFunction((k) => window.cbrtf.slices[0].slice === k + 1, slice);
  await page.keyboard.press('ArrowUp');
  await page.waitForFunction((k) => window.cbrtf.slices[0].slice === k, slice);

  step('the value under the pointer, zoom about the pointer, window/level by right-drag');
  const scaleOf = async (locator) => (await locator.boundingBox()).width / (await locator.evaluate((c) => c.width));
  const centre = [box.x + box.width * 0.45, box.y + box.height * 0.55];
  await page.mouse.move(centre[0] - 3, centre[1]);
  await page.mouse.move(...centre);
  const axialScale = await scaleOf(axial);
  const canvasCentre = [(centre[0] - box.x) / axialScale, (centre[1] - box.y) / axialScale];
  await page.waitForFunction((p) => {
    const v = window.cbrtf.slices[0], idx = v.voxelAt(...p);
    return idx && v.canvas.dataset.hu === String(v.volume.at(...idx));
  }, canvasCentre);
  const hovered = await page.evaluate((p) => window.cbrtf.slices[0].voxelAt(...p), canvasCentre);
  assert.equal(hovered[2], slice, 'the voxel under the pointer is on the slice shown');
  await page.keyboard.down('Control');
  await page.mouse.wheel(0, -100);
  await page.keyboard.up('Control');
  assert.ok(await page.evaluate(() => window.cbrtf.slices[0].zoom) > 1, 'Ctrl+wheel zooms the slice');
  assert.equal(await page.evaluate(() => window.cbrtf.slices[0].slice), slice, 'Ctrl+wheel does not scroll');
  const under = await page.evaluate((p) => window.cbrtf.slices[0].canvasToIndex(...p), canvasCentre);
  assert.ok(Math.hypot(under[0] - hovered[0], under[1] - hovered[1]) < 1, `the voxel under the pointer stays there (${under} vs ${hovered})`);
  await page.keyboard.press('r');
  assert.equal(await page.evaluate(() => window.cbrtf.slices[0].zoom), 1, 'r resets the slice zoom');
  await page.mouse.down({ button: 'right' });
  await page.mouse.move(centre[0] + 60, centre[1] - 30, { steps: 5 });
  await page.mouse.up({ button: 'right' });
  const windowed = await page.evaluate(() => ({ ...window.cbrtf.state.window, menu: document.querySelector('#window-preset').value,
    text: document.querySelector('#window-preset').selectedOptions[0].textContent }));
  assert.equal(windowed.menu, 'custom', 'after a right-drag the window menu says custom');
  assert.equal(windowed.text, `custom (W${Math.round(windowed.width)} L${Math.round(windowed.level)})`, 'with the window\'s numbers');
  await page.locator('#window-preset').selectOption('40,400');
  assert.deepEqual(await page.evaluate(() => window.cbrtf.state.window), { level: 40, width: 400 }, 'a preset sets its window');
  assert.ok(await page.locator('#window-preset option[value=custom]').evaluate((o) => o.hidden), 'custom is hidden again');

  step(`draw a line across ${truth.join(', ')}`);
  const framesBefore = await page.evaluate(() => Number(document.querySelector('#dvr').dataset.frames));
  const ends = await page.evaluate(([i0, i1, j, k]) => {
    const v = window.cbrtf.slices[0];
    return [v.indexToCanvas([i0, j, k]), v.indexToCanvas([i1, j, k])];
  }, [best.first, best.last, row, slice]);
  const scale = box.width / (await axial.evaluate((c) => c.width));
  const toPage = ([x, y]) => [box.x + x * scale, box.y + y * scale];
  const [a, b] = ends.map(toPage);
  await page.mouse.move(a[0], a[1]);
  await page.mouse.down();
  await page.mouse.move((a[0] + b[0]) / 2, (a[1] + b[1]) / 2, { steps: 8 });
  await page.mouse.move(b[0], b[1], { steps: 8 });
  await page.mouse.up();
  await page.waitForSelector('#found .soi-found');
  await page.waitForFunction((n) => Number(document.querySelector('#dvr').dataset.frames) > n && dvrIdle(), framesBefore);

  const shown = await page.locator('#found .soi-found').evaluateAll((chips) => chips.map((c) => c.dataset.soi));
  const confidences = await page.locator('#found .soi-found .confidence').allInnerTexts();
  assert.equal(confidences.length, shown.length, 'every SOI found shows its confidence');
  for (const c of confidences) assert.ok(Number(c) >= 0 && Number(c) <= 1, `a confidence in [0, 1] (${c})`);
  console.log(`e2e: along the line (truth, runs >= ${MIN_RUN} voxels): ${truth.join(', ')}; shown: ${shown.join(', ')}`);
  // Retrieval is not perfect (see the evaluation), so: the SOI with the longest run is
  // found, and at least one more of those crossed; nothing is shown that the line does not
  // touch at all.
  const runs = runsAlong(row, slice, best.first, best.last);
  const onLine = Object.keys(runs).map((l) => vocabulary[Number(l)]);
  const dominant = truth.reduce((a, b) => (runs[vocabulary.indexOf(b)] > runs[vocabulary.indexOf(a)] ? b : a));
  const found = shown.filter((s) => truth.includes(s));
  console.log(`e2e: longest run on the line: ${dominant} (${runs[vocabulary.indexOf(dominant)]} voxels)`);
  assert.ok(shown.includes(dominant), `${dominant}, the longest run on the line, is shown (shown: ${shown})`);
  assert.ok(found.length >= 2, `at least two of ${truth} found (shown: ${shown})`);
  const wrong = shown.filter((s) => !onLine.includes(s));
  assert.deepEqual(wrong, [], 'every SOI shown lies on the line');
  const panel = await page.locator('#sois .soi').evaluateAll((rows) => rows.map((r) => r.dataset.soi));
  assert.deepEqual(panel, shown, 'the TF has one component per SOI found');
  const matches = await page.locator('#matches .match').count();
  assert.ok(matches >= 1, 'matches are shown');
  assert.equal(await page.locator('#matches .match').first().locator('img').count(), 4, 'a match shows both image pairs');
  const legend = await page.locator('#legend li').evaluateAll((items) => items.map((i) => i.dataset.soi));
  assert.deepEqual(legend, shown, 'the 3D view\'s legend names every TF component');
  const labelled = await page.evaluate(() => window.cbrtf.state.lines[0].labels.length);
  assert.ok(labelled > 10, 'the line carries per-sample labels');
  const dvrAfter = await dvrHash();
  assert.notEqual(dvrAfter, dvrBefore, 'the DVR changed with the TF');
  await page.screenshot({ path: `${outDir}/02-after-line-query.png` });
  await page.screenshot({ path: `${outDir}/02-after-line-query-full.png`, fullPage: true });

  // Every view inside the page (no horizontal scroll), each at least 0.4 of the window's
  // smaller side; on the wide windows all four in the viewport (not below the fold) and the
  // panel beside them, scrolling on its own.
  for (const [width, height] of [[1920, 1080], [1280, 720], [390, 844]]) {
    step(`the layout at ${width} x ${height}`);
    await page.setViewportSize({ width, height });
    await page.waitForFunction((w) => {
      const a = document.querySelector('#axial'), d = document.querySelector('#dvr');
      return window.innerWidth === w && Math.abs(a.width - a.getBoundingClientRect().width) <= 1 &&
        Math.abs(d.width - d.getBoundingClientRect().width) <= 1 && dvrIdle();
    }, width);
    const m = await page.evaluate(() => {
      const de = document.documentElement;
      const boxOf = (sel) => {
        const r = document.querySelector(sel).getBoundingClientRect();
        return { sel, x: r.x + scrollX, y: r.y + scrollY, w: r.width, h: r.height };
      };
      return { scrollWidth: de.scrollWidth, clientWidth: de.clientWidth, scrollHeight: de.scrollHeight, innerHeight,
        views: ['#axial', '#coronal', '#sagittal', '#dvr'].map(boxOf), panel: boxOf('#panel'), tf: boxOf('#tf'),
        panelScrolls: getComputedStyle(document.querySelector('#panel')).overflowY };
    });
    assert.ok(m.scrollWidth <= m.clientWidth, `no horizontal scroll at ${width} x ${height} (${m.scrollWidth} > ${m.clientWidth})`);
    for (const v of [...m.views, m.panel, m.tf]) {
      assert.ok(v.x >= 0 && v.y >= 0 && v.x + v.w <= m.clientWidth + 0.5 && v.y + v.h <= m.scrollHeight + 0.5,
        `${v.sel} within the page at ${width} x ${height} (${JSON.stringify(v)})`);
    }
    for (const v of m.views) assert.ok(v.w >= 0.4 * Math.min(width, height) && Math.abs(v.w - v.h) <= 1, `${v.sel} square and large (${v.w})`);
    assert.ok(m.panel.w >= 300, `the panel is usable (${m.panel.w} px wide)`);
    if (width > 800) {
      for (const v of m.views) assert.ok(v.y + v.h <= m.innerHeight + 0.5, `${v.sel} above the fold at ${width} x ${height}`);
      assert.ok(m.panel.y + m.panel.h <= m.innerHeight + 0.5 && m.panelScrolls === 'auto', 'the panel beside the views scrolls on its own');
    }
    await page.screenshot({ path: `${outDir}/layout-${width}x${height}.png` });
    await page.screenshot({ path: `${outDir}/layout-${width}x${height}-full.png`, fullPage: true });
  }
  await page.setViewportSize({ width: 1500, height: 1000 });
  await page.waitForFunction(() => window.innerWidth === 1500 && dvrIdle());

  step('refine: drag a tent apex, delete and add an SOI, re-optimise, export');
  const tfCanvas = page.locator('#tf');
  await tfCanvas.scrollIntoViewIfNeeded();
  const tfBox = await tfCanvas.boundingBox();
  const tfScale = tfBox.width / (await tfCanvas.evaluate((c) => c.width));
  const apex = await page.evaluate(() => {
    const e = window.cbrtf.editor, c = e.tf.components[0], p = c.points[c.apex ?? 1];
    return { x: e.xOf(p.hu), y: e.yOf(p.opacity), hu: p.hu, opacity: p.opacity };
  });
  let frames = await page.evaluate(() => Number(document.querySelector('#dvr').dataset.frames));
  const dvrBeforeDrag = await dvrHash();
  const tfText = () => page.evaluate(() => JSON.stringify(window.cbrtf.state.tf));
  const tfBeforeDrag = await tfText();
  await page.mouse.move(tfBox.x + apex.x * tfScale, tfBox.y + apex.y * tfScale);
  await page.mouse.down();
  await page.mouse.move(tfBox.x + (apex.x + 25) * tfScale, tfBox.y + (apex.y - 30) * tfScale, { steps: 6 });
  await page.mouse.up();
  await page.waitForFunction((n) => Number(document.querySelector('#dvr').dataset.frames) > n && dvrIdle(), frames);
  const dragged = await page.evaluate(() => { const c = window.cbrtf.state.tf.components[0]; return c.points[c.apex ?? 1]; });
  assert.ok(dragged.hu > apex.hu && dragged.opacity > apex.opacity, 'the apex moved right and up');
  assert.notEqual(await dvrHash(), dvrBeforeDrag, 'the DVR followed the tent');

  step('undo and redo the drag; an apex dragged onto its foot stays a tent');
  const tfAfterDrag = await tfText();
  await page.keyboard.press('Control+z');
  assert.equal(await tfText(), tfBeforeDrag, 'Ctrl+Z undoes the drag');
  await page.keyboard.press('Control+Shift+z');
  assert.equal(await tfText(), tfAfterDrag, 'Ctrl+Shift+Z redoes it');
  await page.locator('#undo').click();
  assert.equal(await tfText(), tfBeforeDrag, 'the Undo button undoes too');
  await page.locator('#redo').click();
  assert.equal(await tfText(), tfAfterDrag, 'and Redo redoes');
  const foot = await page.evaluate(() => {
    const e = window.cbrtf.editor, c = e.tf.components[0], a = c.apex ?? 1;
    return { x: e.xOf(c.points[a - 1].hu), y: e.yOf(c.points[a].opacity), apex: { x: e.xOf(c.points[a].hu), y: e.yOf(c.points[a].opacity) } };
  });
  await page.mouse.move(tfBox.x + foot.apex.x * tfScale, tfBox.y + foot.apex.y * tfScale);
  await page.mouse.down();
  await page.mouse.move(tfBox.x + (foot.x - 40) * tfScale, tfBox.y + foot.y * tfScale, { steps: 6 });
  await page.mouse.up();
  const collapsed = await page.evaluate(() => {
    const e = window.cbrtf.editor, c = e.tf.components[0], a = c.apex ?? 1;
    return { gap: e.xOf(c.points[a].hu) - e.xOf(c.points[a - 1].hu), opacity: c.points[a].opacity };
  });
  assert.ok(collapsed.gap >= 7.9, `the apex stays apart from its foot (${collapsed.gap.toFixed(1)} px)`);
  assert.ok(collapsed.opacity > 0, 'and keeps its opacity');
  await page.keyboard.press('Control+z');
  assert.equal(await tfText(), tfAfterDrag, 'undo restores the tent');
  await page.waitForFunction(() => dvrIdle());

  const before = await page.locator('#sois .soi').count();
  if (before > 1) {
    await page.locator('#sois .soi').last().locator('button').click();
    assert.equal(await page.locator('#sois .soi').count(), before - 1, 'an SOI was deleted');
  }
  const addable = await page.locator('#add-soi option').count();
  if (addable > 0) {
    const name = await page.locator('#add-soi').inputValue();
    await page.locator('#add').click();
    assert.ok((await page.locator('#sois .soi').evaluateAll((r) => r.map((x) => x.dataset.soi))).includes(name), `${name} was added`);
  }
  await page.locator('#sois .soi').first().locator('input[type=range]').fill('90');
  const percents = (await page.locator('#sois .soi .share').allInnerTexts()).map((t) => Number(/target (\d+)%/.exec(t)[1]));
  const expected = await page.evaluate(() => {
    const t = window.cbrtf.state.targets, sum = t.reduce((a, b) => a + b, 0);
    return t.map((v) => Number((v / sum * 100).toFixed(0)));
  });
  assert.deepEqual(percents, expected, 'moving one target updates every row\'s percentage');
  await page.locator('#optimise').click();
  await page.waitForFunction(() => /Optimising visibility (done|failed)/.test(document.querySelector('#status').textContent));
  assert.match(await page.locator('#status').innerText(), /done/, 'the re-optimisation succeeded');
  const shares = await page.evaluate(() => window.cbrtf.state.shares);
  assert.equal(shares.length, await page.locator('#sois .soi').count(), 'each SOI has a reached share');
  const firstShare = shares[0];
  assert.ok(firstShare === Math.max(...shares), `the SOI with the largest target got the largest share (${shares})`);
  const outcomes = await page.evaluate(() => window.cbrtf.state.outcomes);
  assert.equal(outcomes.length, shares.length, 'the optimiser gives a verdict on every target');
  const missed = outcomes.filter((o) => !o.met).map((o) => o.text);
  assert.deepEqual(await page.locator('#sois .miss').allInnerTexts(), missed.map((t) => `not reached: ${t}`),
    'every missed target is shown with its reached share and reason');

  await page.locator('#format').selectOption('slicer-vp');
  const [download] = await Promise.all([page.waitForEvent('download'), page.locator('#export').click()]);
  assert.equal(download.suggestedFilename(), 'tf.vp');
  // Slicer's .vp: six scalar lines, then the opacity, gradient and colour arrays, each
  // "count values...".
  const vp = readFileSync(await download.path(), 'utf8').trim().split('\n');
  assert.equal(vp.length, 9, '.vp has nine lines');
  for (const line of vp.slice(6)) {
    const [count, ...values] = line.split(' ').map(Number);
    assert.equal(values.length, count, `a .vp array holds its count of values: ${line.slice(0, 40)}`);
  }
  await page.screenshot({ path: `${outDir}/03-after-refine.png` });

  step('import the exported .vp, undo the import');
  const vpText = readFileSync(await download.path(), 'utf8');
  const componentsBefore = await page.evaluate(() => window.cbrtf.state.tf.components.length);
  await page.locator('#import').setInputFiles({ name: 'exported.vp', mimeType: 'text/plain', buffer: Buffer.from(vpText) });
  await page.waitForFunction(() => window.cbrtf.state.tf.name === 'exported' && dvrIdle());
  const imported = await page.evaluate(() => window.cbrtf.state.tf);
  assert.equal(imported.components.length, 1, 'a .vp imports as one component');
  assert.equal(imported.components[0].source, 'import');
  const reexported = await page.evaluate(async (tf) => (await fetch('/api/export', { method: 'POST', headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify({ tf, format: 'slicer-vp' }) })).text(), imported);
  assert.equal(reexported, vpText, 'the imported TF exports to the same .vp');
  await page.locator('#import').setInputFiles({ name: 'broken.vp', mimeType: 'text/plain', buffer: Buffer.from('1\n2 3\n') });
  await page.waitForSelector('#error:not([hidden])');
  assert.match(await page.locator('#error-text').innerText(), /Importing TF failed: .*broken\.vp/, 'a bad file is refused with its name');
  assert.equal(await page.evaluate(() => window.cbrtf.state.tf.name), 'exported', 'and leaves the TF as it was');
  await page.keyboard.press('Control+z');
  assert.equal(await page.evaluate(() => window.cbrtf.state.tf.components.length), componentsBefore, 'undo brings back the TF before the import');
  await page.waitForFunction(() => dvrIdle());

  step('save the session, reload the page, load the session');
  await page.locator('#views button[data-view=left]').click();
  await page.waitForFunction(() => dvrIdle());
  const viewState = () => page.evaluate(() => {
    const { state, dvr, slices } = window.cbrtf;
    return { volume: state.volume.id, tf: state.tf, targets: state.targets, camera: { ...dvr.camera }, cursor: state.cursor,
      window: state.window, lines: state.lines.map((l) => [l.from, l.to, l.labels]), zoom: slices.map((s) => s.zoom) };
  });
  const saved = await viewState();
  const savedDvr = await dvrHash();
  const [sessionFile] = await Promise.all([page.waitForEvent('download'), page.locator('#session-save').click()]);
  assert.equal(sessionFile.suggestedFilename(), 'cbrtf-session.json');
  const sessionPath = await sessionFile.path();
  assert.equal(JSON.parse(readFileSync(sessionPath, 'utf8')).format, 'cbrtf-session');
  await page.reload();
  await page.waitForFunction(() => window.cbrtf?.state.volume && Number(document.querySelector('#dvr').dataset.frames) >= 1 && dvrIdle());
  assert.notDeepEqual((await viewState()).tf, saved.tf, 'the reloaded page starts from its own TF');
  await page.locator('#session-load').setInputFiles(sessionPath);
  await page.waitForFunction(() => /Loading session done/.test(document.querySelector('#status').textContent) && dvrIdle());
  assert.deepEqual(await viewState(), saved, 'the loaded session has the saved TF, targets, camera, crosshair, window and lines');
  assert.equal(await dvrHash(), savedDvr, 'and renders the same 3D view');
  const axisBefore = await page.evaluate(() => [window.cbrtf.editor.lo, window.cbrtf.editor.hi]);
  const rangeBefore = await page.evaluate(() => [...window.cbrtf.editor.range]);  // before the axis's margin
  await page.locator('#session-load').setInputFiles({ name: 'not-a-session.json', mimeType: 'application/json', buffer: Buffer.from('{"format": "x"}') });
  await page.waitForSelector('#error:not([hidden])');
  assert.match(await page.locator('#error-text').innerText(), /not a cbrtf session/, 'a file that is not a session is refused');
  await page.locator('#error-close').click();

  // Standard views and Reset set the 3D camera (the server frames the body for each).
  const cameraAfter = async (view) => {
    await page.locator(`#views button[data-view=${view}]`).click();
    return page.evaluate(() => ({ ...window.cbrtf.dvr.camera }));
  };
  assert.deepEqual(await cameraAfter('posterior'), { azimuth: 180, elevation: 0, zoom: 1 }, 'P looks from behind');
  assert.deepEqual(await cameraAfter('superior'), { azimuth: 0, elevation: 90, zoom: 1 }, 'S looks down from above the head');
  const defaultView = await page.evaluate(() => window.cbrtf.state.volume.defaultView);
  assert.deepEqual(await cameraAfter('reset'), { ...defaultView, zoom: 1 }, 'Reset returns to the volume\'s default view');
  const marker = async (view) => { await cameraAfter(view); return page.locator('#orientation').evaluate((c) => c.dataset.view); };
  assert.equal(await marker('posterior'), 'P', 'the orientation marker shows the posterior end toward the viewer');
  assert.equal(await marker('superior'), 'S', 'and the superior end from above');
  assert.equal(await marker('left'), 'L');

  step('keys: ? and Esc, Home and End, r');
  await page.locator('body').click({ position: { x: 5, y: 5 } });
  await page.keyboard.press('?');
  assert.ok(await page.locator('#keys').isVisible(), '? shows the help');
  await page.screenshot({ path: `${outDir}/03-keys.png` });
  await page.keyboard.press('Escape');
  assert.ok(!(await page.locator('#keys').isVisible()), 'Esc closes it');
  await page.locator('#keys-open').click();
  assert.ok(await page.locator('#keys').isVisible(), 'the ? button shows it too');
  await page.locator('#keys-close').click();
  await axial.focus();
  await page.keyboard.press('End');
  assert.equal(await page.evaluate(() => window.cbrtf.slices[0].slice), nz - 1, 'End: the last slice');
  await page.keyboard.press('Home');
  assert.equal(await page.evaluate(() => window.cbrtf.slices[0].slice), 0, 'Home: the first slice');
  await page.keyboard.press('r');
  assert.deepEqual(await page.evaluate(() => ({ ...window.cbrtf.dvr.camera })), { ...defaultView, zoom: 1 }, 'r resets the 3D view');
  await page.waitForFunction(() => dvrIdle());

  step('click a point on the DVR');
  const matchesBefore = await page.locator('#matches').innerHTML();
  const dvrBox = await page.locator('#dvr').boundingBox();
  await page.mouse.click(dvrBox.x + dvrBox.width / 2, dvrBox.y + dvrBox.height / 2);
  await page.waitForFunction((html) => document.querySelector('#matches').innerHTML !== html && dvrIdle(), matchesBefore);
  const picked = await page.locator('#found .soi-found').evaluateAll((chips) => chips.map((c) => c.dataset.soi));
  console.log(`e2e: picked ray: ${picked.join(', ')}`);
  assert.ok(picked.length >= 1, 'the picked ray found SOIs');
  // The TF editor's axis: set from the KB's tents, it only widens for a TF beyond it.
  const axis = await page.evaluate(() => {
    const e = window.cbrtf.editor, hus = e.tf.components.flatMap((c) => c.points.map((p) => p.hu));
    return { lo: e.lo, hi: e.hi, tfLo: Math.min(...hus), tfHi: Math.max(...hus) };
  });
  assert.ok(axis.lo <= axisBefore[0] && axis.hi >= axisBefore[1], `the TF axis never narrows (${axis.lo}..${axis.hi})`);
  if (axis.tfLo >= rangeBefore[0] && axis.tfHi <= rangeBefore[1])
    assert.deepEqual([axis.lo, axis.hi], axisBefore, 'and stays put for a TF inside it');
  await page.screenshot({ path: `${outDir}/04-after-dvr-pick.png`, fullPage: true });

  // Drags a line on the axial slice `k` along row j from i0 to i1 (voxels), Shift held if
  // `add`; the query it starts is then running.
  const drawRow = async (j, k, i0, i1, add = false) => {
    await page.evaluate(() => { window.shownBefore = window.cbrtf.state.results.at(-1); });
    await page.evaluate((kk) => { const v = window.cbrtf.slices[0]; const c = [...window.cbrtf.state.cursor]; c[2] = kk; v.events.onCursor(c); }, k);
    await page.waitForFunction((kk) => window.cbrtf.slices[0].slice === kk, k);
    const b = await axial.boundingBox(), sc = await scaleOf(axial);
    const [p, q] = (await page.evaluate(([a, z, jj, kk]) => [window.cbrtf.slices[0].indexToCanvas([a, jj, kk]), window.cbrtf.slices[0].indexToCanvas([z, jj, kk])],
      [i0, i1, j, k])).map(([x, y]) => [b.x + x * sc, b.y + y * sc]);
    if (add) await page.keyboard.down('Shift');
    await page.mouse.move(p[0], p[1]);
    await page.mouse.down();
    await page.mouse.move((p[0] + q[0]) / 2, (p[1] + q[1]) / 2, { steps: 6 });
    await page.mouse.move(q[0], q[1], { steps: 6 });
    await page.mouse.up();
    if (add) await page.keyboard.up('Shift');
  };

  step('two lines as one query');
  // The second line: another row of the same slice, away from the first, through the body.
  let second = null;
  for (let j = 0; j < ny; j += 2) {
    if (Math.abs(j - row) < 20) continue;
    let first = -1, last = -1;
    for (let i = 0; i < nx; ++i) if (labels.at(i, j, slice) !== 0) { if (first < 0) first = i; last = i; }
    if (last - first < 40) continue;
    const sois = crossed(runsAlong(j, slice, first + 3, last - 3));
    if (!second || sois.length > second.sois.length) second = { j, first: first + 3, last: last - 3, sois };
  }
  assert.ok(second, 'a second row crosses the body');
  const answered = () => page.waitForFunction(() => window.cbrtf.state.results.at(-1) !== window.shownBefore && dvrIdle());
  await drawRow(row, slice, best.first, best.last);
  await answered();
  assert.equal(await page.evaluate(() => window.cbrtf.state.lines.length), 1, 'a plain drag starts a new query');
  await drawRow(second.j, slice, second.first, second.last, true);
  await answered();
  assert.equal(await page.evaluate(() => window.cbrtf.state.lines.length), 2, 'Shift+drag adds a line to it');
  const two = await page.evaluate(() => ({
    perLine: window.cbrtf.state.results.map((r) => r.sois),
    chips: [...document.querySelectorAll('#found .soi-found')].map((c) => c.dataset.soi),
    lines: [...document.querySelectorAll('#found .line-sois')].map((p) => p.textContent),
    components: window.cbrtf.state.tf.components.map((c) => c.name),
  }));
  console.log(`e2e: two lines: ${two.lines.join(' | ')}`);
  const union = [...new Set(two.perLine.flat())];
  assert.deepEqual(two.chips, union, 'the SOIs shown are the union of both lines\'');
  assert.deepEqual([...two.components].sort(), [...union].sort(), 'the TF has a component for each');
  assert.equal(two.lines.length, 2, 'each line\'s SOIs are listed');
  two.perLine.forEach((sois, i) => assert.equal(two.lines[i], `line ${i + 1}: ${sois.join(', ') || 'none'}`));
  assert.equal(await page.locator('#matches .line-matches').count(), 2, 'matches are shown for each line');
  await page.screenshot({ path: `${outDir}/06-two-lines.png` });

  step('a 2D TF: the gradient panel, a gradient opacity added, dragged and undone');
  const gradientCanvas = page.locator('#tf-gradient');
  assert.ok(await gradientCanvas.isHidden(), 'a 1D TF shows no gradient panel');
  const tfBefore2d = await tfText();
  const pastBefore2d = await page.evaluate(() => window.cbrtf.history.past.length);
  await page.locator('#tf2d').check();
  await drawRow(row, slice, best.first, best.last);
  await answered();
  const bands = await page.evaluate(() => window.cbrtf.state.tf.components.flatMap((c) => (c.owned || []).filter((o) => o.length === 4)).length);
  assert.ok(bands > 0, 'the 2D query owns intensities per gradient band');
  await gradientCanvas.scrollIntoViewIfNeeded();
  // Drawn at the size it is shown, with the regions bounded in gradient as rectangles.
  await page.waitForFunction(() => {
    const c = document.querySelector('#tf-gradient');
    return Math.abs(c.width - c.getBoundingClientRect().width) <= 1 && Number(c.dataset.bounded) > 0;
  });
  const axes = await page.evaluate(() => {
    const { editor, gradientPanel: p } = window.cbrtf;
    return { half: p.yOf(250) - (p.plot.y0 + p.plot.y1) / 2, x: [editor.lo, 0, editor.hi].map((hu) => p.xOf(hu) - editor.xOf(hu)) };
  });
  assert.ok(Math.abs(axes.half) < 0.5, `gradient on a square-root scale: 250 HU/mm half way up (${axes.half} px off)`);
  assert.ok(axes.x.every((d) => Math.abs(d) < 0.5), `intensity on the tent panel's axis (${axes.x} px off)`);
  // The largest of them is filled in its component's colour (45% over the panel's #111).
  const cell = await page.evaluate(() => {
    const { state, gradientPanel: p } = window.cbrtf;
    let best = null;
    state.tf.components.forEach((c) => (c.owned || []).filter((o) => o.length === 4).forEach((o) => {
      const w = p.xOf(o[1]) - p.xOf(o[0]), h = p.yOf(o[2]) - p.yOf(o[3] ?? Infinity);
      if (!best || w * h > best.area) best = { area: w * h, x: p.xOf(o[0]) + w / 2, y: p.yOf(o[2]) - h / 2, colour: c.colour, name: c.name };
    }));
    best.pixel = [...p.ctx.getImageData(Math.round(best.x), Math.round(best.y), 1, 1).data.slice(0, 3)];
    return best;
  });
  cell.colour.forEach((v, k) => assert.ok(Math.abs(cell.pixel[k] - (0.45 * v * 255 + 0.55 * 17)) <= 3,
    `the ${cell.name} region at (${cell.x.toFixed(0)}, ${cell.y.toFixed(0)}) is drawn in its colour (${cell.pixel} for ${cell.colour})`));
  // A gradient opacity on the SOI that shows most in the 3D view, so that it shows there.
  const soi = await page.evaluate(() => { const s = window.cbrtf.state; return s.tf.components[s.shares.indexOf(Math.max(...s.shares))].name; });
  const gradientOf = () => page.evaluate((n) => window.cbrtf.state.tf.components.find((c) => c.name === n).gradientOpacity, soi);
  await page.locator('#gradient-soi').selectOption(soi);
  await page.locator('#gradient-opacity').click();
  assert.deepEqual(await gradientOf(), [[0, 1], [1000, 1]], `the button gives ${soi} a gradient opacity of 1`);
  assert.equal(await page.locator('#gradient-opacity').innerText(), 'Remove gradient opacity');
  await page.waitForFunction(() => dvrIdle());
  const gBox = await gradientCanvas.boundingBox();
  const gScale = gBox.width / (await gradientCanvas.evaluate((c) => c.width));
  const onPanel = async (factor, gradient) => {
    const [x, y] = await page.evaluate(([f, g]) => [window.cbrtf.gradientPanel.factorX(f), window.cbrtf.gradientPanel.yOf(g)], [factor, gradient]);
    return [gBox.x + x * gScale, gBox.y + y * gScale];
  };
  const dragOnPanel = async (from, to) => {
    await page.mouse.move(...from);
    await page.mouse.down();
    await page.mouse.move(...to, { steps: 6 });
    await page.mouse.up();
  };
  const dvrBeforeGradient = await dvrHash();
  frames = await page.evaluate(() => Number(document.querySelector('#dvr').dataset.frames));
  await dragOnPanel(await onPanel(1, 0), await onPanel(0.05, 50));
  await page.waitForFunction((n) => Number(document.querySelector('#dvr').dataset.frames) > n && dvrIdle(), frames);
  let curve = await gradientOf();
  assert.ok(curve[0][1] < 0.1 && Math.abs(curve[0][0] - 50) < 5, `the low-gradient point moved to factor 0.05 at 50 HU/mm (${curve[0]})`);
  assert.notEqual(await dvrHash(), dvrBeforeGradient, `the DVR follows ${soi}'s gradient opacity`);
  await page.mouse.dblclick(...await onPanel(0.5, 360));
  curve = await gradientOf();
  assert.equal(curve.length, 3, 'a double-click adds a point');
  assert.ok(curve[0][0] < curve[1][0] && curve[1][0] < curve[2][0], `in gradient order (${JSON.stringify(curve)})`);
  await page.mouse.dblclick(...await onPanel(curve[1][1], curve[1][0]));
  assert.equal((await gradientOf()).length, 2, 'a double-click on a point removes it');
  await dragOnPanel(await onPanel(1, 1000), [gBox.x + gBox.width / 2, gBox.y + gBox.height + 30]);
  curve = await gradientOf();
  assert.ok(curve[0][0] >= 0 && curve[1][0] > curve[0][0], `a point dragged below its neighbour stays above it (${JSON.stringify(curve)})`);
  await page.waitForFunction(() => dvrIdle());
  await page.locator('#tf-editor').screenshot({ path: `${outDir}/09-tf-2d-editor.png` });
  await page.screenshot({ path: `${outDir}/09-tf-2d.png` });
  const edits = await page.evaluate((n) => window.cbrtf.history.past.length - n, pastBefore2d);
  for (let n = 0; n < edits; ++n) await page.locator('#undo').click();
  assert.equal(await tfText(), tfBefore2d, 'undo goes back through the gradient edits and the 2D query');
  assert.ok(await gradientCanvas.isHidden(), 'to the 1D TF, without the gradient panel');
  await page.locator('#tf2d').uncheck();
  await page.waitForFunction(() => dvrIdle());

  step('cancel a running query (the button, then Esc)');
  for (const how of ['button', 'Escape']) {
    const resultsBefore = await page.evaluate(() => JSON.stringify(window.cbrtf.state.results.map((r) => r.sois)));
    await drawRow(row, slice, best.first, best.last);
    await page.waitForSelector('#cancel:not([hidden])');
    if (how === 'button') await page.locator('#cancel').click();
    else await page.keyboard.press('Escape');
    await page.waitForFunction(() => /cancelled/.test(document.querySelector('#status').textContent));
    assert.ok(await page.locator('#cancel').isHidden(), `${how}: the Cancel button goes away`);
    assert.ok(await page.locator('#error').isHidden(), `${how}: a cancelled query is not an error`);
    assert.equal(await page.evaluate(() => JSON.stringify(window.cbrtf.state.results.map((r) => r.sois))), resultsBefore,
      `${how}: the earlier result stays`);
  }

  step('a line through air shows a readable error');
  const air = toPage(await page.evaluate(() => window.cbrtf.slices[0].indexToCanvas([2, 2, window.cbrtf.slices[0].slice])));
  await page.mouse.move(air[0], air[1]);
  await page.mouse.down();
  await page.mouse.move(air[0] + 40, air[1] + 2, { steps: 5 });
  await page.mouse.up();
  await page.waitForSelector('#error:not([hidden])');
  const message = await page.locator('#error-text').innerText();
  console.log(`e2e: error shown: ${message}`);
  assert.match(message, /failed: .+/);
  await page.screenshot({ path: `${outDir}/05-error.png` });

  if (realctDir) {
    const open = async (id) => {
      await page.locator('#volume').selectOption(id);
      await page.waitForFunction((v) => window.cbrtf.state.volume?.id === v && dvrIdle(), id);
      return page.evaluate(() => {
        const v = window.cbrtf.state.volume;
        let sum = 0;
        for (const x of v.voxels) sum += x;
        return { dims: v.dims, sum };
      });
    };
    const fileSum = (nifti) => nifti.data.reduce((a, b) => a + b, 0);

    step('a real CT as DICOM series');
    const dicom = await open('realct/example_ct_dicom');
    const decoded = readNifti(`${realctDir}/example_ct_dicom_hu.nii.gz`);
    assert.deepEqual(dicom.dims, decoded.dims, 'the DICOM series has its 512 x 512 x 20 voxels');
    assert.equal(dicom.sum, fileSum(decoded), 'the same HU as the series decoded to NIfTI');
    await page.screenshot({ path: `${outDir}/07-realct-dicom.png` });

    step('a real CT as NIfTI, a line across its labelled structures');
    const ct = await open('realct/example_ct.nii.gz');
    const ctFile = readNifti(`${realctDir}/example_ct.nii.gz`), soi = readNifti(`${realctDir}/example_ct_soi.nii.gz`);
    assert.deepEqual(ct.dims, ctFile.dims, 'the NIfTI has its voxels');
    assert.equal(ct.sum, fileSum(ctFile), 'the same HU as the file');
    assert.equal(soi.sformCode > 0, true, 'the labels carry an sform');
    const names = ['background', 'artery', 'bone', 'kidney', 'liver', 'lung', 'spleen'];
    // The axial row (in the file's grid) crossing most labelled structures, liver among them.
    let row = null;
    const [sx, sy, sz] = soi.dims;
    for (let k = 0; k < sz; k += 2)
      for (let j = 0; j < sy; j += 2) {
        const seen = new Set();
        let first = -1, last = -1;
        for (let i = 0; i < sx; ++i) {
          const l = soi.at(i, j, k);
          if (l) { seen.add(names[l]); if (first < 0) first = i; last = i; }
        }
        if (seen.has('liver') && (!row || seen.size > row.sois.length)) row = { j, k, first, last, sois: [...seen] };
      }
    assert.ok(row, 'some axial row of example_ct crosses the liver');
    const ends = [soi.lps([row.first, row.j, row.k]), soi.lps([row.last, row.j, row.k])];
    const onPage = await page.evaluate((mm) => {
      const { state, slices } = window.cbrtf;
      const idx = mm.map((p) => state.volume.physicalToIndex(p));
      const cursor = [...state.cursor];
      cursor[2] = Math.round(idx[0][2]);
      slices[0].events.onCursor(cursor);
      return { k: cursor[2], ends: idx.map((i) => slices[0].indexToCanvas(i)) };
    }, ends);
    await page.waitForFunction((k) => window.cbrtf.slices[0].slice === k, onPage.k);
    const b = await axial.boundingBox(), sc = await scaleOf(axial);
    const [p, q] = onPage.ends.map(([x, y]) => [b.x + x * sc, b.y + y * sc]);
    await page.evaluate(() => { window.shownBefore = window.cbrtf.state.results.at(-1); });
    await page.mouse.move(p[0], p[1]);
    await page.mouse.down();
    await page.mouse.move(q[0], q[1], { steps: 10 });
    await page.mouse.up();
    await page.waitForFunction(() => (window.cbrtf.state.results.at(-1) !== window.shownBefore ||
      /failed/.test(document.querySelector('#status').textContent)) && dvrIdle());
    assert.match(await page.locator('#status').innerText(), /done/, 'the query on the real CT succeeded');
    const real = await page.evaluate(() => ({ sois: window.cbrtf.state.results[0].sois, far: window.cbrtf.state.results[0].far_from_kb,
      labels: window.cbrtf.state.lines[0].labels.length }));
    console.log(`e2e: real CT line: labelled ${row.sois.join(', ')}; shown ${real.sois.join(', ')}; far from the KB: ${real.far?.far}`);
    assert.ok(real.labels > 10, 'the line carries per-sample labels');
    assert.equal(await page.locator('#found .far').count(), real.far?.far ? 1 : 0, 'the far-from-KB warning is shown exactly when the server flags it');
    assert.equal(await page.locator('#legend li').count(), await page.locator('#sois .soi').count(), 'the legend follows the TF');
    await page.screenshot({ path: `${outDir}/08-realct-query.png` });
  }
} catch (e) {
  failures.push(e.message);
} finally {
  await browser.close();
}
writeFileSync(`${outDir}/result.txt`, failures.length ? failures.join('\n') + '\n' : 'passed\n');
if (failures.length) {
  console.error(`e2e: FAILED\n  ${failures.join('\n  ')}`);
  process.exit(1);
}
console.log(`e2e: passed; screenshots in ${outDir}`);
