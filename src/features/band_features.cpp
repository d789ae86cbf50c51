// Ray-band features.
#include "features/band_features.h"

#include <nlohmann/json.hpp>

#include "core/error.h"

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

}  // namespace cbr
