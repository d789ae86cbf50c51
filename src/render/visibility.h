// The visibility pass of METHOD.md ("Visibility-based optimisation"): along every pixel's
// viewing ray, sampled exactly as the ray caster samples it (ray_march.h), front-to-back
// compositing gives each sample p its visibility F(p) = 1 - A(p - dp); TF component m
// collects V_m = sum over samples in m of O(p) F(p), with O the step-corrected LUT opacity
// and m the LUT's component of the sample's bin (in its gradient row, for a 2D LUT). Shading
// plays no part.
//
// The optimiser changes only tent apex opacities, so the work splits in two: compileView
// samples the volume once and keeps, per ray, the LUT bins of the samples inside some TF
// component's range (the others have zero opacity under every such LUT, so dropping them
// is exact); evaluate re-composites those streams for a new LUT of the same grid.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "render/camera.h"
#include "render/ray_march.h"
#include "tf/transfer_lut.h"
#include "volume/volume.h"

namespace cbr {

struct VisibilityOptions {
    double stepMm = 0;               // as RenderOptions: 0 is half the smallest voxel spacing
    double earlyTermination = 0.99;  // as RenderOptions: a ray ends once A reaches this (0..1]
    bool emptySpaceSkipping = true;  // exact either way; only speed changes
    unsigned threads = 0;            // 0: the hardware's count
    bool jitter = true;              // as RenderOptions: per-pixel start offsets (pixelJitter)
};

struct VisibilityResult {
    std::vector<double> visibility;  // V_m, indexed by TF component (the LUT's component values)
    std::vector<double> shares;      // V_m / sum over components; all 0 when nothing is visible
};

// Per pixel ray, the kept samples' LUT bins, front to back, plus the LUT grid they index.
struct CompiledView {
    float huMin = 0, huMax = 0;
    std::size_t bins = 0, gradientRows = 1;
    double stepMm = 0;
    double earlyTermination = 0.99;
    int width = 0, height = 0;
    std::vector<std::uint8_t> kept;         // per LUT bin: inside some component range when compiled
    std::vector<std::uint32_t> tileRays;    // rays of tile t (a unit of work): tileRays[t] .. tileRays[t+1]-1
    std::vector<std::uint64_t> raySamples;  // samples of ray r: raySamples[r] .. raySamples[r+1]-1
    std::vector<std::uint16_t> samples;     // LUT bins; rays without kept samples are left out
};

// `rangeLut` needs a component table; only which bins belong to some component matters. A 2D
// LUT (gradient rows) takes each sample's row from `levels`, the volume's NormalMap::level
// (the first form builds them).
CompiledView compileView(const CtVolume& ct, const TransferLut& rangeLut, const Camera& camera,
                         const VisibilityOptions& options = {});
CompiledView compileView(const CtVolume& ct, const BrickMap& bricks, const TransferLut& rangeLut, const Camera& camera,
                         const VisibilityOptions& options = {}, const std::uint8_t* levels = nullptr);

// Throws Error unless `lut` has the compiled grid (huMin, huMax, size), a component table,
// and zero opacity on every bin the view dropped (otherwise the result would not be exact).
VisibilityResult evaluate(const CompiledView& view, const TransferLut& lut, unsigned threads = 0);

// The one-shot pass: the same numbers as evaluate(compileView(ct, lut, camera, o), lut).
VisibilityResult visibility(const CtVolume& ct, const TransferLut& lut, const Camera& camera,
                            const VisibilityOptions& options = {});

}  // namespace cbr
