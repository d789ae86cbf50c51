// Retrieval confidence and the far-from-KB check.
#include "retrieval/confidence.h"

#include <algorithm>
#include <cstdio>
#include <limits>

#include "core/error.h"
#include "retrieval/image_index.h"

namespace cbr {

std::vector<SoiConfidence> soiConfidences(const RetrievalKb& kb, const std::vector<Match>& matches,
                                          const std::vector<std::uint8_t>& sois) {
    const std::size_t n = std::min(kConfidenceMatches, matches.size());
    std::vector<SoiConfidence> out;
    for (auto s : sois) {
        std::size_t with = 0;
        for (std::size_t i = 0; i < n; ++i) {
            const auto& rs = kb.rays[matches[i].ray].ray.sois;
            with += std::count(rs.begin(), rs.end(), s) > 0;
        }
        out.push_back({s, n ? double(with) / double(n) : 0.0});
    }
    return out;
}

DistanceReference imageDistanceReference(const RetrievalKb& kb, bool withBands, std::size_t samples, const ImageIndex* index) {
    if (!kb.hasFeatures()) throw Error("the KB was loaded without image features");
    samples = std::min(samples, kb.size());
    std::vector<double> nearest;
    for (std::size_t s = 0; s < samples; ++s) {
        const std::size_t i = s * kb.size() / samples;
        const KbRay& r = kb.rays[i];
        Tiq q;
        q.axis = r.ray.axis;
        q.featureA = kb.featureA(i);
        q.featureB = kb.featureB(i);
        if (kb.hasBandFeatures()) q.bandA = kb.bandFeatureA(i), q.bandB = kb.bandFeatureB(i);
        double best = std::numeric_limits<double>::infinity();
        const auto otherVolume = [&](std::size_t j) { return kb.rays[j].volumeId != r.volumeId; };
        if (index) {
            for (std::size_t j : index->candidates(q, withBands, 1, kDefaultIndexBreadth, otherVolume))
                best = std::min(best, imageDistance(kb, q, j, withBands));
        } else {
            for (std::size_t j = 0; j < kb.size(); ++j)
                if (otherVolume(j) && kb.rays[j].ray.axis == r.ray.axis) best = std::min(best, imageDistance(kb, q, j, withBands));
        }
        if (best < std::numeric_limits<double>::infinity()) nearest.push_back(best);
    }
    DistanceReference ref;
    ref.samples = nearest.size();
    if (nearest.empty()) return ref;  // a one-volume KB has no leave-one-out neighbours
    std::sort(nearest.begin(), nearest.end());
    ref.median = nearest[nearest.size() / 2];
    ref.p99 = nearest[std::min(nearest.size() - 1, std::size_t(0.99 * double(nearest.size())))];
    return ref;
}

Familiarity assessFamiliarity(const DistanceReference& reference, double bestImageDistance) {
    Familiarity f;
    if (reference.samples == 0 || bestImageDistance < 0) return f;
    f.assessed = true;
    f.distance = bestImageDistance;
    f.ratio = reference.median > 0 ? bestImageDistance / reference.median : 0;
    f.far = bestImageDistance > reference.p99;
    if (f.far) {
        char b[256];
        std::snprintf(b, sizeof b,
                      "far from the knowledge base: the best match's image distance %.2f is %.1fx the KB's own median "
                      "nearest distance (%.2f) and above its 99th percentile (%.2f); treat the SOIs as a guess",
                      bestImageDistance, f.ratio, reference.median, reference.p99);
        f.message = b;
    }
    return f;
}

}  // namespace cbr
