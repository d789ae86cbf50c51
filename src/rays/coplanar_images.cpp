// Slice cutting and oblique plane resampling.
#include "rays/coplanar_images.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "rays/profile_sampling.h"

namespace cbr {

InPlaneAxes canonicalInPlaneAxes(int normalAxis) {
    return {normalAxis == 0 ? 1 : 0, normalAxis == 2 ? 1 : 2, normalAxis == 2 ? 1.0 : -1.0};
}

SliceImage axisSlice(const CtVolume& ct, int normalAxis, int sliceIndex) {
    const Geometry& g = ct.geom;
    const InPlaneAxes ax = canonicalInPlaneAxes(normalAxis);
    const int ua = ax.u, va = ax.v;
    const bool down = ax.vSign < 0;
    SliceImage s;
    s.width = g.dims[ua];
    s.height = g.dims[va];
    s.u = g.axisDirection(ua);
    s.v = ax.vSign * g.axisDirection(va);
    s.uSpacing = g.spacing[ua];
    s.vSpacing = g.spacing[va];
    s.normalAxis = normalAxis;
    s.sliceIndex = sliceIndex;
    Vec3 o{0, 0, 0};
    o[normalAxis] = sliceIndex;
    if (down) o[va] = g.dims[va] - 1;
    s.origin = g.indexToPhysical(o);
    s.pixels.resize(std::size_t(s.width) * s.height);
    int idx[3];
    idx[normalAxis] = sliceIndex;
    for (int r = 0; r < s.height; ++r)
        for (int c = 0; c < s.width; ++c) {
            idx[ua] = c;
            idx[va] = down ? s.height - 1 - r : r;
            s.pixels[std::size_t(r) * s.width + c] = ct.at(idx[0], idx[1], idx[2]);
        }
    return s;
}

namespace {

int nearestAxis(const Geometry& g, Vec3 dir) {
    int best = 0;
    for (int a = 1; a < 3; ++a)
        if (std::abs(dot(dir, g.axisDirection(a))) > std::abs(dot(dir, g.axisDirection(best)))) best = a;
    return best;
}

Vec3 projectOnPlane(Vec3 x, Vec3 n) { return x - dot(x, n) * n; }

}  // namespace

SliceImage resamplePlane(const CtVolume& ct, Vec3 point, Vec3 normal, int normalAxis) {
    const Geometry& g = ct.geom;
    normal = normalized(normal);
    SliceImage s;
    s.normalAxis = normalAxis >= 0 ? normalAxis : nearestAxis(g, normal);
    const InPlaneAxes ax = canonicalInPlaneAxes(s.normalAxis);
    const int ua = ax.u, va = ax.v;
    s.u = normalized(projectOnPlane(g.axisDirection(ua), normal));
    s.v = normalized(projectOnPlane(projectOnPlane(ax.vSign * g.axisDirection(va), normal), s.u));
    s.uSpacing = g.spacing[ua];
    s.vSpacing = g.spacing[va];

    // The plane meets the box of voxel centres in a polygon; cover its (u, v) bounding box.
    double umin = std::numeric_limits<double>::max(), umax = -umin, vmin = umin, vmax = -umin;
    int hits = 0;
    for (int a = 0; a < 3; ++a)
        for (int corner = 0; corner < 4; ++corner) {
            Vec3 p0{0, 0, 0};
            int bit = 0;
            for (int b = 0; b < 3; ++b)
                if (b != a) p0[b] = ((corner >> bit++) & 1) ? g.dims[b] - 1 : 0;
            Vec3 p1 = p0;
            p1[a] = g.dims[a] - 1;
            const Vec3 w0 = g.indexToPhysical(p0), w1 = g.indexToPhysical(p1);
            const double d0 = dot(w0 - point, normal), d1 = dot(w1 - point, normal);
            if ((d0 > 0 && d1 > 0) || (d0 < 0 && d1 < 0)) continue;
            auto cover = [&](Vec3 w) {
                const double pu = dot(w - point, s.u), pv = dot(w - point, s.v);
                umin = std::min(umin, pu), umax = std::max(umax, pu);
                vmin = std::min(vmin, pv), vmax = std::max(vmax, pv);
                ++hits;
            };
            if (std::abs(d0 - d1) < 1e-12) {  // the edge lies in the plane
                cover(w0);
                cover(w1);
            } else {
                cover(w0 + (d0 / (d0 - d1)) * (w1 - w0));
            }
        }
    if (!hits) throw Error("the image plane does not cross the volume");
    constexpr int kMaxSide = 2048;
    s.width = std::clamp(int(std::floor((umax - umin) / s.uSpacing + 1e-6)) + 1, 1, kMaxSide);
    s.height = std::clamp(int(std::floor((vmax - vmin) / s.vSpacing + 1e-6)) + 1, 1, kMaxSide);
    s.origin = point + umin * s.u + vmin * s.v;
    s.pixels.resize(std::size_t(s.width) * s.height);
    for (int r = 0; r < s.height; ++r)
        for (int c = 0; c < s.width; ++c)
            s.pixels[std::size_t(r) * s.width + c] = sampleTrilinear(ct, g.physicalToIndex(s.pixelToPhysical(c, r)));
    return s;
}

}  // namespace cbr
