// Computing a KB's features once and storing them: the image features of one extractor,
// and the ray-band features (queries never recompute KB features). The only place where
// feature extraction meets the KB store.
#pragma once

#include <cstddef>

#include "features/extractor.h"
#include "kb/kb_store.h"

namespace cbr {

// Every image of the KB through `extractor` in batches, with progress; replaces earlier
// features of the same extractor in one transaction. Returns the number of images.
std::size_t computeKbFeatures(KbStore& kb, FeatureExtractor& extractor, std::size_t batch, bool progress);

// Every KB ray's band features (features/band_features.h), stored under the band
// extractor's id (replacing earlier ones). Returns the number of rays.
std::size_t computeKbBandFeatures(KbStore& kb, bool progress);

// Whether every ray of the KB has stored band features (false after `kb add`, say).
bool bandFeaturesComplete(const KbStore& kb);

}  // namespace cbr
