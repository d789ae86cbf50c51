// Clipping a line to the volume (in index space, where the volume is a box) and building
// the query's co-planar planes.
#include "rays/oblique_ray.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "rays/coplanar_images.h"
#include "rays/profile_sampling.h"
#include "volume/label_map.h"

namespace cbr {
namespace {

// Liang-Barsky: the parameter interval of p0 + t (p1 - p0) inside [0, dims-1]^3.
bool clipToBox(const Geometry& g, Vec3 p0, Vec3 p1, double& t0, double& t1) {
    const Vec3 a = g.physicalToIndex(p0), d = g.physicalToIndex(p1) - a;
    for (int ax = 0; ax < 3; ++ax) {
        const double lo = 0, hi = g.dims[ax] - 1;
        if (std::abs(d[ax]) < 1e-12) {
            if (a[ax] < lo - 1e-9 || a[ax] > hi + 1e-9) return false;
            continue;
        }
        double ta = (lo - a[ax]) / d[ax], tb = (hi - a[ax]) / d[ax];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
    }
    return t0 <= t1;
}

// The query has no labels: air is what lies below kAirThresholdHu.
void trimAirEnds(RayProfile& p, int minRun) {
    std::vector<bool> inside(p.intensity.size());
    for (std::size_t i = 0; i < inside.size(); ++i) inside[i] = p.intensity[i] >= kAirThresholdHu;
    if (!trimToRuns(p, inside, minRun)) throw Error("the query ray crosses only air");
}

}  // namespace

QueryRay obliqueQuery(const CtVolume& ct, const LabelVolume* labels, Vec3 fromMm, Vec3 toMm, const QueryOptions& options) {
    const Geometry& g = ct.geom;
    if (norm(toMm - fromMm) < 1e-9) throw Error("the query ray has zero length (its two points coincide)");
    QueryRay q;
    q.primaryAxis = 0;
    for (int ax = 1; ax < 3; ++ax)
        if (std::abs(dot(toMm - fromMm, g.axisDirection(ax))) > std::abs(dot(toMm - fromMm, g.axisDirection(q.primaryAxis))))
            q.primaryAxis = ax;
    q.reversed = dot(toMm - fromMm, g.axisDirection(q.primaryAxis)) < 0;
    if (q.reversed) std::swap(fromMm, toMm);
    const Vec3 d = toMm - fromMm;
    double t0 = options.extendToVolume ? -std::numeric_limits<double>::max() : 0.0;
    double t1 = options.extendToVolume ? std::numeric_limits<double>::max() : 1.0;
    if (!clipToBox(g, fromMm, toMm, t0, t1)) throw Error("the query ray misses the volume");
    const Vec3 a = fromMm + t0 * d, b = fromMm + t1 * d;
    q.profile = sampleSegment(ct, labels, a, b, options.stepMm);
    if (int(q.profile.intensity.size()) < options.minSamples)
        throw Error("the query ray has " + std::to_string(q.profile.intensity.size()) + " samples inside the volume; at least " +
                    std::to_string(options.minSamples) + " are needed");

    if (options.trimAir) trimAirEnds(q.profile, options.minSamples);
    const Vec3 dir = normalized(d);
    const int b0 = q.primaryAxis == 0 ? 1 : 0, b1 = q.primaryAxis == 2 ? 1 : 2;
    // First plane: normal from the other axis most perpendicular to the ray (for a line
    // drawn on a slice, that slice's own normal); second: perpendicular to both.
    const Vec3 e0 = g.axisDirection(b0), e1 = g.axisDirection(b1);
    const Vec3 e = std::abs(dot(e0, dir)) <= std::abs(dot(e1, dir)) ? e0 : e1;
    const Vec3 n1 = normalized(e - dot(e, dir) * dir);
    const Vec3 n2 = normalized(cross(dir, n1));
    if (!options.withImages) return q;
    const Vec3 mid = 0.5 * (q.profile.entryMm + q.profile.exitMm);
    const bool n1First = std::abs(dot(n1, e0)) >= std::abs(dot(n2, e0));
    q.images[0] = resamplePlane(ct, mid, n1First ? n1 : n2, b0);
    q.images[1] = resamplePlane(ct, mid, n1First ? n2 : n1, b1);
    return q;
}

}  // namespace cbr
