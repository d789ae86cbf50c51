// The HTTP API of `cbrtf serve`: every call resolves to data or rejects with an Error whose
// message is the server's one-line reason (or what went wrong on the way).
async function failure(res) {
  let reason = `HTTP ${res.status}`;
  try {
    const j = await res.json();
    if (j.error) reason = j.error;
  } catch (_) { /* not JSON: keep the status */ }
  return new Error(reason);
}

async function call(path, options = {}) {
  let res;
  try {
    res = await fetch(path, options);
  } catch (e) {
    if (e.name === 'AbortError') throw e;  // the caller cancelled: not a failure to report
    throw new Error(`cannot reach the cbrtf server (${e.message})`);
  }
  if (!res.ok) throw await failure(res);
  return res;
}

const post = (path, body, signal) =>
  call(path, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(body), signal });

const volumePath = (id) => `/api/volumes/${id.split('/').map(encodeURIComponent).join('/')}`;

export const api = {
  kb: async () => (await call('/api/kb')).json(),
  volumes: async () => (await call('/api/volumes')).json(),
  volume: async (id) => (await call(volumePath(id))).json(),
  histogram: async (id) => (await call(`${volumePath(id)}/histogram`)).json(),
  voxels: async (id) => new Int16Array(await (await call(`${volumePath(id)}/voxels`)).arrayBuffer()),
  // `signal`: an AbortSignal that stops waiting for the answer (the server finishes anyway).
  query: async (body, signal) => (await post('/api/query', body, signal)).json(),
  pick: async (body, signal) => (await post('/api/pick', body, signal)).json(),
  optimise: async (body, signal) => (await post('/api/optimise', body, signal)).json(),
  importTf: async (body) => (await post('/api/import', body)).json(),
  render: async (body) => (await post('/api/render', body)).blob(),
  exportTf: async (body) => {
    const res = await post('/api/export', body);
    const disposition = res.headers.get('Content-Disposition') || '';
    const name = /filename="([^"]+)"/.exec(disposition);
    return { blob: await res.blob(), file: name ? name[1] : 'tf', warning: res.headers.get('X-Cbrtf-Warning') };
  },
};
