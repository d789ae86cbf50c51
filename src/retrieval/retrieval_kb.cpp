// Loading the KB into retrieval's in-memory form.
#include "retrieval/retrieval_kb.h"

#include <cstdint>
#include <map>
#include <set>

#include "core/error.h"
#include "features/band_features.h"

namespace cbr {

RetrievalKb loadRetrievalKb(const KbStore& kb, const std::string& extractorId) {
    kb.requireIntact();
    RetrievalKb r;
    r.vocab = kb.vocab();
    r.params = kb.params();
    r.rays = kb.rays();
    if (r.rays.empty()) throw Error("the KB holds no rays; add volumes with `cbrtf kb add`", kb.path().string());
    std::set<std::int64_t> volumes;
    for (const KbRay& k : r.rays) {
        r.profiles.add(k.ray.profile.intensity);
        volumes.insert(k.volumeId);
    }
    r.volumeIds.assign(volumes.begin(), volumes.end());
    std::map<std::int64_t, std::vector<const RayProfile*>> byVolume;
    for (const KbRay& k : r.rays) byVolume[k.volumeId].push_back(&k.ray.profile);
    std::map<std::int64_t, BodyBox> boxes;
    for (const auto& [v, profiles] : byVolume) boxes[v] = bodyBoxOfRays(profiles);
    for (const KbRay& k : r.rays)
        r.locations.push_back(locateRay(boxes.at(k.volumeId), k.ray.profile.entryVoxel, k.ray.profile.exitVoxel));
    if (extractorId.empty()) return r;
    const auto features = kb.features(extractorId);
    r.extractorId = extractorId;
    r.dim = int(features.begin()->second.size());
    std::map<std::int64_t, std::uint32_t> row;  // image id -> its row in imageFeatures
    auto rowOf = [&](std::int64_t image) {
        const auto [at, added] = row.try_emplace(image, std::uint32_t(row.size()));
        if (added) {
            const auto f = features.find(image);
            if (f == features.end())
                throw Error("extractor '" + extractorId + "' has no features for some images; rerun `cbrtf kb features`",
                            kb.path().string());
            r.imageFeatures.insert(r.imageFeatures.end(), f->second.begin(), f->second.end());
        }
        return at->second;
    };
    r.imageA.reserve(r.rays.size());
    r.imageB.reserve(r.rays.size());
    for (const KbRay& k : r.rays) {
        r.imageA.push_back(rowOf(k.ray.imageA));
        r.imageB.push_back(rowOf(k.ray.imageB));
    }
    const std::string band = storedBandExtractor(kb);
    if (band.empty()) return r;
    const auto bands = kb.rayFeatures(band);
    r.bandExtractorId = band;
    r.bandDim = int(bands.begin()->second.first.size());
    r.bandA.resize(r.rays.size() * std::size_t(r.bandDim));
    r.bandB.resize(r.rays.size() * std::size_t(r.bandDim));
    for (std::size_t i = 0; i < r.rays.size(); ++i) {
        const auto it = bands.find(r.rays[i].id);
        if (it == bands.end())
            throw Error("the KB's band features miss some rays; rerun `cbrtf kb features`", kb.path().string());
        std::copy(it->second.first.begin(), it->second.first.end(), r.bandA.begin() + i * r.bandDim);
        std::copy(it->second.second.begin(), it->second.second.end(), r.bandB.begin() + i * r.bandDim);
    }
    return r;
}

std::string storedBandExtractor(const KbStore& kb) {
    const std::string id = BandExtractor().info().id;
    for (const auto& e : kb.rayExtractors())
        if (e.id == id) return id;
    return "";
}

}  // namespace cbr
