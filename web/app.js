// The quarter-view app: wiring between the views, the panel and the API. State lives here;
// the views draw it and report what the user did.
import { api } from './api.js';
import { Volume } from './volume.js';
import { SliceView, windowLut } from './slices.js';
import { DvrView } from './dvr.js';
import { TfEditor, rgb } from './tf_editor.js';
import { renderMatches } from './matches.js';

const $ = (id) => document.getElementById(id);

const state = {
  kb: null,
  volume: null,
  cursor: [0, 0, 0],
  window: { level: 40, width: 400 },
  lut: windowLut(40, 400),
  line: null,        // { from, to, step, labels, colourOf }
  tf: null,          // cbrtf TF JSON
  targets: [],       // per component, as the sliders hold them (normalised when sent)
  shares: [],        // reached visibility per component, when known
  outcomes: [],      // per component, the optimiser's verdict on its target ({met, text})
};

// Progress and errors: one status line with a spinner and the elapsed time, one banner.
let busy = 0;
async function withProgress(label, work) {
  ++busy;
  $('error').hidden = true;  // a new operation replaces an old failure
  const status = $('status');
  const name = label.replace(/…$/, '');
  const start = performance.now();
  const seconds = () => ((performance.now() - start) / 1000).toFixed(1);
  status.classList.add('busy');
  const tick = () => { status.textContent = `${label} ${seconds()} s`; };
  tick();
  const timer = setInterval(tick, 100);
  let outcome = 'done';
  try {
    return await work();
  } catch (e) {
    outcome = 'failed';
    showError(`${name} failed: ${e.message}`);
    return undefined;
  } finally {
    clearInterval(timer);
    if (--busy === 0) {
      status.classList.remove('busy');
      status.textContent = `${name} ${outcome} after ${seconds()} s`;
    }
  }
}

function showError(message) {
  $('error-text').textContent = message;
  $('error').hidden = false;
}
$('error-close').onclick = () => { $('error').hidden = true; };
window.addEventListener('unhandledrejection', (e) => showError(String(e.reason?.message || e.reason)));

const colourOfName = (name) => (state.kb?.colours[name] ? rgb(state.kb.colours[name]) : 'rgb(150,150,150)');

// The views.
const events = {
  onCursor: (idx) => { state.cursor = idx.map((v, a) => Math.max(0, Math.min(state.volume.dims[a] - 1, v))); drawSlices(); },
  onLine: (from, to) => query({ from, to }),
  onWindow: (level, width) => setWindow(level, width),
};
const slices = [new SliceView($('axial'), 2, state, events), new SliceView($('coronal'), 1, state, events),
  new SliceView($('sagittal'), 0, state, events)];
let drawQueued = false;
function drawSlices() {
  if (drawQueued) return;
  drawQueued = true;
  requestAnimationFrame(() => { drawQueued = false; for (const s of slices) s.draw(); });
}
function setWindow(level, width) {
  state.window = { level, width };
  state.lut = windowLut(level, width);
  drawSlices();
}
$('window-preset').onchange = (e) => { const [l, w] = e.target.value.split(',').map(Number); setWindow(l, w); };

const dvr = new DvrView($('dvr'), (camera, shading) =>
  state.tf ? api.render({ volume: state.volume.id, tf: state.tf, camera, shading }) : Promise.resolve(null), {
  onPick: (x, y, camera) => query({ camera, x, y }),
  onFrame: (kind, ms) => { $('dvr').title = `last ${kind} frame ${ms.toFixed(0)} ms · drag: rotate · wheel: zoom · click: query along the viewing ray`; },
  onError: (e) => showError(`rendering failed: ${e.message}`),
});

// Standard views in the server's camera terms: azimuth about the superior axis (+90: from
// the patient's left), elevation (+90: from above the head); Reset is the volume's own.
const STANDARD_VIEWS = {
  anterior: [0, 0], posterior: [180, 0], left: [90, 0], right: [-90, 0], superior: [0, 90], inferior: [0, -90],
};
for (const button of document.querySelectorAll('#views button')) {
  button.onclick = () => {
    if (!state.volume) return;
    const d = state.volume.defaultView;
    const [azimuth, elevation] = button.dataset.view === 'reset' ? [d.azimuth, d.elevation] : STANDARD_VIEWS[button.dataset.view];
    Object.assign(dvr.camera, { azimuth, elevation, zoom: 1 });
    dvr.request(false);
  };
}

