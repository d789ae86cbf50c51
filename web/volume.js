// Volume geometry on the page, as the server defines it: index -> physical mm through
// origin, spacing and the row-major direction matrix (column a: the direction of index
// axis a), and the radiological display frames of the three slice views (as cbrtf's
// mpr.cpp lays them out: axial with the patient's right on the left and anterior up,
// coronal and sagittal with superior up).
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];

export class Volume {
  constructor(info, voxels) {
    this.id = info.id;
    this.dims = info.dims;
    this.spacing = info.spacing;
    this.origin = info.origin;
    this.direction = info.direction;
    this.defaultView = info.default_view;  // {azimuth, elevation} the 3D view starts from
    this.voxels = voxels;
  }

  axisDirection(a) {
    const d = this.direction;
    return [d[a], d[3 + a], d[6 + a]];
  }

  indexToPhysical(idx) {
    const p = [...this.origin];
    for (let a = 0; a < 3; ++a) {
      const dir = this.axisDirection(a);
      for (let w = 0; w < 3; ++w) p[w] += dir[w] * idx[a] * this.spacing[a];
    }
    return p;
  }

  physicalToIndex(p) {
    const rel = [p[0] - this.origin[0], p[1] - this.origin[1], p[2] - this.origin[2]];
    // The direction matrix is orthonormal, so its transpose inverts it.
    return [0, 1, 2].map((a) => dot(this.axisDirection(a), rel) / this.spacing[a]);
  }

  nearestWorldAxis(a) {
    const d = this.axisDirection(a).map(Math.abs);
    return d[0] >= d[1] && d[0] >= d[2] ? 0 : d[1] >= d[2] ? 1 : 2;
  }

  // The volume axis shown as slices of a view (world axis 2 axial, 1 coronal, 0 sagittal)
  // and how its plane maps to the screen: axes along screen x and y, and their flips.
  frame(worldAxis) {
    let normal = 0;
    for (let a = 0; a < 3; ++a) if (this.nearestWorldAxis(a) === worldAxis) normal = a;
    const right = worldAxis === 0 ? [0, 1, 0] : [1, 0, 0];
    const down = worldAxis === 2 ? [0, 1, 0] : [0, 0, -1];
    const a0 = normal === 0 ? 1 : 0, a1 = normal === 2 ? 1 : 2;
    const swap = Math.abs(dot(this.axisDirection(a1), right)) > Math.abs(dot(this.axisDirection(a0), right));
    const ax = swap ? a1 : a0, ay = swap ? a0 : a1;
    return {
      normal, ax, ay,
      flipX: dot(this.axisDirection(ax), right) < 0,
      flipY: dot(this.axisDirection(ay), down) < 0,
    };
  }

  at(i, j, k) {
    return this.voxels[i + this.dims[0] * (j + this.dims[1] * k)];
  }
}
