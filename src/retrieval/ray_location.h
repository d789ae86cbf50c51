// Where a ray runs through the body (beyond the paper): its midpoint in coordinates
// normalised to the body's bounding box, so "just left of the spine" means the same in a
// small and a large patient. Retrieval's fused re-ranking uses it as a weak prior; the
// superior-inferior axis (volume axis 2) is never compared, because scan ranges differ.
#pragma once

#include <array>
#include <vector>

#include "rays/ray_types.h"
#include "volume/volume.h"

namespace cbr {

struct BodyBox {
    Vec3 lo, hi;  // continuous voxel indices
};

using RayLocation = std::array<float, 3>;  // per volume axis, 0..1 across the body box

// The box spanned by rays trimmed to the body (a KB volume's rays cover it on every axis).
BodyBox bodyBoxOfRays(const std::vector<const RayProfile*>& rays);
// The box of voxels above `thresholdHu` (for a query volume, which has no labels): air is
// below, body tissue above, as in the label maps' background/other split.
BodyBox bodyBoxOfVolume(const CtVolume& ct, float thresholdHu = -500);

RayLocation locateRay(const BodyBox& box, Vec3 entryVoxel, Vec3 exitVoxel);

// Euclidean distance over the axes that are neither `axis` (the ray's own) nor axis 2.
double locationDistance(const RayLocation& a, const RayLocation& b, int axis);

}  // namespace cbr