const editor = new TfEditor($('tf'), {
  onChange: () => dvr.request(true),
  onCommit: () => { state.shares = []; state.outcomes = []; dvr.request(false); drawSois(); },  // shares were of the old TF
});

// A starting TF before any query: the KB's bone tent, so the DVR shows something familiar.
function tentComponent(t) {
  const colour = state.kb.colours[t.soi] || [0.6, 0.6, 0.6];
  return {
    name: t.soi, colour, source: 'kb', apex: 1, points: [
      { hu: t.low, opacity: 0, colour: [0, 0, 0] },
      { hu: t.mean, opacity: 0.3, colour },
      { hu: t.high, opacity: 0, colour: [0, 0, 0] },
    ],
  };
}
function startingTf() {
  const bone = state.kb.kb_tents.find((t) => t.soi === 'bone') || state.kb.kb_tents[0];
  return bone ? { format: 'cbrtf-transfer-function', version: 1, components: [tentComponent(bone)] } : null;
}

function setTf(tf, targets, shares, outcomes) {
  state.tf = tf;
  state.targets = targets || tf.components.map(() => 1 / tf.components.length);
  state.shares = shares || [];
  state.outcomes = outcomes || [];
  editor.set(tf);
  drawSois();
  dvr.request(false);
}

// "target 40% · reached 38%" for component i, with the targets summing to `total`.
function shareText(i, total) {
  const reached = state.shares[i] !== undefined ? `${(state.shares[i] * 100).toFixed(0)}%` : '–';
  return `target ${(state.targets[i] / total * 100).toFixed(0)}% · reached ${reached}`;
}

// The SOI panel: colour, name, target slider with the share reached, delete.
function drawSois() {
  const box = $('sois');
  box.replaceChildren();
  const tf = state.tf;
  if (!tf) return;
  const total = state.targets.reduce((a, b) => a + b, 0) || 1;
  tf.components.forEach((c, i) => {
    const row = document.createElement('div');
    row.className = 'soi';
    row.dataset.soi = c.name;
    const swatch = document.createElement('span');
    swatch.className = 'swatch';
    swatch.style.background = rgb(c.colour);
    const name = document.createElement('span');
    name.textContent = c.name;
    name.className = 'soi-name';
    name.title = `tent from ${c.source || 'import'}`;
    const slider = document.createElement('input');
    Object.assign(slider, { type: 'range', min: 0, max: 100, value: Math.round(state.targets[i] / total * 100), title: 'target visibility' });
    const share = document.createElement('span');
    share.className = 'share';
    share.textContent = shareText(i, total);
    slider.oninput = () => {
      state.targets[i] = Number(slider.value) / 100;
      // Targets are shares of their sum: moving one changes every row's percentage.
      const t = state.targets.reduce((a, b) => a + b, 0) || 1;
      box.querySelectorAll('.soi .share').forEach((label, k) => { label.textContent = shareText(k, t); });
    };
    const del = document.createElement('button');
    del.textContent = '×';
    del.title = `delete ${c.name}`;
    del.disabled = tf.components.length === 1;
    del.onclick = () => {
      tf.components.splice(i, 1);
      state.targets.splice(i, 1);
      state.shares = [];
      setTf(tf, state.targets, []);
    };
    row.append(swatch, name, slider, share, del);
    box.append(row);
    const outcome = state.outcomes[i];
    if (outcome && !outcome.met) {  // the optimiser says which target it missed, and why
      const miss = document.createElement('p');
      miss.className = 'miss';
      miss.dataset.soi = c.name;
      miss.textContent = `not reached: ${outcome.text}`;
      box.append(miss);
    }
  });
  const add = $('add-soi');
  add.replaceChildren();
  for (const t of state.kb.kb_tents)
    if (!tf.components.some((c) => c.name === t.soi)) add.append(new Option(t.soi, t.soi));
  $('add').disabled = add.options.length === 0;
}

$('add').onclick = () => {
  const t = state.kb.kb_tents.find((k) => k.soi === $('add-soi').value);
  if (!t || !state.tf) return;
  state.tf.components.push(tentComponent(t));
  state.targets.push(1 / state.tf.components.length);
  setTf(state.tf, state.targets, []);
};

function targetSpec() {
  const total = state.targets.reduce((a, b) => a + b, 0);
  if (!(total > 0)) throw new Error('set at least one target above 0');
  return state.tf.components.map((c, i) => `${c.name}=${state.targets[i] / total}`).join(',');
}

