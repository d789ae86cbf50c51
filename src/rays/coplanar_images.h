// The images co-planar to a ray: axis-aligned slices cut from the voxels (KB rays), or
// planes of any orientation resampled trilinearly (query rays). Both use one in-plane
// orientation per normal axis, so query and KB images compare like with like:
// normal x -> columns y, rows z; normal y -> columns x, rows z; normal z -> columns x, rows y.
#pragma once

#include "rays/ray_types.h"
#include "volume/volume.h"

namespace cbr {

// The two in-plane volume axes of the canonical orientation for `normalAxis`.
void canonicalInPlaneAxes(int normalAxis, int& uAxis, int& vAxis);

SliceImage axisSlice(const CtVolume& ct, int normalAxis, int sliceIndex);

// The plane through `point` with unit `normal`, covering the plane's intersection with the
// volume; in-plane axes are the canonical ones of `normalAxis` (default: the volume axis
// nearest the normal), projected onto the plane.
SliceImage resamplePlane(const CtVolume& ct, Vec3 point, Vec3 normal, int normalAxis = -1);

}  // namespace cbr
