// An image feature extractor's identity, as the KB records it beside the vectors it made.
// Plain data, so the KB store can hold it without knowing about extractors.
#pragma once

#include <string>

namespace cbr {

// `id` keys the extractor's feature vectors.
struct ExtractorInfo {
    std::string id;           // e.g. "mobilenet_v1_1.0_224_embedding" or "builtin-v1"
    int dim = 0;
    std::string description;  // one line for people
    std::string params;       // JSON: model file hash, input size, window, ...
};

}  // namespace cbr
