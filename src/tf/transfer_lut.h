// The renderer's view of a transfer function: an RGBA table sampled evenly over an
// intensity range (HU), with the TF component (SOI tent) that owns each entry; for a 2D TF
// one such row per band of gradient magnitude. The TF model (src/tf) produces it; the ray
// caster, the visibility pass and the optimiser consume it, so they all see exactly the
// same function.
// Opacity is per `referenceStepMm` of ray length; samplers correct it for their own step:
// a' = 1 - (1 - a)^(step / referenceStepMm).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace cbr {

// Gradient magnitudes (HU/mm) as the renderer holds them per voxel: one byte on a square-root
// scale, level l standing for kGradientAtTopLevel (l / 255)^2, so that the small gradients
// inside organs (a few HU/mm of noise) are told apart as finely as an organ's border (tens
// to hundreds) is from a bone's (hundreds to thousands, all at the top level).
inline constexpr int kGradientLevels = 256;
inline constexpr double kGradientAtTopLevel = 1000;
inline std::uint8_t gradientLevel(double huPerMm) {
    if (!(huPerMm > 0)) return 0;  // NaN too: a voxel without a gradient
    return std::uint8_t(std::min(255.0, std::round(255 * std::sqrt(huPerMm / kGradientAtTopLevel))));
}
// The gradient of a (fractional) level; levels -0.5 and 254.5 .. are the edges of 0 and 255.
constexpr double levelGradient(double level) {
    const double l = std::max(0.0, level) / 255;
    return kGradientAtTopLevel * l * l;
}

struct TransferLut {
    float huMin = -1024, huMax = 3071;  // each row's first entry is at huMin, its last at huMax
    float referenceStepMm = 1.0f;
    // r, g, b, a, all in [0,1]: gradientRows rows of huBins() entries (at least 2), row r at
    // r * huBins(). Row r holds the gradient levels l with l * gradientRows / 256 == r.
    std::vector<std::array<float, 4>> rgba;
    // 1 for a 1D TF; else a power of two up to kGradientLevels.
    std::size_t gradientRows = 1;
    // Per entry: index of the TF component whose tent holds that intensity (ties: the one
    // with the larger opacity there), or -1 outside every tent. Empty when not needed.
    std::vector<std::int16_t> component;

    std::size_t huBins() const { return rgba.size() / gradientRows; }
    float binWidth() const { return (huMax - huMin) / float(huBins() - 1); }
    // The first entry of the row of gradient level `level`.
    std::size_t rowStart(std::uint8_t level) const { return level * gradientRows / kGradientLevels * huBins(); }
    // The nearest entry to `hu` within a row (the first), clamped to the row.
    std::size_t bin(float hu) const {
        const float t = (hu - huMin) / binWidth() + 0.5f;
        if (!(t > 0)) return 0;
        const auto i = static_cast<std::size_t>(t);
        return i < huBins() ? i : huBins() - 1;
    }
    // Linear interpolation between the entries of the first row; clamped outside [huMin, huMax].
    std::array<float, 4> at(float hu) const {
        const float t = (hu - huMin) / binWidth();
        if (!(t > 0)) return rgba.front();
        if (t >= float(huBins() - 1)) return rgba[huBins() - 1];
        const auto i = static_cast<std::size_t>(t);
        const float f = t - float(i);
        const auto& a = rgba[i];
        const auto& b = rgba[i + 1];
        return {a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2]),
                a[3] + f * (b[3] - a[3])};
    }
};

}  // namespace cbr
