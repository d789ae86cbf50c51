// The renderer's view of a transfer function: an RGBA table sampled evenly over an
// intensity range (HU), with the TF component (SOI tent) that owns each entry. The TF
// model (src/tf) produces it; the ray caster, the visibility pass and the optimiser
// consume it, so they all see exactly the same function.
// Opacity is per `referenceStepMm` of ray length; samplers correct it for their own step:
// a' = 1 - (1 - a)^(step / referenceStepMm).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace cbr {

struct TransferLut {
    float huMin = -1024, huMax = 3071;  // rgba[0] is at huMin, rgba.back() at huMax
    float referenceStepMm = 1.0f;
    std::vector<std::array<float, 4>> rgba;  // r, g, b, a, all in [0,1]; at least 2 entries
    // Per entry: index of the TF component whose tent holds that intensity (ties: the one
    // with the larger opacity there), or -1 outside every tent. Empty when not needed.
    std::vector<std::int16_t> component;

    float binWidth() const { return (huMax - huMin) / float(rgba.size() - 1); }
    // The nearest entry to `hu`, clamped to the table.
    std::size_t bin(float hu) const {
        const float t = (hu - huMin) / binWidth() + 0.5f;
        if (!(t > 0)) return 0;
        const auto i = static_cast<std::size_t>(t);
        return i < rgba.size() ? i : rgba.size() - 1;
    }
    // Linear interpolation between entries; clamped outside [huMin, huMax].
    std::array<float, 4> at(float hu) const {
        const float t = (hu - huMin) / binWidth();
        if (!(t > 0)) return rgba.front();
        if (t >= float(rgba.size() - 1)) return rgba.back();
        const auto i = static_cast<std::size_t>(t);
        const float f = t - float(i);
        const auto& a = rgba[i];
        const auto& b = rgba[i + 1];
        return {a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2]),
                a[3] + f * (b[3] - a[3])};
    }
};

}  // namespace cbr
