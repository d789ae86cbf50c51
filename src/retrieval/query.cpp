// The query pipeline.
#include "retrieval/query.h"

#include <algorithm>
#include <chrono>

#include "core/error.h"
#include "features/band_features.h"
#include "rays/profile_sampling.h"

namespace cbr {

QueryResult runQuery(const Retriever& retriever, FeatureExtractor* extractor, const CtVolume& ct, Vec3 fromMm, Vec3 toMm,
                     const RetrievalOptions& options, std::size_t votes, const QueryOptions& rayOptions,
                     const BodyBox* body) {
    using Clock = std::chrono::steady_clock;
    QueryResult r;
    QueryOptions ro = rayOptions;
    ro.stepMm = retriever.kb().params.stepMm;
    const bool image = usesImages(options.method);
    const bool fused = options.method == RetrievalMethod::fused;
    ro.withImages = image;
    r.ray = obliqueQuery(ct, nullptr, fromMm, toMm, ro);
    std::vector<std::vector<float>> features;
    std::array<std::vector<float>, 2> bands;
    Tiq tiq;
    tiq.profile = r.ray.profile.intensity;
    tiq.axis = r.ray.primaryAxis;
    if (image) {
        if (!extractor) throw Error("this method needs the KB's image feature extractor");
        const auto t0 = Clock::now();
        features = extractor->extract({&r.ray.images[0], &r.ray.images[1]});
        tiq.featureA = features[0].data();
        tiq.featureB = features[1].data();
        if (fused && retriever.kb().hasBandFeatures()) {
            bands = BandExtractor().extract(r.ray.images[0], r.ray.images[1], r.ray.profile.entryMm, r.ray.profile.exitMm);
            tiq.bandA = bands[0].data();
            tiq.bandB = bands[1].data();
        }
        r.featureMs = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    }
    if (fused)
        tiq.location = locateRay(body ? *body : bodyBoxOfVolume(ct), r.ray.profile.entryVoxel, r.ray.profile.exitVoxel);
    RetrievalOptions o = options;
    const std::size_t reported = std::max(o.keep, votes);
    o.keep = std::max(reported, kConfidenceMatches);
    const auto t1 = Clock::now();
    r.matches = retriever.retrieve(tiq, o);
    r.retrieveMs = std::chrono::duration<double, std::milli>(Clock::now() - t1).count();
    r.sois = retrievedSois(retriever.kb(), r.matches, votes);
    r.confidence = soiConfidences(retriever.kb(), r.matches, r.sois);
    if (image)
        r.familiarity = assessFamiliarity(retriever.imageReference(fused && tiq.bandA), r.matches.front().imageDistance);
    r.sampleLabels = transferLabelsVoted(r.ray.profile.intensity, retriever.kb(), r.matches, kLabelVotes,
                                         retriever.dtwOptions(), retriever.threads());
    if (r.matches.size() > reported) r.matches.resize(reported);
    if (r.ray.reversed) {
        reverseProfile(r.ray.profile);
        std::reverse(r.sampleLabels.begin(), r.sampleLabels.end());
    }
    return r;
}

}  // namespace cbr
