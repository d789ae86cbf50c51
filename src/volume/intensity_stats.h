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

// A 1 HU histogram over -1024..3071 HU (values outside clamp to the ends), to pool voxels of
// many volumes and read percentiles off the pool.
struct HuHistogram {
    static constexpr int kLo = -1024, kHi = 3071;
    std::vector<std::uint64_t> bins = std::vector<std::uint64_t>(kHi - kLo + 1, 0);
    std::uint64_t total = 0;
    void add(double hu);
    void merge(const HuHistogram& o);
    double percentile(double q) const;  // q in [0, 1]; 0 when empty
};

// One histogram per label value (index = label); labels absent are empty.
std::vector<HuHistogram> huHistogramsByLabel(const CtVolume& ct, const LabelVolume& labels);

// One entry per label value present, in increasing label order.
std::vector<LabelIntensityStats> intensityStatsByLabel(const CtVolume& ct, const LabelVolume& labels);

}  // namespace cbr
