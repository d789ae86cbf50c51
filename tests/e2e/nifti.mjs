// Just enough NIfTI-1 reading for the e2e test's ground truth: a (gzipped) image's
// dimensions and voxels, in file order (x fastest), and a voxel's position in LPS mm from
// the sform (the files the test reads have one; NIfTI's world is RAS, ITK's LPS).
import { readFileSync } from 'node:fs';
import { gunzipSync } from 'node:zlib';

const TYPES = { 2: Uint8Array, 4: Int16Array, 8: Int32Array, 16: Float32Array, 256: Int8Array, 512: Uint16Array };

export function readNifti(path) {
  let bytes = readFileSync(path);
  if (path.endsWith('.gz')) bytes = gunzipSync(bytes);
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  if (view.getInt32(0, true) !== 348) throw new Error(`${path}: not a little-endian NIfTI-1 file`);
  const dims = [1, 2, 3].map((i) => view.getInt16(40 + 2 * i, true));
  const type = TYPES[view.getInt16(70, true)];
  if (!type) throw new Error(`${path}: unsupported NIfTI datatype ${view.getInt16(70, true)}`);
  const offset = view.getFloat32(108, true);
  const count = dims[0] * dims[1] * dims[2];
  const data = new type(bytes.buffer.slice(bytes.byteOffset + offset, bytes.byteOffset + offset + count * type.BYTES_PER_ELEMENT));
  const srow = [280, 296, 312].map((o) => [0, 1, 2, 3].map((c) => view.getFloat32(o + 4 * c, true)));
  const ras = (idx) => srow.map((r) => r[0] * idx[0] + r[1] * idx[1] + r[2] * idx[2] + r[3]);
  return {
    dims, data, at: (i, j, k) => data[i + dims[0] * (j + dims[1] * k)],
    sformCode: view.getInt16(254, true),
    lps: (idx) => { const [x, y, z] = ras(idx); return [-x, -y, z]; },
  };
}
