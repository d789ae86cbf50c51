// Loading the KB into retrieval's in-memory form.
#include "retrieval/retrieval_kb.h"

#include <algorithm>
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
    // Streamed and reserved, so that loading peaks at what the KB holds in the end: each
    // profile is held once, in `profiles`, not also in its ray.
    const KbRayTotals totals = kb.rayTotals();
    r.rays.reserve(std::size_t(totals.rays));
    r.profiles.samples.reserve(std::size_t(totals.samples));
    r.profiles.offsets.reserve(std::size_t(totals.rays) + 1);
    std::set<std::int64_t> volumes;
    kb.forEachRay([&](KbRay& k) {
        r.profiles.add(k.ray.profile.intensity);
        std::vector<float>().swap(k.ray.profile.intensity);
        volumes.insert(k.volumeId);
        r.rays.push_back(std::move(k));
    });
    if (r.rays.empty()) throw Error("the KB holds no rays; add volumes with `cbrtf kb add`", kb.path().string());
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
    // Rays are in id order; each band row goes straight to its ray's place.
    r.bandExtractorId = band;
    std::vector<bool> filled(r.rays.size(), false);
    std::size_t count = 0;
    kb.forEachRayFeature(band, [&](std::int64_t id, std::vector<float>& a, std::vector<float>& b) {
        const auto at = std::lower_bound(r.rays.begin(), r.rays.end(), id, [](const KbRay& k, std::int64_t v) { return k.id < v; });
        if (at == r.rays.end() || at->id != id) return;  // a row of no ray: kb check reports it
        if (r.bandDim == 0) {
            r.bandDim = int(a.size());
            r.bandA.resize(r.rays.size() * a.size());
            r.bandB.resize(r.rays.size() * a.size());
        }
        const std::size_t i = std::size_t(at - r.rays.begin());
        std::copy(a.begin(), a.end(), r.bandA.begin() + std::ptrdiff_t(i * a.size()));
        std::copy(b.begin(), b.end(), r.bandB.begin() + std::ptrdiff_t(i * a.size()));
        count += !filled[i];
        filled[i] = true;
    });
    if (count != r.rays.size())
        throw Error("the KB's band features miss some rays; rerun `cbrtf kb features`", kb.path().string());
    return r;
}

std::string storedBandExtractor(const KbStore& kb) {
    const std::string id = BandExtractor().info().id;
    for (const auto& e : kb.rayExtractors())
        if (e.id == id) return id;
    return "";
}

}  // namespace cbr
