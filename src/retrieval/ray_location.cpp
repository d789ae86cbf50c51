// Ray locations.
#include "retrieval/ray_location.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace cbr {

BodyBox bodyBoxOfRays(const std::vector<const RayProfile*>& rays) {
    if (rays.empty()) throw Error("a body box needs at least one ray");
    constexpr double inf = std::numeric_limits<double>::infinity();
    BodyBox b{{inf, inf, inf}, {-inf, -inf, -inf}};
    for (const RayProfile* r : rays)
        for (Vec3 p : {r->entryVoxel, r->exitVoxel})
            for (int a = 0; a < 3; ++a) b.lo[a] = std::min(b.lo[a], p[a]), b.hi[a] = std::max(b.hi[a], p[a]);
    return b;
}

BodyBox bodyBoxOfVolume(const CtVolume& ct, float thresholdHu) {
    const auto& d = ct.geom.dims;
    int lo[3] = {d[0], d[1], d[2]}, hi[3] = {-1, -1, -1};
    for (int k = 0; k < d[2]; ++k)
        for (int j = 0; j < d[1]; ++j) {
            const float* row = &ct.voxels[ct.index(0, j, k)];
            for (int i = 0; i < d[0]; ++i)
                if (row[i] > thresholdHu) {
                    lo[0] = std::min(lo[0], i), hi[0] = std::max(hi[0], i);
                    lo[1] = std::min(lo[1], j), hi[1] = std::max(hi[1], j);
                    lo[2] = std::min(lo[2], k), hi[2] = std::max(hi[2], k);
                }
        }
    if (hi[0] < 0) throw Error("the volume holds nothing above " + std::to_string(int(thresholdHu)) + " HU (no body)");
    return {{double(lo[0]), double(lo[1]), double(lo[2])}, {double(hi[0]), double(hi[1]), double(hi[2])}};
}

RayLocation locateRay(const BodyBox& box, Vec3 entryVoxel, Vec3 exitVoxel) {
    RayLocation out{};
    for (int a = 0; a < 3; ++a) {
        const double extent = box.hi[a] - box.lo[a];
        const double mid = 0.5 * (entryVoxel[a] + exitVoxel[a]);
        out[a] = extent > 0 ? float(std::clamp((mid - box.lo[a]) / extent, 0.0, 1.0)) : 0.5f;
    }
    return out;
}

double locationDistance(const RayLocation& a, const RayLocation& b, int axis) {
    double s = 0;
    for (int k = 0; k < 2; ++k)
        if (k != axis) s += double(a[k] - b[k]) * (a[k] - b[k]);
    return std::sqrt(s);
}

}  // namespace cbr
