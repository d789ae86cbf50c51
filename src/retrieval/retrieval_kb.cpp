// Loading the KB into retrieval's in-memory form.
#include "retrieval/retrieval_kb.h"

#include <algorithm>
#include <cstdint>
#include <map>
#include <set>

#include "core/error.h"
#include "features/band_features.h"
#include "retrieval/feature_block.h"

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
    // Features go to mapped blocks (feature_block.h) row by row, never all on the heap.
    // Image rows are numbered as the rays first name the images.
    std::map<std::int64_t, std::uint32_t> row;  // image id -> its row in imageFeatures
    r.imageA.reserve(r.rays.size());
    r.imageB.reserve(r.rays.size());
    const auto rowOf = [&](std::int64_t image) { return row.try_emplace(image, std::uint32_t(row.size())).first->second; };
    for (const KbRay& k : r.rays) {
        r.imageA.push_back(rowOf(k.ray.imageA));
        r.imageB.push_back(rowOf(k.ray.imageB));
    }
    FeatureBlockWriter images;
    std::vector<bool> imageFilled(row.size(), false);
    std::size_t imagesFilled = 0;
    kb.forEachFeature(extractorId, [&](std::int64_t image, std::vector<float>& v) {
        const auto at = row.find(image);
        if (at == row.end()) return;  // an image of no ray
        r.dim = int(v.size());
        images.write(std::size_t(at->second) * v.size(), v.data(), v.size());
        imagesFilled += !imageFilled[at->second];
        imageFilled[at->second] = true;
    });
    if (imagesFilled != row.size())
        throw Error("extractor '" + extractorId + "' has no features for some images; rerun `cbrtf kb features`",
                    kb.path().string());
    r.extractorId = extractorId;
    r.imageFeatures = images.finish(row.size() * std::size_t(r.dim));
    const std::string band = storedBandExtractor(kb);
    if (band.empty()) return r;
    // Rays are in id order; each band row goes straight to its ray's place.
    r.bandExtractorId = band;
    FeatureBlockWriter bandA, bandB;
    std::vector<bool> filled(r.rays.size(), false);
    std::size_t count = 0;
    kb.forEachRayFeature(band, [&](std::int64_t id, std::vector<float>& a, std::vector<float>& b) {
        const auto at = std::lower_bound(r.rays.begin(), r.rays.end(), id, [](const KbRay& k, std::int64_t v) { return k.id < v; });
        if (at == r.rays.end() || at->id != id) return;  // a row of no ray: kb check reports it
        r.bandDim = int(a.size());
        const std::size_t i = std::size_t(at - r.rays.begin());
        bandA.write(i * a.size(), a.data(), a.size());
        bandB.write(i * b.size(), b.data(), b.size());
        count += !filled[i];
        filled[i] = true;
    });
    if (count != r.rays.size())
        throw Error("the KB's band features miss some rays; rerun `cbrtf kb features`", kb.path().string());
    r.bandA = bandA.finish(r.rays.size() * std::size_t(r.bandDim));
    r.bandB = bandB.finish(r.rays.size() * std::size_t(r.bandDim));
    return r;
}

std::string storedBandExtractor(const KbStore& kb) {
    const std::string id = BandExtractor().info().id;
    for (const auto& e : kb.rayExtractors())
        if (e.id == id) return id;
    return "";
}

}  // namespace cbr
