// Per-label intensity statistics of a labelled volume: what the TF generator falls back
// to when a query has too few samples of an SOI. Percentiles use 1 HU bins.
#pragma once

#include <cstdint>
#include <vector>

#include "volume/volume.h"

namespace cbr {

struct LabelIntensityStats {
    std::uint8_t label = 0;
    std::uint64_t voxels = 0;
    double mean = 0, stddev = 0, min = 0, max = 0;
    double p02 = 0, p50 = 0, p98 = 0;
};

// One entry per label value present, in increasing label order.
std::vector<LabelIntensityStats> intensityStatsByLabel(const CtVolume& ct, const LabelVolume& labels);

}  // namespace cbr
