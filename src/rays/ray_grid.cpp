// Grid placement and extraction of the KB's axis-parallel rays.
#include "rays/ray_grid.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <set>

#include "core/error.h"
#include "rays/coplanar_images.h"
#include "rays/profile_sampling.h"

namespace cbr {
namespace {

struct BodyBox {
    int lo[3], hi[3];
    bool empty = true;
};

// Bounding box of the voxels that are not background. Its extent on the two axes of a face
// is the bounding box of the body's projection on that face, so one pass serves all three.
BodyBox bodyBox(const LabelVolume& labels) {
    const auto& d = labels.geom.dims;
    BodyBox box{{d[0], d[1], d[2]}, {-1, -1, -1}};
    for (int k = 0; k < d[2]; ++k)
        for (int j = 0; j < d[1]; ++j)
            for (int i = 0; i < d[0]; ++i) {
                if (labels.at(i, j, k) == SoiVocabulary::kBackground) continue;
                const int idx[3] = {i, j, k};
                for (int a = 0; a < 3; ++a) box.lo[a] = std::min(box.lo[a], idx[a]), box.hi[a] = std::max(box.hi[a], idx[a]);
                box.empty = false;
            }
    return box;
}

std::optional<RayRecord> castRay(const CtVolume& ct, const LabelVolume& labels, const SoiVocabulary& vocab,
                                 const RayParams& params, int axis, int ua, int va, int pu, int pv) {
    Vec3 a{0, 0, 0}, b{0, 0, 0};
    a[ua] = b[ua] = pu;
    a[va] = b[va] = pv;
    b[axis] = ct.geom.dims[axis] - 1;
    RayProfile p = sampleSegment(ct, &labels, ct.geom.indexToPhysical(a), ct.geom.indexToPhysical(b), params.stepMm);
    if (!trimToBody(p, params.minRun)) return std::nullopt;
    RayRecord r;
    r.axis = axis;
    r.gridU = pu;
    r.gridV = pv;
    r.sois = soisAlong(p.labels, vocab, params.minRun);
    r.profile = std::move(p);
    return r;
}

}  // namespace

VolumeRays extractRays(const CtVolume& ct, const LabelVolume& labels, const SoiVocabulary& vocab,
                       const RayParams& params) {
    if (!ct.geom.sameGrid(labels.geom)) throw Error("labels and image are on different grids");
    if (params.raysPerAxis < 1 || !(params.stepMm > 0) || params.minRun < 1)
        throw Error("rays per axis, step and min run must be positive");
    VolumeRays out;
    std::map<std::pair<int, int>, int> imageOf;  // (normal axis, slice) -> index in out.images
    auto image = [&](int normal, int slice) {
        auto [it, added] = imageOf.try_emplace({normal, slice}, int(out.images.size()));
        if (added) out.images.push_back(axisSlice(ct, normal, slice));
        return it->second;
    };
    const BodyBox body = bodyBox(labels);
    if (body.empty) throw Error("the volume holds no labelled body (every voxel is background)");
    for (int axis = 0; axis < 3; ++axis) {
        const int ua = axis == 0 ? 1 : 0, va = axis == 2 ? 1 : 2;
        const struct {
            int lo[2], hi[2];
        } box{{body.lo[ua], body.lo[va]}, {body.hi[ua], body.hi[va]}};
        std::vector<RayRecord> found;
        const int maxN = std::max(box.hi[0] - box.lo[0], box.hi[1] - box.lo[1]) + 1;
        for (int n = 8;; ++n) {
            found.clear();
            std::set<std::pair<int, int>> seen;
            for (int gv = 0; gv < n; ++gv)
                for (int gu = 0; gu < n; ++gu) {
                    const int pu = box.lo[0] + int(std::lround((gu + 0.5) * (box.hi[0] - box.lo[0]) / n));
                    const int pv = box.lo[1] + int(std::lround((gv + 0.5) * (box.hi[1] - box.lo[1]) / n));
                    if (!seen.insert({pu, pv}).second) continue;
                    if (auto r = castRay(ct, labels, vocab, params, axis, ua, va, pu, pv)) found.push_back(std::move(*r));
                }
            if (int(found.size()) >= params.raysPerAxis || n > maxN) break;
        }
        if (int(found.size()) < params.raysPerAxis)
            throw Error("only " + std::to_string(found.size()) + " non-empty rays along axis " + std::to_string(axis) +
                        " (" + std::to_string(params.raysPerAxis) + " needed); the body is too small");
        for (int r = 0; r < params.raysPerAxis; ++r) {
            RayRecord ray = std::move(found[std::size_t(r) * found.size() / params.raysPerAxis]);
            // The images holding the ray: normal = the other axes, lower axis first.
            ray.imageA = image(ua, ray.gridU);
            ray.imageB = image(va, ray.gridV);
            out.rays.push_back(std::move(ray));
        }
    }
    return out;
}

}  // namespace cbr
