// One query end to end: the triplet input query (ray and co-planar images) from two
// physical points, its image features, retrieval, the SOI set and per-sample labels.
#pragma once

#include <optional>

#include "features/extractor.h"
#include "rays/oblique_ray.h"
#include "retrieval/confidence.h"
#include "retrieval/ray_location.h"
#include "retrieval/retrieval.h"

namespace cbr {

// The profile and the per-sample labels run in the user's order (from the first point to
// the second), though retrieval compared the line in its canonical direction.
struct QueryResult {
    QueryRay ray;
    std::vector<Match> matches;
    std::vector<std::uint8_t> sois;
    std::vector<std::uint8_t> sampleLabels;  // label transfer along the best match's warping path
    std::vector<SoiConfidence> confidence;   // per SOI of `sois`, from the best kConfidenceMatches
    Familiarity familiarity;                 // far from the KB? (image methods only)
    double featureMs = 0, retrieveMs = 0;
};

// `extractor` is needed (and must be the KB's) for the image methods; null otherwise.
// `body` is the volume's body box for the fused method's location prior (computed from
// `ct` when null; callers querying one volume repeatedly compute it once).
QueryResult runQuery(const Retriever& retriever, FeatureExtractor* extractor, const CtVolume& ct, Vec3 fromMm, Vec3 toMm,
                     const RetrievalOptions& options, std::size_t votes = 1, const QueryOptions& ray = {},
                     const BodyBox* body = nullptr);

}  // namespace cbr
