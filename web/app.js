// The quarter-view app: wiring between the views, the panel and the API. State lives here;
// the views draw it and report what the user did.
import { api } from './api.js';
import { Volume } from './volume.js';
import { SliceView, windowLut } from './slices.js';
import { DvrView } from './dvr.js';
import { TfEditor, rgb } from './tf_editor.js';
import { GradientPanel } from './tf_gradient.js';
import { renderMatches } from './matches.js';

const $ = (id) => document.getElementById(id);

const state = {
  kb: null,
  volume: null,
  cursor: [0, 0, 0],
  window: { level: 40, width: 400 },
  lut: windowLut(40, 400),
  lines: [],         // the query's lines: { from, to, step, labels, colourOf }
  results: [],       // the API's answer for each line, in order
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
  const tick = () => { status.textContent = status.title = `${label} ${seconds()} s`; };
  tick();
  const timer = setInterval(tick, 100);
  let outcome = 'done';
  try {
    return await work();
  } catch (e) {
    if (e.name === 'AbortError') {
      outcome = 'cancelled';
      return undefined;
    }
    outcome = 'failed';
    showError(`${name} failed: ${e.message}`);
    return undefined;
  } finally {
    clearInterval(timer);
    if (--busy === 0) {
      status.classList.remove('busy');
      status.textContent = status.title = `${name} ${outcome} after ${seconds()} s`;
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
  onLine: (from, to, add) => query({ from, to }, add),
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
// The preset menu names the window shown: a preset's, or "custom" with its numbers.
function setWindow(level, width) {
  state.window = { level, width };
  state.lut = windowLut(level, width);
  const menu = $('window-preset');
  const preset = [...menu.options].find((o) => o.value === `${level},${width}`);
  const custom = menu.querySelector('option[value=custom]');
  custom.hidden = Boolean(preset);
  custom.textContent = `custom (W${Math.round(width)} L${Math.round(level)})`;
  menu.value = preset ? preset.value : 'custom';
  drawSlices();
}
$('window-preset').onchange = (e) => { const [l, w] = e.target.value.split(',').map(Number); setWindow(l, w); };

const dvr = new DvrView($('dvr'), (camera, shading) =>
  state.tf ? api.render({ volume: state.volume.id, tf: state.tf, camera, shading }) : Promise.resolve(null), {
  onPick: (x, y, camera) => query({ camera, x, y }),
  onFrame: (kind, ms) => { $('dvr').title = `last ${kind} frame ${ms.toFixed(0)} ms · drag: rotate · wheel: zoom · click: query along the viewing ray`; },
  onError: (e) => showError(`rendering failed: ${e.message}`),
}, $('orientation'));

// Canvas backing sizes follow their boxes on the page (CSS pixels), so the views use the
// window whatever its size.
const sized = new ResizeObserver((entries) => {
  for (const entry of entries) {
    const c = entry.target, box = entry.contentBoxSize[0];
    const w = Math.max(1, Math.round(box.inlineSize)), h = Math.max(1, Math.round(box.blockSize));
    if (c.width === w && c.height === h) continue;
    c.width = w;
    c.height = h;
    if (c.id === 'dvr') dvr.resized();
    else if (c.id === 'tf' || c.id === 'tf-gradient') editor.draw();
    else for (const s of slices) if (s.canvas === c) { s.resize(); s.draw(); }
  }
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
function resetViews() {
  document.querySelector('#views button[data-view=reset]').click();
  for (const s of slices) s.resetView();
}

const editor = new TfEditor($('tf'), {
  onChange: () => dvr.request(true),
  onCommit: () => { state.shares = []; state.outcomes = []; record(); dvr.request(false); drawSois(); },  // shares were of the old TF
  onDraw: () => gradientPanel.draw(),
});
const gradientPanel = new GradientPanel(editor, { canvas: $('tf-gradient'), soi: $('gradient-soi'), toggle: $('gradient-opacity') });
for (const c of [...slices.map((s) => s.canvas), $('dvr'), $('tf'), $('tf-gradient')]) sized.observe(c);

// Undo and redo of TF edits: snapshots of the TF with its targets (and the shares and
// verdicts that belong to it), one per committed change.
const history = { past: [], future: [], current: null };
const HISTORY_DEPTH = 200;
const snapshot = () => JSON.stringify({ tf: state.tf, targets: state.targets, shares: state.shares, outcomes: state.outcomes });
function record() {
  if (!state.tf) return;
  const s = snapshot();
  if (s === history.current) return;  // a click on a point without moving it
  if (history.current !== null) history.past.push(history.current);
  if (history.past.length > HISTORY_DEPTH) history.past.shift();
  history.current = s;
  history.future = [];
  historyButtons();
}
function resetHistory() {
  history.past = [];
  history.future = [];
  history.current = null;
  record();
}
function travel(from, to) {
  if (!from.length) return;
  to.push(history.current);
  history.current = from.pop();
  const { tf, targets, shares, outcomes } = JSON.parse(history.current);
  applyTf(tf, targets, shares, outcomes);
  historyButtons();
}
const undo = () => travel(history.past, history.future);
const redo = () => travel(history.future, history.past);
function historyButtons() {
  $('undo').disabled = history.past.length === 0;
  $('redo').disabled = history.future.length === 0;
}
$('undo').onclick = undo;
$('redo').onclick = redo;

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

// A new TF, recorded for undo; applyTf shows one without recording it.
function setTf(tf, targets, shares, outcomes) {
  applyTf(tf, targets, shares, outcomes);
  record();
}
function applyTf(tf, targets, shares, outcomes) {
  state.tf = tf;
  state.targets = targets || tf.components.map(() => 1 / tf.components.length);
  state.shares = shares || [];
  state.outcomes = outcomes || [];
  editor.set(tf);
  drawSois();
  dvr.request(false);
}

// The 3D view's legend: each component's colour and name, and its reached share when known.
function drawLegend() {
  const list = $('legend');
  list.replaceChildren();
  state.tf?.components.forEach((c, i) => {
    const item = document.createElement('li');
    item.dataset.soi = c.name;
    const swatch = document.createElement('span');
    swatch.className = 'swatch';
    swatch.style.background = rgb(c.colour);
    const reached = state.shares[i] !== undefined ? ` ${(state.shares[i] * 100).toFixed(0)}%` : '';
    item.append(swatch, `${c.name}${reached}`);
    list.append(item);
  });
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
  drawLegend();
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
    slider.onchange = record;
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

// A TF file from elsewhere: the server reads it (cbrtf, Slicer .vp / .vp.json, ParaView)
// and answers cbrtf's TF JSON; nothing is written on the server.
$('import').onchange = (e) => {
  const file = e.target.files[0];
  e.target.value = '';  // the same file may be chosen again
  if (!file) return;
  withProgress('Importing TF…', async () => {
    const tf = await api.importTf({ file: file.name, text: await file.text() });
    setTf(tf);
  });
};

function download(blob, file) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob);
  a.download = file;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}

$('export').onclick = () => withProgress('Exporting…', async () => {
  const { blob, file, warning } = await api.exportTf({ tf: state.tf, format: $('format').value });
  download(blob, file);
  if (warning) showError(`${file} was written with a warning: ${warning}`);
});

// A query by a drawn line ({from, to}) or a DVR click ({camera, x, y}); `add`: one more
// line of the current query (Shift+drag), whose SOIs join the others'. Only the newest
// query (or volume) counts: an older answer arriving late is dropped, and Cancel (or Esc)
// stops waiting for the running one.
let generation = 0;
let running = null;  // the AbortController of the query in flight
function query(what, add = false) {
  const mine = ++generation;
  running?.abort();
  const control = new AbortController();
  running = control;
  $('cancel').hidden = false;
  const earlier = add ? state.results : [];
  return withProgress('Retrieving and optimising…', async () => {
    try {
      const body = { volume: state.volume.id, ...what, tf2d: $('tf2d').checked };
      const r = what.camera ? await api.pick(body, control.signal) : await api.query(body, control.signal);
      if (mine !== generation) return;
      if (!earlier.length) { showResults([r], r); return; }
      // Several lines: the union of their SOIs, each component's tent from the first line
      // that found it, optimised together.
      const results = [...earlier, r];
      const components = [];
      for (const x of results)
        for (const c of x.tf.components) if (!components.some((k) => k.name === c.name)) components.push(c);
      const tf = { ...r.tf, components };
      const targets = components.map(() => 1 / components.length);
      const o = await api.optimise({ volume: state.volume.id, tf, targets: components.map((c) => `${c.name}=${1 / components.length}`).join(',') },
        control.signal);
      if (mine === generation) showResults(results, { tf: o.tf, targets, shares: o.shares, outcomes: o.outcomes });
    } finally {
      if (running === control) { running = null; $('cancel').hidden = true; }
    }
  });
}
function cancelQuery() { running?.abort(); }
$('cancel').onclick = cancelQuery;

const lineOf = (r) => ({ from: r.query.entry_mm, to: r.query.exit_mm, step: r.query.step_mm, labels: r.sample_labels, colourOf: colourOfName });

function chip(s, confidence) {
  const c = document.createElement('span');
  c.className = 'chip soi-found';
  c.dataset.soi = s;
  c.textContent = s;
  if (confidence !== undefined) {
    const small = document.createElement('small');
    small.className = 'confidence';
    small.textContent = ` ${confidence.toFixed(1)}`;
    c.append(small);
    c.title = `confidence ${confidence.toFixed(2)}: the share of the 10 best KB matches that contain ${s}`;
  }
  c.style.borderColor = colourOfName(s);
  return c;
}

// `results`: each line's answer; `design`: the TF, targets, shares and verdicts for all.
function showResults(results, design) {
  state.results = results;
  state.lines = results.map(lineOf);
  // Bring the slices to the middle of the newest line, so a picked ray is visible too.
  const q = results.at(-1).query;
  const mid = state.volume.physicalToIndex(q.entry_mm.map((v, k) => (v + q.exit_mm[k]) / 2));
  state.cursor = mid.map((v, a) => Math.max(0, Math.min(state.volume.dims[a] - 1, Math.round(v))));
  drawSlices();
  $('hint').open = false;
  const found = document.createElement('div');
  found.id = 'found';
  found.append('Found: ');
  // An SOI's confidence over several lines: its best line's.
  const sois = [], confidence = {};
  for (const r of results)
    for (const s of r.sois) {
      if (!sois.includes(s)) sois.push(s);
      const c = r.soi_confidence?.[s];
      if (c !== undefined) confidence[s] = Math.max(confidence[s] ?? 0, c);
    }
  for (const s of sois) found.append(chip(s, confidence[s]));
  if (results.length > 1)
    results.forEach((r, i) => {
      const p = document.createElement('p');
      p.className = 'line-sois';
      p.dataset.line = String(i + 1);
      p.textContent = `line ${i + 1}: ${r.sois.join(', ') || 'none'}`;
      found.append(p);
    });
  results.forEach((r, i) => {
    if (!r.far_from_kb?.far) return;
    const far = document.createElement('p');
    far.className = 'far';
    far.textContent = results.length > 1 ? `line ${i + 1}: ${r.far_from_kb.message}` : r.far_from_kb.message;
    found.append(far);
  });
  $('found')?.remove();
  $('sois').before(found);
  setTf(design.tf, design.targets, design.shares, design.outcomes);
  const box = $('matches');
  box.replaceChildren();
  results.forEach((r, i) => {
    const part = document.createElement('div');
    part.className = 'line-matches';
    if (results.length > 1) {
      const h = document.createElement('h3');
      h.textContent = `Line ${i + 1}`;
      box.append(h);
    }
    renderMatches(part, r, state.kb);
    box.append(part);
  });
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
    state.lines = [];
    state.results = [];
    for (const s of slices) { s.setVolume(state.volume); s.resetView(); }
    editor.setHistogram(histogram);
    editor.setRange(...kbSpan());
    $('matches').replaceChildren();
    $('found')?.remove();
    drawSlices();
    applyTf(startingTf() || state.tf);
    resetHistory();
  });
  return mine === generation;
}

// The intensities of every KB tent: the TF editor's axis, the same for every query.
function kbSpan() {
  const t = state.kb.kb_tents;
  return t.length ? [Math.min(...t.map((x) => x.low)), Math.max(...t.map((x) => x.high))] : [-1024, 3071];
}

// A session: the volume, the query's lines, the TF with its targets and shares, and the
// views (3D camera, crosshair, window, slice zoom and pan), as one JSON file. Matches are
// not kept: query again to see them.
const SESSION_FORMAT = 'cbrtf-session';
function sessionJson() {
  return {
    format: SESSION_FORMAT, version: 1, volume: state.volume.id,
    lines: state.lines.map(({ from, to, step, labels }) => ({ from, to, step, labels })),
    sois: [...new Set(state.results.flatMap((r) => r.sois))],
    tf: state.tf, targets: state.targets, shares: state.shares, outcomes: state.outcomes,
    camera: { ...dvr.camera }, cursor: [...state.cursor], window: { ...state.window },
    slices: slices.map((s) => ({ zoom: s.zoom, pan: [...s.pan] })),
  };
}
$('session-save').onclick = () => {
  if (!state.volume) return;
  download(new Blob([JSON.stringify(sessionJson(), null, 1)], { type: 'application/json' }), 'cbrtf-session.json');
};

function checkSession(j) {
  const fail = (why) => { throw new Error(`not a cbrtf session: ${why}`); };
  if (j?.format !== SESSION_FORMAT) fail('no "format": "cbrtf-session"');
  if (j.version !== 1) fail(`version ${j.version} (this page reads version 1)`);
  if (typeof j.volume !== 'string') fail('no volume');
  if (!j.tf?.components?.length) fail('no TF');
  if (!Array.isArray(j.lines) || !j.lines.every((l) => l.from?.length === 3 && l.to?.length === 3 && Array.isArray(l.labels))) fail('malformed lines');
  if (!(j.camera && ['azimuth', 'elevation', 'zoom'].every((k) => Number.isFinite(j.camera[k])))) fail('malformed camera');
}

$('session-load').onchange = (e) => {
  const file = e.target.files[0];
  e.target.value = '';
  if (!file) return;
  withProgress('Loading session…', async () => {
    let j;
    try { j = JSON.parse(await file.text()); } catch (err) { throw new Error(`${file.name} is not JSON (${err.message})`); }
    checkSession(j);
    const select = $('volume');
    if (![...select.options].some((o) => o.value === j.volume)) throw new Error(`this server has no volume '${j.volume}'`);
    if (state.volume?.id !== j.volume) {
      select.value = j.volume;
      if (!(await loadVolume(j.volume))) return;
    }
    state.results = [];
    state.lines = j.lines.map((l) => ({ ...l, colourOf: colourOfName }));
    if (j.cursor?.length === 3) state.cursor = j.cursor.map((v, a) => Math.max(0, Math.min(state.volume.dims[a] - 1, Number(v) || 0)));
    if (j.window) setWindow(j.window.level, j.window.width);
    (j.slices || []).forEach((v, i) => {
      if (!slices[i] || !(v.zoom >= 1)) return;
      Object.assign(slices[i], { zoom: v.zoom, pan: v.pan });
      slices[i].resize();
    });
    Object.assign(dvr.camera, { azimuth: j.camera.azimuth, elevation: j.camera.elevation, zoom: j.camera.zoom });
    $('matches').replaceChildren();
    $('found')?.remove();
    if (j.sois?.length) {
      const found = document.createElement('div');
      found.id = 'found';
      found.append('Found (saved session): ');
      for (const s of j.sois) found.append(chip(s));
      $('sois').before(found);
    }
    drawSlices();
    setTf(j.tf, j.targets, j.shares, j.outcomes);
  });
};

// Keys for the whole page (the focused slice view takes the arrows, Page Up/Down, Home
// and End itself).
function toggleKeys(show = $('keys').hidden) { $('keys').hidden = !show; if (show) $('keys-close').focus(); }
$('keys-open').onclick = () => toggleKeys(true);
$('keys-close').onclick = () => toggleKeys(false);
$('keys').onclick = (e) => { if (e.target === $('keys')) toggleKeys(false); };
document.addEventListener('keydown', (e) => {
  if (e.key === 'Escape') {
    if (!$('keys').hidden) toggleKeys(false);
    else cancelQuery();
    return;
  }
  if (e.target.closest?.('input, select, textarea')) return;
  const ctrl = e.ctrlKey || e.metaKey;
  if (ctrl && e.key.toLowerCase() === 'z') {
    e.preventDefault();
    if (e.shiftKey) redo(); else undo();
  } else if (ctrl && e.key.toLowerCase() === 'y') {
    e.preventDefault();
    redo();
  } else if (e.key === '?') {
    toggleKeys();
  } else if (e.key === 'r' && !ctrl && !e.altKey) {
    resetViews();
  }
});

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

window.cbrtf = { state, slices, dvr, editor, gradientPanel, history };  // for the end-to-end test and benchmarks
main();
