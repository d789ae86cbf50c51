// The CPU direct volume renderer: one ray per pixel through a float HU volume, trilinear
// samples at a fixed mm step, nearest-bin lookup in the shared TransferLut with the LUT's
// opacity correction, front-to-back compositing, early ray termination, empty-space
// skipping over min/max bricks and optional gradient Phong shading. Multi-threaded over
// image tiles. Sampling itself is ray_march.h's, shared with the visibility pass.
#pragma once

#include <array>
#include <cstdint>

#include "render/camera.h"
#include "render/png_image.h"
#include "render/ray_march.h"
#include "tf/transfer_lut.h"
#include "volume/volume.h"

namespace cbr {

struct RenderOptions {
    double stepMm = 0;               // 0: half the smallest voxel spacing
    bool shading = true;             // gradient (central differences) Phong with a headlight
    double earlyTermination = 0.99;  // stop a ray once its accumulated opacity reaches this (0..1]
    bool emptySpaceSkipping = true;
    unsigned threads = 0;            // 0: the hardware's count
    std::array<std::uint8_t, 3> background{0, 0, 0};
};

// Throws Error for an unusable LUT, options out of range, or a camera whose image size is
// not a sane one (see makeCamera).
RgbImage renderDvr(const CtVolume& ct, const TransferLut& lut, const Camera& camera, const RenderOptions& options);

// The same image with a brick map built once for this volume (buildBrickMap), for
// interactive use where only the LUT or the camera change between frames.
RgbImage renderDvr(const CtVolume& ct, const BrickMap& bricks, const TransferLut& lut, const Camera& camera,
                   const RenderOptions& options);

}  // namespace cbr
