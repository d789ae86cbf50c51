// Histogram-based per-label statistics (one pass, bounded memory).
#include "volume/intensity_stats.h"

#include <algorithm>
#include <cmath>

namespace cbr {

void HuHistogram::add(double hu) {
    ++bins[std::clamp(int(std::lround(hu)), kLo, kHi) - kLo];
    ++total;
}

void HuHistogram::merge(const HuHistogram& o) {
    for (std::size_t b = 0; b < bins.size(); ++b) bins[b] += o.bins[b];
    total += o.total;
}

double HuHistogram::percentile(double q) const {
    if (!total) return 0;
    const double target = q * double(total - 1);
    std::uint64_t seen = 0;
    for (std::size_t b = 0; b < bins.size(); ++b) {
        seen += bins[b];
        if (double(seen) > target) return double(int(b) + kLo);
    }
    return kHi;
}

std::vector<HuHistogram> huHistogramsByLabel(const CtVolume& ct, const LabelVolume& labels) {
    std::uint8_t top = 0;
    for (auto l : labels.voxels) top = std::max(top, l);
    std::vector<HuHistogram> out(std::size_t(top) + 1);
    for (std::size_t i = 0; i < ct.voxels.size(); ++i) out[labels.voxels[i]].add(ct.voxels[i]);
    return out;
}

std::vector<LabelIntensityStats> intensityStatsByLabel(const CtVolume& ct, const LabelVolume& labels) {
    constexpr int kLo = -4096, kHi = 8191;  // histogram range in HU; outliers clamp to the ends
    constexpr int kBins = kHi - kLo + 1;
    struct Acc {
        std::uint64_t n = 0;
        double sum = 0, sum2 = 0, min = INFINITY, max = -INFINITY;
        std::vector<std::uint32_t> hist;
    };
    std::vector<Acc> acc(256);
    for (std::size_t i = 0; i < ct.voxels.size(); ++i) {
        Acc& a = acc[labels.voxels[i]];
        const double x = ct.voxels[i];
        if (a.hist.empty()) a.hist.assign(kBins, 0);
        ++a.n;
        a.sum += x;
        a.sum2 += x * x;
        a.min = std::min(a.min, x);
        a.max = std::max(a.max, x);
        ++a.hist[std::clamp(int(std::lround(x)), kLo, kHi) - kLo];
    }
    std::vector<LabelIntensityStats> out;
    for (int l = 0; l < 256; ++l) {
        const Acc& a = acc[l];
        if (!a.n) continue;
        LabelIntensityStats s;
        s.label = std::uint8_t(l);
        s.voxels = a.n;
        s.mean = a.sum / a.n;
        s.stddev = std::sqrt(std::max(0.0, a.sum2 / a.n - s.mean * s.mean));
        s.min = a.min;
        s.max = a.max;
        auto percentile = [&](double q) {
            const double target = q * (a.n - 1);
            std::uint64_t seen = 0;
            for (int b = 0; b < kBins; ++b) {
                seen += a.hist[b];
                if (double(seen) > target) return double(b + kLo);
            }
            return double(kHi);
        };
        s.p02 = percentile(0.02);
        s.p50 = percentile(0.50);
        s.p98 = percentile(0.98);
        out.push_back(s);
    }
    return out;
}

}  // namespace cbr
