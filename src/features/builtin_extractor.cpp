// builtin-v1: thumbnail + tissue-band histogram.
#include "features/builtin_extractor.h"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "core/error.h"

namespace cbr {

namespace {

constexpr float kHalfWeight = 0.70710678f;  // 1/sqrt(2): each half gets half the squared length

std::vector<float> bandRootFractions(const SliceImage& slice) {
    const auto& edges = BuiltinExtractor::kBandEdges;
    std::vector<double> counts(edges.size() + 1, 0.0);
    for (float hu : slice.pixels)
        counts[static_cast<std::size_t>(std::upper_bound(edges.begin(), edges.end(), hu) - edges.begin())] += 1;
    std::vector<float> out;
    for (double c : counts) out.push_back(static_cast<float>(std::sqrt(c / slice.pixels.size())));
    return out;
}

}  // namespace

BuiltinExtractor::BuiltinExtractor(const HuWindow& window) : window_(window) {
    if (window.width <= 0) throw Error("HU window width must be positive");
    const nlohmann::json params = {
        {"kind", "builtin"},
        {"version", 1},
        {"thumbnail", kThumbnail},
        {"window", {{"level", window.level}, {"width", window.width}}},
        {"fit", "isotropic pixels, aspect kept, centred, padded with windowed air"},
        {"hu_band_edges", kBandEdges},
        {"halves", "thumbnail and sqrt band fractions, each scaled to 1/sqrt(2), then L2"},
    };
    info_.params = params.dump();
    info_.id = extractorId("builtin-v1", info_.params);
    info_.dim = kDim;
    info_.description = "builtin-v1: model-free baseline, NOT a CNN: " + std::to_string(kThumbnail) + "x" +
                        std::to_string(kThumbnail) + " thumbnail (HU window " +
                        std::to_string(static_cast<int>(window.level)) + "/" +
                        std::to_string(static_cast<int>(window.width)) +
                        ") + HU histogram over 9 tissue bands, L2-normalised";
}

std::vector<float> BuiltinExtractor::features(const SliceImage& slice) const {
    const GreyImage thumb = fitSlice(slice, window_, kThumbnail);
    std::vector<float> layout(thumb.pixels.begin(), thumb.pixels.end());
    l2Normalize(layout);
    std::vector<float> out;
    out.reserve(kDim);
    for (float v : layout) out.push_back(v * kHalfWeight);
    for (float v : bandRootFractions(slice)) out.push_back(v * kHalfWeight);
    l2Normalize(out);  // a thumbnail that is all black leaves the histogram half alone
    return out;
}

std::vector<std::vector<float>> BuiltinExtractor::extract(const std::vector<const SliceImage*>& batch) {
    checkBatch(batch);
    std::vector<std::vector<float>> out;
    out.reserve(batch.size());
    for (const SliceImage* s : batch) out.push_back(features(*s));
    return out;
}

}  // namespace cbr
