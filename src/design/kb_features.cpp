// Batched feature computation over the KB's stored slice images and rays.
#include "design/kb_features.h"

#include <map>

#include "core/error.h"
#include "core/progress.h"
#include "features/band_features.h"
#include "retrieval/retrieval_kb.h"

namespace cbr {

std::size_t computeKbFeatures(KbStore& kb, FeatureExtractor& extractor, std::size_t batch, bool progress) {
    const auto ids = kb.imageIds();
    if (ids.empty()) throw Error("the KB holds no images; add volumes first", kb.path().string());
    batch = std::max<std::size_t>(1, batch);
    std::vector<std::pair<std::int64_t, std::vector<float>>> out;
    Progress bar("features " + extractor.info().id, ids.size(), progress);
    for (std::size_t start = 0; start < ids.size(); start += batch) {
        std::vector<SliceImage> images;
        for (std::size_t i = start; i < std::min(ids.size(), start + batch); ++i) images.push_back(kb.image(ids[i]));
        std::vector<const SliceImage*> ptrs;
        for (const auto& im : images) ptrs.push_back(&im);
        auto vectors = extractor.extract(ptrs);
        for (std::size_t i = 0; i < vectors.size(); ++i) {
            out.push_back({ids[start + i], std::move(vectors[i])});
            bar.step();
        }
    }
    kb.putFeatures(extractor.info(), out);
    bar.finish();
    return out.size();
}

std::size_t computeKbBandFeatures(KbStore& kb, bool progress) {
    const auto rays = kb.rays();
    if (rays.empty()) throw Error("the KB holds no rays; add volumes first", kb.path().string());
    BandExtractor extractor;
    std::vector<RayFeatureRow> rows;
    rows.reserve(rays.size());
    // Rays come grouped by volume, so a small cache of decoded slices keeps each read once.
    std::map<std::int64_t, SliceImage> slices;
    std::int64_t volume = -1;
    Progress bar("band features " + extractor.info().id, rays.size(), progress);
    for (const KbRay& r : rays) {
        if (r.volumeId != volume) slices.clear(), volume = r.volumeId;
        for (auto id : {r.ray.imageA, r.ray.imageB})
            if (!slices.count(id)) slices.emplace(id, kb.image(id));
        auto v = extractor.extract(slices.at(r.ray.imageA), slices.at(r.ray.imageB), r.ray.profile.entryMm,
                                   r.ray.profile.exitMm);
        rows.push_back({r.id, std::move(v[0]), std::move(v[1])});
        bar.step();
    }
    kb.putRayFeatures(extractor.info(), rows);
    bar.finish();
    return rows.size();
}

bool bandFeaturesComplete(const KbStore& kb) {
    const std::string id = storedBandExtractor(kb);
    return !id.empty() && std::int64_t(kb.rayFeatures(id).size()) == kb.summary().rays;
}

}  // namespace cbr