$('optimise').onclick = () => withProgress('Optimising visibility…', async () => {
  const r = await api.optimise({ volume: state.volume.id, tf: state.tf, targets: targetSpec() });
  setTf(r.tf, state.targets, r.shares, r.outcomes);
});

$('export').onclick = () => withProgress('Exporting…', async () => {
  const { blob, file } = await api.exportTf({ tf: state.tf, format: $('format').value });
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob);
  a.download = file;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
});

// A query by a drawn line ({from, to}) or a DVR click ({camera, x, y}). Only the newest
// query (or volume) counts: an older answer arriving late is dropped.
let generation = 0;
function query(what) {
  const mine = ++generation;
  return withProgress('Retrieving and optimising…', async () => {
    const body = { volume: state.volume.id, ...what };
    const r = what.camera ? await api.pick(body) : await api.query(body);
    if (mine === generation) showResult(r);
  });
}

function showResult(r) {
  const q = r.query;
  state.line = { from: q.entry_mm, to: q.exit_mm, step: q.step_mm, labels: r.sample_labels, colourOf: colourOfName };
  // Bring the slices to the middle of the line, so a picked ray is visible too.
  const mid = state.volume.physicalToIndex(q.entry_mm.map((v, k) => (v + q.exit_mm[k]) / 2));
  state.cursor = mid.map((v, a) => Math.max(0, Math.min(state.volume.dims[a] - 1, Math.round(v))));
  drawSlices();
  $('hint').hidden = true;
  const found = document.createElement('div');
  found.id = 'found';
  found.append('Found: ');
  for (const s of r.sois) {
    const chip = document.createElement('span');
    chip.className = 'chip soi-found';
    chip.dataset.soi = s;
    chip.textContent = s;
    const confidence = r.soi_confidence?.[s];
    if (confidence !== undefined) {
      const c = document.createElement('small');
      c.className = 'confidence';
      c.textContent = ` ${confidence.toFixed(1)}`;
      chip.append(c);
      chip.title = `confidence ${confidence.toFixed(2)}: the share of the 10 best KB matches that contain ${s}`;
    }
    chip.style.borderColor = colourOfName(s);
    found.append(chip);
  }
  if (r.far_from_kb?.far) {
    const far = document.createElement('p');
    far.id = 'far';
    far.className = 'far';
    far.textContent = r.far_from_kb.message;
    found.append(far);
  }
  $('found')?.remove();
  $('sois').before(found);
  setTf(r.tf, r.targets, r.shares, r.outcomes);
  renderMatches($('matches'), r, state.kb);
}

async function loadVolume(id) {
  const mine = ++generation;
  await withProgress('Loading volume…', async () => {
    const [info, voxels, histogram] = await Promise.all([api.volume(id), api.voxels(id), api.histogram(id)]);
    if (mine !== generation) return;
    state.volume = new Volume(info, voxels);
    // Each volume starts from its own default view (anterior, or face-on for a thin slab).
    Object.assign(dvr.camera, { azimuth: info.default_view.azimuth, elevation: info.default_view.elevation, zoom: 1 });
    state.cursor = info.dims.map((d) => Math.floor(d / 2));
    state.line = null;
    for (const s of slices) s.setVolume(state.volume);
    editor.setHistogram(histogram);
    $('matches').replaceChildren();
    $('found')?.remove();
    $('hint').hidden = false;
    drawSlices();
    setTf(startingTf() || state.tf);
  });
}

async function main() {
  const ok = await withProgress('Connecting…', async () => {
    state.kb = await api.kb();
    state.kb.colours = Object.fromEntries(Object.entries(state.kb.colours).map(([k, c]) => [k, c.map((v) => v / 255)]));
    const volumes = await api.volumes();
    if (!volumes.length) throw new Error('the server has no volumes in its data folders');
    const select = $('volume');
    for (const v of volumes) select.append(new Option(v.id, v.id));
    const wanted = new URLSearchParams(location.search).get('volume');
    if (wanted && volumes.some((v) => v.id === wanted)) select.value = wanted;
    select.onchange = () => loadVolume(select.value);
    return true;
  });
  if (ok) await loadVolume($('volume').value);
}

window.cbrtf = { state, slices, dvr, editor };  // for the end-to-end test and benchmarks
main();
