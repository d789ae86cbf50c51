// The plain data of the method's rays: profiles sampled along a segment, the co-planar
// slice images, and a KB ray record. Everything is in physical mm; voxel coordinates are
// kept alongside for display and for the KB's entry/exit columns.
#pragma once

#include <cstdint>
#include <vector>

#include "core/vec3.h"

namespace cbr {

struct RayParams {
    int raysPerAxis = 64;
    double stepMm = 1.0;  // profile sampling step
    int minRun = 3;       // consecutive samples for a ray to contain an SOI
};

struct RayProfile {
    Vec3 entryMm, exitMm;        // first and last sample, physical
    Vec3 entryVoxel, exitVoxel;  // the same as continuous voxel indices
    double stepMm = 1.0;
    std::vector<float> intensity;       // HU, trilinear
    std::vector<std::uint8_t> labels;   // nearest voxel; empty when the volume is unlabelled
};

// A plane through the volume as an image: columns along `u`, rows along `v`.
struct SliceImage {
    int width = 0, height = 0;
    Vec3 origin;  // centre of pixel (0, 0), physical
    Vec3 u, v;    // unit directions of columns and rows
    double uSpacing = 1, vSpacing = 1;
    int normalAxis = -1;  // the volume axis this plane is (closest to) perpendicular to
    int sliceIndex = -1;  // for axis-aligned slices cut from the voxels; -1 if resampled
    std::vector<float> pixels;  // HU, row-major; outside the volume: kOutsideHu

    Vec3 normal() const { return cross(u, v); }
    Vec3 pixelToPhysical(double col, double row) const { return origin + (col * uSpacing) * u + (row * vSpacing) * v; }
};

inline constexpr float kOutsideHu = -1024.0f;

// A KB ray: cast along volume axis `axis` through voxel (`gridU`, `gridV`) of the face
// perpendicular to it, trimmed to the body; its images are the two axis slices holding it.
struct RayRecord {
    int axis = 0;
    int gridU = 0, gridV = 0;  // voxel indices on the two other axes, in increasing axis order
    RayProfile profile;
    std::vector<std::uint8_t> sois;  // label values with a run of at least minRun samples
    int imageA = -1, imageB = -1;    // indices into VolumeRays::images; A's normal axis < B's
};

struct VolumeRays {
    std::vector<SliceImage> images;  // deduplicated axis slices
    std::vector<RayRecord> rays;
};

}  // namespace cbr
