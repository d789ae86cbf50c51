// The KB as retrieval needs it: every ray's profile once, in a ProfileStore (ray index =
// profile id), its axis, volume and SOI set, in memory, and, for one extractor, the feature
// vectors of its two co-planar images and its bands, in mapped blocks (feature_block.h)
// whose pages are resident only where queries read them. Loaded once; queries never touch
// SQLite or recompute KB features.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "kb/kb_store.h"
#include "profile/search.h"
#include "retrieval/feature_block.h"
#include "retrieval/ray_location.h"

namespace cbr {

// The KB's own nearest image distances (retrieval/confidence.h computes them): the
// yardstick a query's best distance is read against.
struct DistanceReference {
    std::size_t samples = 0;
    double median = 0, p99 = 0;
};

struct RetrievalKb {
    SoiVocabulary vocab;
    RayParams params;
    std::vector<KbRay> rays;        // without their intensity profiles, which are in `profiles`
    ProfileStore profiles;          // ray i's intensity profile: profiles[i]
    std::string extractorId;        // empty when loaded without features
    int dim = 0;
    // Each distinct co-planar image's feature vector once (images x dim), and per ray the
    // rows of its image A (lower normal axis) and image B: rays share images, a few per
    // image at the paper's density and more the denser the KB, so per-ray copies would
    // cost (2 x rays / images) times the memory.
    FeatureBlock imageFeatures;
    std::vector<std::uint32_t> imageA, imageB;
    std::vector<std::int64_t> volumeIds;  // distinct, ascending
    // Ray-band features (features/band_features.h), when the KB has them.
    std::string bandExtractorId;
    int bandDim = 0;
    FeatureBlock bandA, bandB;            // rays.size() x bandDim
    std::vector<RayLocation> locations;   // per ray, within its volume's body box

    std::size_t size() const { return rays.size(); }
    const float* featureA(std::size_t ray) const { return imageFeatures.data() + imageA[ray] * std::size_t(dim); }
    const float* featureB(std::size_t ray) const { return imageFeatures.data() + imageB[ray] * std::size_t(dim); }
    bool hasFeatures() const { return dim > 0; }
    const float* bandFeatureA(std::size_t ray) const { return bandA.data() + ray * std::size_t(bandDim); }
    const float* bandFeatureB(std::size_t ray) const { return bandB.data() + ray * std::size_t(bandDim); }
    bool hasBandFeatures() const { return bandDim > 0; }
};

// `extractorId` empty: profiles only (ED and DTW methods). Band features are loaded with
// image features whenever the KB has them. Throws Error when the KB is empty or has no
// features for the extractor.
RetrievalKb loadRetrievalKb(const KbStore& kb, const std::string& extractorId);

// The KB's band extractor id when its band features are stored, else "".
std::string storedBandExtractor(const KbStore& kb);

}  // namespace cbr
