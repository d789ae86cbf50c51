// The query pipeline.
#include "retrieval/query.h"

#include <chrono>

#include "core/error.h"

namespace cbr {

QueryResult runQuery(const Retriever& retriever, FeatureExtractor* extractor, const CtVolume& ct, Vec3 fromMm, Vec3 toMm,
                     const RetrievalOptions& options, std::size_t votes, const QueryOptions& rayOptions) {
    using Clock = std::chrono::steady_clock;
    QueryResult r;
    QueryOptions ro = rayOptions;
    ro.stepMm = retriever.kb().params.stepMm;
    const bool image = options.method == RetrievalMethod::cnn || options.method == RetrievalMethod::twoStage;
    ro.withImages = image;
    r.ray = obliqueQuery(ct, nullptr, fromMm, toMm, ro);
    std::vector<std::vector<float>> features;
    if (image) {
        if (!extractor) throw Error("this method needs the KB's image feature extractor");
        const auto t0 = Clock::now();
        features = extractor->extract({&r.ray.images[0], &r.ray.images[1]});
        r.featureMs = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    }
    const Tiq tiq{r.ray.profile.intensity, r.ray.primaryAxis, image ? features[0].data() : nullptr,
                  image ? features[1].data() : nullptr};
    RetrievalOptions o = options;
    o.keep = std::max(o.keep, votes);
    const auto t1 = Clock::now();
    r.matches = retriever.retrieve(tiq, o);
    r.retrieveMs = std::chrono::duration<double, std::milli>(Clock::now() - t1).count();
    r.sois = retrievedSois(retriever.kb(), r.matches, votes);
    r.sampleLabels = transferLabels(r.ray.profile.intensity, retriever.kb().rays[r.matches.front().ray], retriever.dtwOptions());
    return r;
}

}  // namespace cbr
