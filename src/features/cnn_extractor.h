// A pretrained ImageNet CNN read from ONNX (OpenCV DNN, inside cnn_extractor.cpp only):
// slice -> fitted grey -> 3 channels -> mean/scale -> one named output per image.
// Owns the network; knows nothing of KBs or retrieval.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "features/extractor.h"

namespace cbr {

// An 8-bit photograph, RGB interleaved, row-major: for checking a network against the
// numbers published for natural test images.
struct RgbPhoto {
    int width = 0, height = 0;
    std::vector<std::uint8_t> pixels;
};

class CnnExtractor : public FeatureExtractor {
public:
    // Finds, hashes, loads and checks the model (one forward pass on a blank batch);
    // throws Error naming the model file when any step fails.
    explicit CnnExtractor(const ExtractorSpec& spec);
    ~CnnExtractor() override;

    const ExtractorInfo& info() const override;
    std::vector<std::vector<float>> extract(const std::vector<const SliceImage*>& batch) override;
    // The same network, output and normalisation on photographs, each resized whole to
    // S x S (bilinear, aspect not kept): the preprocessing of the models README's checks.
    std::vector<std::vector<float>> extractRgb(const std::vector<const RgbPhoto*>& batch);

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace cbr
