// KB ray extraction (METHOD.md, paper section 3.2): per volume axis, rays cast parallel
// to it from a uniform grid over the body's bounding box on the perpendicular face.
//
// Grid rule: an n x n grid of voxel positions spread evenly over the bounding box of the
// body's projection on the face, with n the smallest value >= 8 that gives at least
// `raysPerAxis` non-empty rays; from those, `raysPerAxis` are taken evenly in grid order.
// A ray is non-empty when it holds a run of `minRun` non-background samples; it is stored
// trimmed to the body (first to last such run).
#pragma once

#include "rays/ray_types.h"
#include "volume/soi.h"
#include "volume/volume.h"

namespace cbr {

VolumeRays extractRays(const CtVolume& ct, const LabelVolume& labels, const SoiVocabulary& vocab,
                       const RayParams& params);

}  // namespace cbr
