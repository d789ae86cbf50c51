// Per-voxel surface normals for shading, precomputed once per volume in 16 bits each: the
// direction of the voxel's central-difference gradient in physical space, up to sign (the
// headlight shading is two-sided), on an octahedral map of the hemisphere quantised to
// 255 x 255 cells (0.54 degrees off at worst, measured over 50000 directions). A frame then shades a sample with one
// load and one lookup in a table of every code's shading (as VTK's fixed-point ray caster
// does), where interpolating a gradient per sample costs as much as the rest of the sample.
// The same pass keeps each voxel's gradient magnitude as a gradientLevel() byte, the
// gradient axis of 2D transfer functions (transfer_lut.h).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "core/large_array.h"
#include "core/vec3.h"
#include "volume/volume.h"

namespace cbr {

struct NormalMap {
    std::array<int, 3> dims{0, 0, 0};  // voxels of the volume it was built for
    // Per voxel, x fastest. Not a std::vector: zero-filling a hundred megabytes on one
    // thread before the workers write every code cost as much as computing them.
    LargeArray<std::uint16_t> code;
    LargeArray<std::uint8_t> level;  // per voxel, gradientLevel() of its gradient's magnitude
};

// Codes are 0 .. kNormalCodes - 1; kFlatNormal marks a voxel without a gradient.
constexpr int kNormalLevels = 255;
constexpr int kNormalCodes = kNormalLevels * kNormalLevels;
constexpr std::uint16_t kFlatNormal = 0xFFFF;

// The code of direction n in the volume's axis frame (n and -n share it); kFlatNormal for a
// vector shorter than `flat`.
std::uint16_t encodeNormal(Vec3 n, double flat = 1e-3);
// The unit direction of a code (z >= 0); (0, 0, 0) for kFlatNormal.
Vec3 decodeNormal(std::uint16_t code);

// Central differences (one-sided on the volume's faces) over the spacing, per voxel; a
// gradient under 1e-3 HU/mm is flat (level 0). Levels are computed in float, so one may
// differ by one from gradientLevel() of the same vector in double where it rounds at a
// half. `threads` 0 means the hardware's count.
NormalMap buildNormalMap(const CtVolume& ct, unsigned threads = 0);

// The gradient magnitude (HU/mm) that buildNormalMap's level stands for at voxel `v` (in
// the volume), in double.
double voxelGradient(const CtVolume& ct, std::array<int, 3> v);
// voxelGradient of the voxel nearest each of `samples` points evenly spaced from index-space
// point `from` to `to` (a ray profile's samples), so a line's samples are classified by
// gradient as the renderer classifies them.
std::vector<double> gradientsAlong(const CtVolume& ct, Vec3 from, Vec3 to, std::size_t samples);

}  // namespace cbr
