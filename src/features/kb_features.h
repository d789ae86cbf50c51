// Computing a KB's image features once, for one extractor, and storing them (queries never
// recompute KB features).
#pragma once

#include "features/extractor.h"
#include "kb/kb_store.h"

namespace cbr {

// Every image of the KB through `extractor` in batches, with progress; replaces earlier
// features of the same extractor in one transaction. Returns the number of images.
std::size_t computeKbFeatures(KbStore& kb, FeatureExtractor& extractor, std::size_t batch, bool progress);

}  // namespace cbr
