// Vertebral column, pelvis and the bony tubes (skeleton.h).
#include "phantom/skeleton.h"

#include <algorithm>
#include <cmath>

#include "phantom/anatomy.h"

namespace cbr::phantom_detail {

Spine buildSpine(const Patient& p) {
    Rng rng(hashTag(p.seed, "spine"));
    Spine s;
    const double hs = p.hs, ws = p.ws;
    double cursor = (-33.5 + rng.jitter(4, 8)) * hs;
    s.sacrumTop = cursor - 10 * hs;
    // (thoracic, number, body height, disc above) from L5 up to T1.
    struct Spec { bool thoracic; int number; double height, disc; };
    std::vector<Spec> specs;
    for (int n = 5; n >= 1; --n) specs.push_back({false, n, n == 1 ? 26.0 : 27.0, n == 1 ? 8.5 : 10.0});
    for (int n = 12; n >= 1; --n) {
        const double h = n >= 11 ? 24.5 - (12 - n) * 1.5 : 22 - (10 - n) * 0.5;
        specs.push_back({true, n, h, n >= 11 ? 7.0 : 5.5});
    }
    for (const Spec& spec : specs) {
        Vertebra v;
        v.thoracic = spec.thoracic;
        v.number = spec.number;
        const double hj = rng.jitter(0.03, 0.06);
        const double dj = rng.jitter(0.1, 0.2);
        const double h = spec.height * hs * (1 + hj);
        const double d = spec.disc * hs * (1 + dj);
        const double discBelow = s.levels.empty() ? 10 * hs : s.levels.back().nextLow - s.levels.back().zHigh;
        v.zLow = cursor;
        v.zHigh = cursor + h;
        v.nextLow = v.zHigh + d;
        v.archLow = v.zLow - 0.5 * discBelow;
        v.archHigh = v.zHigh - 0.3 * h;
        s.levels.push_back(v);
        cursor = v.nextLow;
    }
    const double lordosis = rng.range(4, 14), kyphosis = rng.range(5, 16), scoliosis = rng.jitter(3, 6);
    std::vector<std::array<double, 2>> xs, ys;
    for (double z = -400; z <= 600; z += 20) {
        const double zs = z / hs;
        double y = 27 * ws - lordosis * std::max(0.0, 1 - ((zs - 40) / 140) * ((zs - 40) / 140));
        if (zs > 180) y += kyphosis * ((zs - 180) / 100) * ((zs - 180) / 100);
        if (z < s.sacrumTop) {
            const double dz = s.sacrumTop - z;
            y = 27 * ws - lordosis * 0.6 + 0.3 * dz + 0.0012 * dz * dz;
        }
        const double t = std::clamp((zs - 120) / 300, -1.0, 1.0);
        xs.push_back({z, scoliosis * 2.6 * t * (1 - t * t)});
        ys.push_back({z, y});
    }
    s.x = ZTable(xs);
    s.y = ZTable(ys);
    s.rx = ZTable({{-40 * hs, 26 * ws}, {90 * hs, 24 * ws}, {160 * hs, 21 * ws}, {250 * hs, 17.5 * ws},
                   {330 * hs, 15.5 * ws}, {450 * hs, 14 * ws}});
    s.ry = ZTable({{-40 * hs, 18 * ws}, {90 * hs, 17.5 * ws}, {160 * hs, 15.5 * ws}, {250 * hs, 14.5 * ws},
                   {330 * hs, 13.5 * ws}, {450 * hs, 12.5 * ws}});
    s.canalRx = ZTable({{-60 * hs, 13}, {90 * hs, 11.5}, {160 * hs, 9.5}, {450 * hs, 8}});
    s.canalRy = ZTable({{-60 * hs, 6}, {90 * hs, 8.5}, {160 * hs, 8}, {450 * hs, 7.5}});
    s.sacrumLength = rng.range(105, 130) * hs;
    s.cortex = rng.range(1.8, 2.8);
    return s;
}

Pelvis buildPelvis(const Patient& p) {
    Rng rng(hashTag(p.seed, "pelvis"));
    const double ws = p.ws, hs = p.hs;
    Pelvis pel;
    const double top = (12 + rng.jitter(6, 12)) * hs;
    for (int i = 0; i < 2; ++i) {
        IliacWing& w = pel.wings[i];
        w.side = i == 0 ? -1 : 1;
        const double flare = 1 + rng.jitter(0.05, 0.1);
        w.crestTop = top + rng.jitter(2, 4);
        w.cx = ZTable({{-150 * hs, 72 * ws}, {-100 * hs, 66 * ws}, {top, 60 * ws}});
        w.cy = ZTable({{-150 * hs, 0}, {-100 * hs, -2}, {top, -5 * ws}});
        w.ra = ZTable({{-150 * hs, 24 * ws}, {-100 * hs, 36 * ws}, {-40 * hs, 50 * ws * flare}, {top, 53 * ws * flare}});
        w.rb = ZTable({{-150 * hs, 24 * ws}, {-100 * hs, 36 * ws}, {-40 * hs, 47 * ws}, {top, 48 * ws}});
        w.psi0 = ZTable({{-150 * hs, 1.0}, {-110 * hs, 0.5}, {-90 * hs, -0.2}, {top, -0.26}});
        w.psi1 = ZTable({{-150 * hs, 2.0}, {-60 * hs, 1.9}, {-30 * hs, 2.05}, {top, 2.05}});
        w.thin = rng.range(2.0, 3.2);
        w.hs = hs;
    }
    for (int i = 0; i < 2; ++i) {
        const double s = i == 0 ? -1 : 1;
        pel.femoralHeads[i] = {{s * 88 * ws, -5 * ws, -168 * hs}, 23 * ws};
    }
    pel.iliacusDepth = rng.range(12, 20) * p.muscularity;
    return pel;
}

void addVertebralProcesses(Anatomy& a) {
    const Spine& s = a.spine;
    const std::uint32_t tube = a.bones.addTube(TubeInfo{kBone, kBoneTube});
    Rng rng(hashTag(a.patient.seed, "processes"));
    for (const Vertebra& v : s.levels) {
        const double zc = 0.5 * (v.zLow + v.zHigh), h = v.zHigh - v.zLow;
        const double x = s.x(zc), cy = s.canalY(zc), cry = s.canalRy(zc), crx = s.canalRx(zc);
        const double length = (v.thoracic ? 36 : 30) * a.patient.ws + rng.jitter(2, 4);
        const double drop = v.thoracic ? 22 * a.patient.hs : 5;
        const double zs = zc - 0.15 * h;
        for (double dz : {-h * 0.18, h * 0.18}) {
            a.bones.addSegment(tube, {x, cy + cry + 3, zs + dz}, {x, cy + cry + length, zs + dz - drop}, 4.2, 3.5);
            if (v.thoracic) break;
        }
        const double span = v.thoracic ? s.rx(zc) + 16 : s.rx(zc) + (v.number == 3 ? 22 : 17);
        for (double side : {-1.0, 1.0}) {
            const Vec3 root{x + side * (crx + 3), cy - 2, zc};
            const Vec3 tip = v.thoracic ? Vec3{x + side * span, cy + 9, zc + 3} : Vec3{x + side * span, cy - 7, zc + 2};
            for (double dz : {-3.0, 3.0}) {
                a.bones.addSegment(tube, root + Vec3{0, 0, dz}, tip + Vec3{0, 0, dz}, 4.5, v.thoracic ? 4.5 : 3.2);
                if (v.thoracic) break;
            }
        }
    }
}

namespace {

// Rib centre line: from the head beside the vertebral body past the transverse process,
// then round the inside of the wall, falling by `fall` towards its front end.
struct RibPath {
    std::vector<Vec3> pts;
    std::vector<double> radii;
};

RibPath ribPath(const Anatomy& a, const Vertebra& v, double side, double thetaEnd, double fall, double radius) {
    const Spine& s = a.spine;
    const double zc = 0.5 * (v.zLow + v.zHigh);
    const bool floating = v.number >= 11;
    RibPath rib{{{s.x(zc) + side * s.rx(zc) * 0.8, s.y(zc) + s.ry(zc) * 0.3, zc + 3},
                 {s.x(zc) + side * (s.rx(zc) + 15), s.canalY(zc) + 5, zc - 1}},
                {radius * 0.8, radius}};
    constexpr double kAngle = 0.8;  // the rib angle, measured from the posterior midline
    constexpr int kSteps = 12;
    for (int i = 0; i <= kSteps; ++i) {
        const double f = double(i) / kSteps;
        const double theta = lerp(kAngle, thetaEnd, f);
        const double z = zc - 4 - fall * (f > 0 ? detExp(1.4 * detLog(f)) : 0.0);
        const SinCos sc = detSinCos(theta);
        const double inset = std::min(13.0, 0.45 * muscleThickness(a.torso, side * sc.s, sc.c, z) + 2);
        rib.pts.push_back(framePoint(a.torso, a.noise, side, theta, z, inset));
        rib.radii.push_back(floating ? lerp(radius, 2.5, f * f) : radius);
    }
    return rib;
}

// Costal cartilage continues a rib towards the front and rises to the sternum (ribs 5-7)
// or to the costal arch (ribs 8-10).
void addCostalCartilage(Anatomy& a, std::uint32_t tube, int n, double side, double thetaEnd, Vec3 ribEnd, double radius) {
    const double rise = (n <= 7 ? 30 : 26) * a.patient.hs;
    const double thetaCart = n <= 7 ? 3.05 : std::min(3.0, thetaEnd + 0.5);
    std::vector<Vec3> pts{ribEnd};
    std::vector<double> radii{radius};
    for (int i = 1; i <= 5; ++i) {
        const double f = i / 5.0;
        pts.push_back(framePoint(a.torso, a.noise, side, lerp(thetaEnd, thetaCart, f), ribEnd.z + rise * f, 10));
        radii.push_back(lerp(radius, 4.2, f));
    }
    a.bones.addPath(tube, pts, radii);
}

// Xiphoid and sternum body, just inside the anterior wall: a plate of three tubes.
void addSternum(Anatomy& a, std::uint32_t tube) {
    const double zx = a.diaphragm.right.z - 12;
    std::vector<Vec3> mid;
    for (double z = zx; z <= zx + 200; z += 20) mid.push_back(framePoint(a.torso, a.noise, 1, kPi, z, 12));
    for (double dx : {-10.0, 0.0, 10.0}) {
        std::vector<Vec3> pts;
        std::vector<double> radii;
        for (std::size_t i = 0; i < mid.size(); ++i) {
            const bool xiphoid = i == 0;
            pts.push_back(mid[i] + Vec3{dx * (xiphoid ? 0.1 : 1.0), 0, 0});
            radii.push_back(xiphoid ? 4 : 6);
        }
        a.bones.addPath(tube, pts, radii);
    }
}

}  // namespace

void addRibs(Anatomy& a) {
    Rng rng(hashTag(a.patient.seed, "ribs"));
    const std::uint32_t rib = a.bones.addTube(TubeInfo{kBone, kBoneTube});
    const std::uint32_t cart = a.bones.addTube(TubeInfo{kCostalCartilage, kCartilageTube});
    // Per rib number: where its bony part ends (angle from the posterior midline) and how far
    // it falls from head to front end.
    const std::array<double, 13> endAngle{0, 0, 0, 0, 0, 2.8, 2.75, 2.65, 2.45, 2.25, 2.05, 1.65, 1.15};
    const std::array<double, 13> drop{0, 0, 0, 0, 0, 90, 92, 88, 85, 80, 72, 55, 35};
    for (const Vertebra& v : a.spine.levels) {
        if (!v.thoracic || v.number < 5) continue;
        const int n = v.number;
        for (double side : {-1.0, 1.0}) {
            const double thetaEnd = endAngle[n] + rng.jitter(0.05, 0.1);
            const double fall = drop[n] * a.patient.hs * (1 + rng.jitter(0.06, 0.12));
            const double radius = n >= 11 ? 4.0 : 4.6;
            const RibPath path = ribPath(a, v, side, thetaEnd, fall, radius);
            // Ribs are flat bars, taller than thick: two stacked tubes.
            for (double dz : {-2.5, 2.5}) {
                std::vector<Vec3> shifted = path.pts;
                for (Vec3& p : shifted) p.z += dz;
                a.bones.addPath(rib, shifted, path.radii);
            }
            if (n <= 10) addCostalCartilage(a, cart, n, side, thetaEnd, path.pts.back(), radius);
        }
    }
    addSternum(a, rib);
}

void addPelvicRami(Anatomy& a) {
    const Scale S{a.patient.ws, a.patient.hs};
    const std::uint32_t tube = a.bones.addTube(TubeInfo{kBone, kBoneTube});
    for (double s : {-1.0, 1.0}) {
        a.bones.addPath(tube, {S(s * 72, -18, -158), S(s * 40, -50, -178), S(s * 8, -62, -186)}, {13, 9, 8});
        a.bones.addPath(tube, {S(s * 80, 10, -170), S(s * 62, 30, -200), S(s * 50, 25, -225)}, {15, 14, 12});
        a.bones.addPath(tube, {S(s * 88, -5, -168), S(s * 112, 4, -188), S(s * 122, 8, -200)}, {15, 16, 18});
    }
}

}  // namespace cbr::phantom_detail
