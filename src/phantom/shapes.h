// Shape primitives of the phantom (anatomical frame, mm: +x patient left, +y posterior,
// +z superior): boxes, oriented frames, ellipsoids, and sets of tapered capsules grouped into
// tubes with a grid for nearest-tube queries. Owns geometry only: what a tube stands for is
// the anatomy's business (anatomy.h). Internal to src/phantom/.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/vec3.h"
#include "phantom/det_math.h"

namespace cbr::phantom_detail {

struct Box {
    Vec3 lo{kFar, kFar, kFar}, hi{-kFar, -kFar, -kFar};
    void add(Vec3 p, double r) {
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], p[a] - r);
            hi[a] = std::max(hi[a], p[a] + r);
        }
    }
    bool contains(Vec3 p) const {
        return p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y && p.z >= lo.z && p.z <= hi.z;
    }
};

struct Orient {
    Vec3 c, ex{1, 0, 0}, ey{0, 1, 0}, ez{0, 0, 1};
    Vec3 local(Vec3 p) const {
        const Vec3 d = p - c;
        return {dot(d, ex), dot(d, ey), dot(d, ez)};
    }
    Vec3 world(Vec3 l) const { return c + l.x * ex + l.y * ey + l.z * ez; }
};

// Frame with ez along `axis` and ex as close to `hint` as orthogonality allows.
Orient orientAlong(Vec3 c, Vec3 axis, Vec3 hint);

double ellipsoidSdf(Vec3 l, Vec3 r);

struct Ellipsoid {
    Orient o;
    Vec3 r{1, 1, 1};
    double sdf(Vec3 q) const { return ellipsoidSdf(o.local(q), r); }
    Box box(double margin) const {
        Box b;
        Vec3 half;
        for (int a = 0; a < 3; ++a) {
            const double x = o.ex[a] * r.x, y = o.ey[a] * r.y, z = o.ez[a] * r.z;
            half[a] = std::sqrt(x * x + y * y + z * z) + margin;
        }
        b.lo = o.c - half;
        b.hi = o.c + half;
        return b;
    }
};

Ellipsoid ellipsoid(Vec3 c, Vec3 r, Vec3 axis = {0, 0, 1}, Vec3 hint = {1, 0, 0});

// What a tube is made of; the meaning of the numbers depends on the tube set.
struct TubeInfo {
    std::uint8_t structure = 0;
    std::uint8_t kind = 0;
    std::uint8_t content = 0;
    float hu = 0;
    float gas = 0;   // gas level (absolute y) or gas fraction of the lumen
    float wall = 0;  // wall thickness
};

struct TubeHit {
    double sdf = kFar;
    std::uint32_t tube = 0;
    Vec3 axis;          // closest point on the centre line
    double radius = 0;  // radius there
};

// Tapered capsules grouped into tubes, with a uniform grid so that a query only visits the
// few segments near the point. Distances are exact up to `margin` outside a tube.
class TubeSet {
public:
    explicit TubeSet(double margin = 2) : margin_(margin) {}

    std::uint32_t addTube(TubeInfo info) {
        infos_.push_back(info);
        return std::uint32_t(infos_.size() - 1);
    }
    void addSegment(std::uint32_t tube, Vec3 a, Vec3 b, double ra, double rb) {
        Segment s;
        s.a = a;
        s.ba = b - a;
        const double len2 = dot(s.ba, s.ba);
        s.invLen2 = len2 > 1e-12 ? 1 / len2 : 0;
        s.ra = ra;
        s.rb = rb;
        s.tube = tube;
        const double r = std::max(ra, rb) + margin_;
        s.box.add(a, r);
        s.box.add(b, r);
        segs_.push_back(s);
    }
    void addPath(std::uint32_t tube, const std::vector<Vec3>& pts, const std::vector<double>& radii) {
        for (std::size_t i = 0; i + 1 < pts.size(); ++i) addSegment(tube, pts[i], pts[i + 1], radii[i], radii[i + 1]);
    }
    const TubeInfo& info(std::uint32_t tube) const { return infos_[tube]; }

    void index(double cellMm) {
        Box all;
        for (const Segment& s : segs_) {
            all.add(s.box.lo, 0);
            all.add(s.box.hi, 0);
        }
        cells_.clear();
        ids_.clear();
        if (segs_.empty()) return;
        lo_ = all.lo;
        inv_ = 1 / cellMm;
        for (int a = 0; a < 3; ++a) n_[a] = std::max(1, int(std::ceil((all.hi[a] - all.lo[a]) * inv_)));
        std::vector<std::vector<std::uint32_t>> lists(std::size_t(n_[0]) * n_[1] * n_[2]);
        for (std::uint32_t id = 0; id < segs_.size(); ++id) {
            std::array<int, 3> c0{}, c1{};
            for (int a = 0; a < 3; ++a) {
                c0[a] = cellOf(segs_[id].box.lo[a], a);
                c1[a] = cellOf(segs_[id].box.hi[a], a);
            }
            for (int k = c0[2]; k <= c1[2]; ++k)
                for (int j = c0[1]; j <= c1[1]; ++j)
                    for (int i = c0[0]; i <= c1[0]; ++i) lists[(std::size_t(k) * n_[1] + j) * n_[0] + i].push_back(id);
        }
        cells_.assign(lists.size() + 1, 0);
        for (std::size_t c = 0; c < lists.size(); ++c) cells_[c + 1] = cells_[c] + std::uint32_t(lists[c].size());
        ids_.reserve(cells_.back());
        for (const auto& l : lists) ids_.insert(ids_.end(), l.begin(), l.end());
    }

    TubeHit nearest(Vec3 q) const {
        TubeHit hit;
        if (cells_.empty()) return hit;
        std::array<int, 3> c{};
        for (int a = 0; a < 3; ++a) {
            const double t = (q[a] - lo_[a]) * inv_;
            if (t < 0 || t >= n_[a]) return hit;
            c[a] = int(t);
        }
        const std::size_t cell = (std::size_t(c[2]) * n_[1] + c[1]) * n_[0] + c[0];
        for (std::uint32_t k = cells_[cell]; k < cells_[cell + 1]; ++k) {
            const Segment& s = segs_[ids_[k]];
            if (!s.box.contains(q)) continue;
            const Vec3 pa = q - s.a;
            const double t = std::clamp(dot(pa, s.ba) * s.invLen2, 0.0, 1.0);
            const Vec3 v = pa - t * s.ba;
            const double r = s.ra + t * (s.rb - s.ra);
            const double d = std::sqrt(dot(v, v)) - r;
            if (d < hit.sdf) hit = {d, s.tube, s.a + t * s.ba, r};
        }
        return hit;
    }

private:
    struct Segment {
        Vec3 a, ba;
        double invLen2 = 0, ra = 0, rb = 0;
        Box box;
        std::uint32_t tube = 0;
    };
    int cellOf(double v, int a) const { return std::clamp(int((v - lo_[a]) * inv_), 0, n_[a] - 1); }

    double margin_;
    std::vector<TubeInfo> infos_;
    std::vector<Segment> segs_;
    Vec3 lo_;
    double inv_ = 1;
    std::array<int, 3> n_{0, 0, 0};
    std::vector<std::uint32_t> cells_, ids_;
};

}  // namespace cbr::phantom_detail
