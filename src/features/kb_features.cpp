// Batched feature computation over the KB's stored slice images.
#include "features/kb_features.h"

#include "core/error.h"
#include "core/progress.h"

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

}  // namespace cbr
