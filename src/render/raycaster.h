// The CPU direct volume renderer: one ray per pixel through a float HU volume, trilinear
// samples at a fixed mm step, nearest-bin lookup in the shared TransferLut with the LUT's
// opacity correction, front-to-back compositing, early ray termination, empty-space
// skipping over min/max bricks and optional gradient Phong shading (normals of the nearest
// voxel from a NormalMap, blended across voxels coarse on screen, or interpolated per
// sample). Multi-threaded over image tiles.
// Sampling itself is ray_march.h's, shared with the visibility pass.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "render/camera.h"
#include "render/normal_map.h"
#include "render/png_image.h"
#include "render/ray_march.h"
#include "tf/transfer_lut.h"
#include "volume/volume.h"

namespace cbr {

// Phong terms of the headlight shading, as a volume property (3D Slicer's, VTK's) states
// them: lit colour = (ambient + diffuse |cos|) colour + specular |cos|^specularPower, with
// cos between the gradient and the viewing ray (two-sided: CT gradients point either way
// across a boundary).
struct Material {
    double ambient = 0.25, diffuse = 0.75, specular = 0.35;  // each finite and >= 0
    double specularPower = 20;                                // finite and >= 1
};

struct RenderOptions {
    double stepMm = 0;               // 0: half the smallest voxel spacing
    bool shading = true;             // Phong with a headlight, normals from the nearest voxel's NormalMap
    // Shade with the gradient interpolated at each sample (the voxels' central differences
    // blended with its trilinear weights) instead: smooth across coarse voxels, about twice
    // the cost of an unshaded frame where the normal map's shading adds 0.3-0.4 of it.
    bool smoothNormals = false;
    // With the normal map's normals, a voxel's normal holds over the whole voxel, so where a
    // voxel spans a few pixels its shading steps from voxel to voxel in terraces; along each
    // axis whose voxels span more than this many pixels, a sample blends the shading of the
    // voxels either side instead, weighted by its trilinear weights times their gradient
    // magnitudes (a 3 mm series at 512^2 blends along every axis). Infinity: always the
    // nearest voxel's.
    double coarseVoxelPixels = 1.5;
    Material material;
    double earlyTermination = 0.99;  // stop a ray once its accumulated opacity reaches this (0..1]
    bool emptySpaceSkipping = true;
    bool jitter = true;              // per-pixel ray start offsets against wood-grain banding (pixelJitter)
    unsigned threads = 0;            // 0: the hardware's count
    std::array<std::uint8_t, 3> background{0, 0, 0};
};

// Throws Error for an unusable LUT, options out of range (naming the option, e.g.
// "material.specularPower"), or a camera whose image size is not a sane one (see makeCamera).
RgbImage renderDvr(const CtVolume& ct, const TransferLut& lut, const Camera& camera, const RenderOptions& options);

// What a frame needs of a volume beyond its voxels, for interactive use where only the LUT
// or the camera change between frames: built once per volume.
// Which bricks a LUT leaves empty (their distances and sub-brick masks, SkipMap's data):
// a function of the LUT's clear bins alone.
struct SkipMaps {
    std::vector<std::uint8_t> distance, subOccupied;
};

// The skip maps of the last LUT rendered, kept for the next frame when only the camera
// moved (in one frame they cost about 4% of a frame's time, on one core).
class SkipMapMemo {
public:
    // The maps for these LUT bins' activity (one flag per bin, with the LUT's range and
    // rows), computed by `make` unless the last call had the same.
    template <class Make>
    std::shared_ptr<const SkipMaps> get(const TransferLut& lut, const std::vector<std::uint8_t>& active, Make&& make) {
        std::lock_guard lock(mutex_);
        if (!last_ || active != active_ || lut.huMin != huMin_ || lut.huMax != huMax_ || lut.gradientRows != rows_) {
            last_ = std::make_shared<const SkipMaps>(make());
            active_ = active;
            huMin_ = lut.huMin;
            huMax_ = lut.huMax;
            rows_ = lut.gradientRows;
        }
        return last_;
    }

private:
    std::mutex mutex_;
    std::shared_ptr<const SkipMaps> last_;
    std::vector<std::uint8_t> active_;
    float huMin_ = 0, huMax_ = 0;
    std::size_t rows_ = 0;
};

struct RenderCache {
    BrickMap bricks;
    NormalMap normals;
    std::unique_ptr<SkipMapMemo> skips = std::make_unique<SkipMapMemo>();  // a pointer: the cache stays movable
};
RenderCache buildRenderCache(const CtVolume& ct, unsigned threads = 0);

// The same image from a cache built for this volume; throws Error for one built for another.
RgbImage renderDvr(const CtVolume& ct, const RenderCache& cache, const TransferLut& lut, const Camera& camera,
                   const RenderOptions& options);

}  // namespace cbr
