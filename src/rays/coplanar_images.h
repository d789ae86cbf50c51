// The images co-planar to a ray: axis-aligned slices cut from the voxels (KB rays), or
// planes of any orientation resampled trilinearly (query rays). Volumes are stored in the
// patient frame (volume/patient_frame.h), so axes 0, 1, 2 are L, P, S, and both kinds use
// the orientation radiologists view, so query and KB images compare like with like:
// axial (normal S) seen from the feet: columns towards L, rows towards P;
// coronal (normal P) seen from the front: columns towards L, rows towards I;
// sagittal (normal L) seen from the patient's left: columns towards P, rows towards I.
#pragma once

#include "rays/ray_types.h"
#include "volume/volume.h"

namespace cbr {

// The canonical in-plane orientation for `normalAxis`: columns run along volume axis `u`,
// rows along volume axis `v` in direction `vSign` (-1: rows run down from superior).
struct InPlaneAxes {
    int u = 0, v = 1;
    double vSign = 1;
};
InPlaneAxes canonicalInPlaneAxes(int normalAxis);

SliceImage axisSlice(const CtVolume& ct, int normalAxis, int sliceIndex);

// The plane through `point` with unit `normal`, covering the plane's intersection with the
// volume; in-plane axes are the canonical ones of `normalAxis` (default: the volume axis
// nearest the normal), projected onto the plane.
SliceImage resamplePlane(const CtVolume& ct, Vec3 point, Vec3 normal, int normalAxis = -1);

}  // namespace cbr
