// Tents from the query's labelled samples, with the KB fallback.
#include "tf/tents.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "core/error.h"

namespace cbr {

namespace {

struct Weighted {
    std::uint64_t voxels = 0;
    double p02 = 0, mean = 0, p98 = 0;  // sums weighted by voxel count
};

const SoiIntensityStats* findStats(const std::vector<SoiIntensityStats>& stats, std::uint8_t label) {
    for (const auto& s : stats)
        if (s.label == label) return &s;
    return nullptr;
}

Tent shapeTent(Tent t, double minHalfWidth) {
    t.mean = std::clamp(t.mean, t.low, t.high);
    t.low = std::min(t.low, t.mean - minHalfWidth);
    t.high = std::max(t.high, t.mean + minHalfWidth);
    return t;
}

}  // namespace

std::vector<SoiIntensityStats> poolIntensityStats(const std::vector<std::vector<LabelIntensityStats>>& perVolume) {
    std::map<std::uint8_t, Weighted> sums;
    for (const auto& volume : perVolume)
        for (const LabelIntensityStats& s : volume) {
            if (s.voxels == 0) continue;
            Weighted& w = sums[s.label];
            const double n = double(s.voxels);
            w.voxels += s.voxels;
            w.p02 += n * s.p02;
            w.mean += n * s.mean;
            w.p98 += n * s.p98;
        }
    std::vector<SoiIntensityStats> out;
    for (const auto& [label, w] : sums) {
        const double n = double(w.voxels);
        out.push_back({label, w.voxels, w.p02 / n, w.mean / n, w.p98 / n});
    }
    return out;
}

std::string tentSourceName(TentSource s) { return s == TentSource::kb ? "kb" : "query"; }

double percentile(std::vector<double> values, double p) {
    if (values.empty()) throw Error("percentile of no values");
    std::sort(values.begin(), values.end());
    const double rank = std::clamp(p, 0.0, 100.0) / 100.0 * double(values.size() - 1);
    const auto i = static_cast<std::size_t>(rank);
    if (i + 1 >= values.size()) return values.back();
    return std::lerp(values[i], values[i + 1], rank - double(i));
}

namespace {

void checkTentInput(std::span<const float> intensities, std::span<const std::uint8_t> labels, const TentOptions& o) {
    if (intensities.size() != labels.size())
        throw Error("the query has " + std::to_string(intensities.size()) + " intensity samples but " +
                    std::to_string(labels.size()) + " labels");
    if (!(o.minHalfWidth > 0)) throw Error("the minimum tent half-width must be positive");
    if (!(o.widenSamples >= 0) || !(o.widenWidth > 0)) throw Error("tent widening needs widenSamples >= 0 and widenWidth > 0");
}

// One label's tent from its query samples, or the KB where they are too few; nothing when
// neither has any.
std::optional<Tent> labelTent(std::span<const float> intensities, std::span<const std::uint8_t> labels,
                              std::uint8_t label, const std::string& name, const std::vector<SoiIntensityStats>& kbStats,
                              const TentOptions& o) {
    Tent t;
    t.label = label;
    t.name = name;
    std::vector<double> samples;
    for (std::size_t i = 0; i < labels.size(); ++i)
        if (labels[i] == label && std::isfinite(intensities[i])) samples.push_back(intensities[i]);
    t.samples = samples.size();
    const SoiIntensityStats* kb = findStats(kbStats, label);
    if (samples.size() < o.minSamples && kb) {
        t.source = TentSource::kb;
        t.low = kb->p02;
        t.mean = kb->mean;
        t.high = kb->p98;
        return shapeTent(t, o.minHalfWidth);
    }
    if (samples.empty()) return std::nullopt;
    t.source = TentSource::query;
    t.low = percentile(samples, o.lowPercentile);
    t.high = percentile(samples, o.highPercentile);
    double sum = 0;
    std::size_t n = 0;
    for (const double v : samples) {
        if (v < t.low || v > t.high) continue;
        sum += v;
        ++n;
    }
    t.mean = n ? sum / double(n) : (t.low + t.high) / 2;
    if (kb && o.widenSamples > 0 && kb->p98 > kb->p02) {
        const double count = double(samples.size()) / (double(samples.size()) + o.widenSamples);
        const double spread = std::min(1.0, (t.high - t.low) / (o.widenWidth * (kb->p98 - kb->p02)));
        const double w = count * spread;
        t.low = std::min(t.low, w * t.low + (1 - w) * kb->p02);
        t.high = std::max(t.high, w * t.high + (1 - w) * kb->p98);
    }
    return shapeTent(t, o.minHalfWidth);
}

}  // namespace

std::vector<Tent> tentsFromLabelledSamples(std::span<const float> intensities, std::span<const std::uint8_t> labels,
                                           const std::vector<std::uint8_t>& sois, const SoiVocabulary& vocab,
                                           const std::vector<SoiIntensityStats>& kbStats, const TentOptions& o) {
    checkTentInput(intensities, labels, o);
    std::vector<Tent> tents;
    for (const std::uint8_t soi : sois) {
        if (!vocab.isSoi(soi)) throw Error("label value " + std::to_string(soi) + " is not an SOI of the vocabulary");
        for (const Tent& earlier : tents)
            if (earlier.label == soi) throw Error("SOI '" + earlier.name + "' is listed twice");
        const std::optional<Tent> t = labelTent(intensities, labels, soi, vocab.names[soi], kbStats, o);
        if (!t) throw Error("SOI '" + vocab.names[soi] + "' has no samples on the query ray and no KB intensity statistics");
        tents.push_back(*t);
    }
    return tents;
}

std::optional<Tent> tissueTent(std::span<const float> intensities, std::span<const std::uint8_t> labels,
                               std::uint8_t label, const std::string& name,
                               const std::vector<SoiIntensityStats>& kbStats, const TentOptions& o) {
    checkTentInput(intensities, labels, o);
    const auto n = std::size_t(std::count(labels.begin(), labels.end(), label));
    if (n < o.minSamples && !findStats(kbStats, label)) return std::nullopt;
    return labelTent(intensities, labels, label, name, kbStats, o);
}

TransferFunction tentTransferFunction(const std::vector<Tent>& tents, double apexOpacity, TentFeet feet) {
    TransferFunction tf;
    for (const Tent& t : tents) {
        TfComponent c = tentComponent(t.name, soiApexColour(t.label), t.low, t.mean, t.high, apexOpacity, feet);
        c.source = tentSourceName(t.source);
        tf.components.push_back(std::move(c));
    }
    return tf;
}

}  // namespace cbr
