// Ray-band features (beyond the paper; rays/ray_band.h says why): the model-free builtin-v1
// descriptor of the ray's band in each of its two co-planar images. A one-off check on the
// 20 phantoms of seed 1 found MobileNet on the same bands no better than builtin-v1 (image
// stage alone, All recall 0.792 vs 0.797) at 15x the cost, so bands always use builtin-v1
// and work with no model file. Computed once per KB (design/kb_features.h), never per query.
#pragma once

#include <array>
#include <vector>

#include "features/builtin_extractor.h"
#include "features/extractor_info.h"
#include "rays/ray_band.h"

namespace cbr {

class BandExtractor {
public:
    BandExtractor();
    const ExtractorInfo& info() const { return info_; }
    // The band features of a ray running from `entryMm` to `exitMm` in planes `a` and `b`.
    std::array<std::vector<float>, 2> extract(const SliceImage& a, const SliceImage& b, Vec3 entryMm, Vec3 exitMm);

private:
    BandOptions band_;
    BuiltinExtractor builtin_;
    ExtractorInfo info_;
};

}  // namespace cbr
