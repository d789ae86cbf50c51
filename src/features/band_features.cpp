// Ray-band features.
#include "features/band_features.h"

#include <map>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/progress.h"

namespace cbr {

BandExtractor::BandExtractor() : builtin_(HuWindow{}) {
    const nlohmann::json params = {
        {"kind", "builtin-band"},
        {"version", 1},
        {"band", {{"half_width_mm", band_.halfWidthMm}, {"margin_mm", band_.marginMm}, {"step_mm", band_.stepMm}}},
        {"descriptor", nlohmann::json::parse(builtin_.info().params)},
    };
    info_.params = params.dump();
    info_.id = extractorId("builtin-band-v1", info_.params);
    info_.dim = builtin_.info().dim;
    info_.description = "builtin-band-v1: builtin-v1 of the +-" + std::to_string(int(band_.halfWidthMm)) +
                        " mm band around the ray in each co-planar image (not a CNN)";
}

std::array<std::vector<float>, 2> BandExtractor::extract(const SliceImage& a, const SliceImage& b, Vec3 entryMm,
                                                         Vec3 exitMm) {
    const SliceImage ba = rayBand(a, entryMm, exitMm, band_), bb = rayBand(b, entryMm, exitMm, band_);
    auto v = builtin_.extract({&ba, &bb});
    return {std::move(v[0]), std::move(v[1])};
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

std::string storedBandExtractor(const KbStore& kb) {
    const std::string id = BandExtractor().info().id;
    for (const auto& e : kb.rayExtractors())
        if (e.id == id) return id;
    return "";
}

}  // namespace cbr
