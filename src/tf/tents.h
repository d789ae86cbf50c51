// Tent generation (METHOD.md, "TF generation"): one tent per retrieved SOI from the query
// ray's own labelled samples (label transfer), falling back to the KB's intensity
// statistics for an SOI the query has too few samples of. Also the pooling of those
// statistics over the KB's volumes. Pure functions; the KB is read elsewhere.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "tf/transfer_function.h"
#include "volume/intensity_stats.h"
#include "volume/soi.h"

namespace cbr {

// One label's intensity statistics pooled over the KB's volumes.
struct SoiIntensityStats {
    std::uint8_t label = 0;
    std::uint64_t voxels = 0;   // over all volumes
    double p02 = 0, mean = 0, p98 = 0;
};

// Per label present in any volume (increasing label order): mean, p02 and p98 are the
// voxel-count-weighted averages of the volumes' values (`perVolume[v]`, one volume's
// labels). The weighted average of percentiles approximates the pooled percentile; the
// volumes' histograms are not kept.
std::vector<SoiIntensityStats> poolIntensityStats(const std::vector<std::vector<LabelIntensityStats>>& perVolume);

enum class TentSource { query, kb };
std::string tentSourceName(TentSource s);  // "query", "kb"

struct Tent {
    std::uint8_t label = 0;
    std::string name;
    double low = 0, mean = 0, high = 0;  // HU; low < mean < high
    TentSource source = TentSource::query;
    std::size_t samples = 0;             // the query's samples of this SOI
};

struct TentOptions {
    // Below this many query samples an SOI's tent comes from the KB statistics.
    std::size_t minSamples = 5;
    // A tent from few or narrowly spread query samples (a line grazing a bone's cortex) is
    // widened towards the KB's p02..p98 for its SOI, never narrowed: each foot moves to
    // w * query + (1 - w) * KB where that lies further out, with
    //   w = n / (n + widenSamples) * min(1, query width / (widenWidth * KB width)),
    // so many samples spread over at least widenWidth of the KB's width keep their tent.
    // widenSamples 0: no widening (the paper's tents).
    double widenSamples = 20;
    double widenWidth = 0.5;
    double lowPercentile = 2, highPercentile = 98;
    // Each foot lies at least this far (HU) from the apex, so a degenerate SOI (all its
    // samples at one intensity, low == high) still gets a tent with two slopes.
    double minHalfWidth = 10;
};

// Percentile p in [0,100] of `values` with linear interpolation between order statistics
// (rank p/100 (n - 1), as numpy's default); `values` must not be empty.
double percentile(std::vector<double> values, double p);

// One tent per entry of `sois` (label values of `vocab`, in that order). From the query:
// low and high the lowPercentile/highPercentile of the SOI's samples, mean the mean of the
// samples within [low, high] (so a stray sample moves neither feet nor apex). From the KB
// (fewer than minSamples query samples): its p02, mean, p98 for the label. An SOI with
// fewer than minSamples samples and no KB statistics uses whatever query samples it has;
// with none at all it is an Error. The apex is clamped into [low, high], then the feet
// are moved out to at least minHalfWidth from it. Query tents are then widened (above).
std::vector<Tent> tentsFromLabelledSamples(std::span<const float> intensities, std::span<const std::uint8_t> labels,
                                           const std::vector<std::uint8_t>& sois, const SoiVocabulary& vocab,
                                           const std::vector<SoiIntensityStats>& kbStats, const TentOptions& o = {});

// The same for a label that is no SOI (`other`, the body tissue between the SOIs), which
// overlap resolution weighs against the SOIs; nothing when neither the query nor the KB has
// enough of it.
std::optional<Tent> tissueTent(std::span<const float> intensities, std::span<const std::uint8_t> labels,
                               std::uint8_t label, const std::string& name,
                               const std::vector<SoiIntensityStats>& kbStats, const TentOptions& o = {});

// The tent TF: one component per tent, named after its SOI, apex colour soiApexColour()
// of its label, apex opacity `apexOpacity`, feet per `feet`, source recorded.
TransferFunction tentTransferFunction(const std::vector<Tent>& tents, double apexOpacity = kInitialApexOpacity,
                                      TentFeet feet = TentFeet::coloured);

}  // namespace cbr
