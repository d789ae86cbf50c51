// End-to-end test of the web app in real headless Chromium (Debian's, never a downloaded
// one): open the page, scroll the axial view to the slice whose row crosses most SOIs
// (liver among them), draw a line along that row, and check the SOIs shown against the
// phantom's own labels along that line, that the labels are drawn on the line and that
// the DVR changed; then click the DVR and check a second result; then a line through
// air, which must show a readable error.
// Usage: node app.test.mjs URL LABELS.nii.gz OUTDIR (the labels of the page's first volume)
import { mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { createHash } from 'node:crypto';
import assert from 'node:assert/strict';
import { launchChromium } from './browser.mjs';
import { readNifti } from './nifti.mjs';

const [url, labelsPath, outDir] = process.argv.slice(2);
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
  // The DVR is idle: its last frame was a full one and nothing is in flight or waiting.
  await page.addInitScript(() => {
    window.dvrIdle = () => {
      const d = window.cbrtf?.dvr;
      return d && !d.inFlight && !d.pending && document.querySelector('#dvr').dataset.lastFrame === 'full' &&
        !document.querySelector('#status').classList.contains('busy');
    };
  });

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
  const labelled = await page.evaluate(() => window.cbrtf.state.line.labels.length);
  assert.ok(labelled > 10, 'the line carries per-sample labels');
  const dvrAfter = await dvrHash();
  assert.notEqual(dvrAfter, dvrBefore, 'the DVR changed with the TF');
  await page.screenshot({ path: `${outDir}/02-after-line-query.png` });
  await page.screenshot({ path: `${outDir}/02-after-line-query-full.png`, fullPage: true });

  step('refine: drag a tent apex, delete and add an SOI, re-optimise, export');
  const tfCanvas = page.locator('#tf');
  const tfBox = await tfCanvas.boundingBox();
  const tfScale = tfBox.width / (await tfCanvas.evaluate((c) => c.width));
  const apex = await page.evaluate(() => {
    const e = window.cbrtf.editor, c = e.tf.components[0], p = c.points[c.apex ?? 1];
    return { x: e.xOf(p.hu), y: e.yOf(p.opacity), hu: p.hu, opacity: p.opacity };
  });
  let frames = await page.evaluate(() => Number(document.querySelector('#dvr').dataset.frames));
  const dvrBeforeDrag = await dvrHash();
  await page.mouse.move(tfBox.x + apex.x * tfScale, tfBox.y + apex.y * tfScale);
  await page.mouse.down();
  await page.mouse.move(tfBox.x + (apex.x + 25) * tfScale, tfBox.y + (apex.y - 30) * tfScale, { steps: 6 });
  await page.mouse.up();
  await page.waitForFunction((n) => Number(document.querySelector('#dvr').dataset.frames) > n && dvrIdle(), frames);
  const dragged = await page.evaluate(() => { const c = window.cbrtf.state.tf.components[0]; return c.points[c.apex ?? 1]; });
  assert.ok(dragged.hu > apex.hu && dragged.opacity > apex.opacity, 'the apex moved right and up');
  assert.notEqual(await dvrHash(), dvrBeforeDrag, 'the DVR followed the tent');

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

  // Standard views and Reset set the 3D camera (the server frames the body for each).
  const cameraAfter = async (view) => {
    await page.locator(`#views button[data-view=${view}]`).click();
    return page.evaluate(() => ({ ...window.cbrtf.dvr.camera }));
  };
  assert.deepEqual(await cameraAfter('posterior'), { azimuth: 180, elevation: 0, zoom: 1 }, 'P looks from behind');
  assert.deepEqual(await cameraAfter('superior'), { azimuth: 0, elevation: 90, zoom: 1 }, 'S looks down from above the head');
  const defaultView = await page.evaluate(() => window.cbrtf.state.volume.defaultView);
  assert.deepEqual(await cameraAfter('reset'), { ...defaultView, zoom: 1 }, 'Reset returns to the volume\'s default view');

  step('click a point on the DVR');
  const matchesBefore = await page.locator('#matches').innerHTML();
  const dvrBox = await page.locator('#dvr').boundingBox();
  await page.mouse.click(dvrBox.x + dvrBox.width / 2, dvrBox.y + dvrBox.height / 2);
  await page.waitForFunction((html) => document.querySelector('#matches').innerHTML !== html && dvrIdle(), matchesBefore);
  const picked = await page.locator('#found .soi-found').evaluateAll((chips) => chips.map((c) => c.dataset.soi));
  console.log(`e2e: picked ray: ${picked.join(', ')}`);
  assert.ok(picked.length >= 1, 'the picked ray found SOIs');
  await page.screenshot({ path: `${outDir}/04-after-dvr-pick.png`, fullPage: true });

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
