// How far to trust one retrieval (issue 10): a confidence per retrieved SOI, the share of
// the best matches that contain it, and whether the query lies far from every KB ray, its
// best image distance against the KB's own leave-one-volume-out nearest distances. Pure
// functions over the in-memory KB; no I/O.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "retrieval/retrieval.h"

namespace cbr {

// Matches a confidence is read from (the best one included).
inline constexpr std::size_t kConfidenceMatches = 10;

struct SoiConfidence {
    std::uint8_t soi = 0;
    double confidence = 0;  // share of the best kConfidenceMatches matches containing it
};

// One entry per SOI of `sois` (the retrieved set), in that order.
std::vector<SoiConfidence> soiConfidences(const RetrievalKb& kb, const std::vector<Match>& matches,
                                          const std::vector<std::uint8_t>& sois);

// The KB's own nearest image distances: for rays spread evenly over the KB, the distance to
// the nearest ray of the same axis in another volume (image features, plus the ray bands
// when `withBands`, as the method's image stage computes it). With `index` (built over
// `kb`), each nearest ray is sought among its candidates rather than among all rays.
inline constexpr std::size_t kReferenceSamples = 256;
DistanceReference imageDistanceReference(const RetrievalKb& kb, bool withBands, std::size_t samples = kReferenceSamples,
                                         const ImageIndex* index = nullptr);

// A query whose best image distance exceeds the reference's 99th percentile is far from
// the knowledge base: no KB patient looks like it, whatever the SOIs say.
struct Familiarity {
    bool assessed = false;  // false for the profile-only methods
    bool far = false;
    double distance = 0, ratio = 0;  // best image distance, and it over the reference median
    std::string message;  // "far from the knowledge base: ..." when far
};
Familiarity assessFamiliarity(const DistanceReference& reference, double bestImageDistance);

}  // namespace cbr
