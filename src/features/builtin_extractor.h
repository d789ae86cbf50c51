// builtin-v1: a model-free image feature, for when no ONNX model is at hand and as a
// baseline the CNNs must beat. Deterministic, no network, no files. It is not a CNN and its
// description says so, so nobody mistakes its results for the paper's.
#pragma once

#include <array>

#include "features/extractor.h"

namespace cbr {

// The slice fitted to 16 x 16 exactly as for a CNN (window, square pixels, aspect kept,
// air padding), concatenated with the square roots of the fractions of pixels in nine HU
// tissue bands (outside-the-volume pixels count as air). Each half is scaled to length
// 1/sqrt(2), so the thumbnail (layout) and the histogram (tissue make-up: lung? bone?
// contrast?) weigh equally; square-rooted fractions make the Euclidean distance between
// histograms the Hellinger distance, so a few per cent of bone is not drowned by soft tissue.
class BuiltinExtractor : public FeatureExtractor {
public:
    static constexpr int kThumbnail = 16;
    // Upper band edges in HU: air | lung | lung-soft tissue mix | fat | water, fluid |
    // soft tissue | enhanced organ | contrast vessel, cancellous bone | cortical bone.
    static constexpr std::array<float, 8> kBandEdges = {-900, -500, -150, -30, 30, 90, 200, 500};
    static constexpr int kDim = kThumbnail * kThumbnail + static_cast<int>(kBandEdges.size()) + 1;

    explicit BuiltinExtractor(const HuWindow& window);

    const ExtractorInfo& info() const override { return info_; }
    std::vector<std::vector<float>> extract(const std::vector<const SliceImage*>& batch) override;

private:
    std::vector<float> features(const SliceImage& slice) const;

    HuWindow window_;
    ExtractorInfo info_;
};

}  // namespace cbr
