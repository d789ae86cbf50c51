// Placing the diaphragm and the solid organs (organs.h).
#include "phantom/organs.h"

#include <algorithm>

#include "phantom/anatomy.h"
#include "phantom/tissue_classifier.h"

namespace cbr::phantom_detail {

Diaphragm buildDiaphragm(const Patient& p) {
    Rng rng(hashTag(p.seed, "diaphragm"));
    const double ws = p.ws, hs = p.hs;
    const double zr = 245 * hs + rng.jitter(10, 20);
    const double leftDrop = rng.range(5, 25);
    Diaphragm d;
    d.right = {-65 * ws, 0, zr, 82 * ws, 150 * ws, 62 * ws, 75};
    d.left = {75 * ws, 18 * ws, zr - leftDrop, 80 * ws, 150 * ws, 72 * ws, 75};
    d.central = {5, -30 * ws, zr - 22, 60 * ws, 140 * ws, 80 * ws, 40};
    d.floor = (150 + rng.jitter(6, 12)) * hs;
    d.thickness = rng.range(3.5, 5.5);
    return d;
}

void buildKidneys(Anatomy& a) {
    const Patient& p = a.patient;
    const Scale S{p.ws, p.hs};
    Rng rng(hashTag(p.seed, "kidneys"));
    for (int i = 0; i < 2; ++i) {
        Kidney& k = a.kidneys[i];
        const double s = i == 0 ? -1 : 1;  // right kidney first, lower
        k.structure = i == 0 ? kRightKidney : kLeftKidney;
        const double size = 1 + rng.jitter(0.08, 0.18);
        const Vec3 c = S(s * 78, 36, i == 0 ? 96 : 110) + rng.jitter3(5, 10);
        const Vec3 axis{-s * 0.22, 0.18, 1};
        const Vec3 toHilum{-s * 0.78, -0.62, 0};
        k.o = orientAlong(c, axis, toHilum);
        k.r = Vec3{29, 22, 54} * (size * p.ws);
        k.cortex = rng.range(5, 7.5);
        k.box = Ellipsoid{k.o, k.r}.box(2);
    }
}

void buildSpleen(Anatomy& a) {
    const Patient& p = a.patient;
    const Scale S{p.ws, p.hs};
    Rng rng(hashTag(p.seed, "spleen"));
    const double size = detExp(rng.range(-0.55, 0.55) * kLn2Hi);
    const Vec3 c = S(86, 40, 185) + Vec3{0, -12 * (size - 1), -22 * (size - 1)} + rng.jitter3(5, 10);
    const Vec3 outward = normalized(Vec3{0.8, 0.6, 0});
    const Vec3 along{0, -0.35, 1};
    Spleen& sp = a.spleen;
    sp.body = ellipsoid(c, Vec3{22, 44, 55} * (size * p.ws), along, outward);
    // The hilum: a shallow concavity on the medial (visceral) surface.
    const double thick = 22 * size * p.ws;
    sp.notch = ellipsoid(c - outward * (2.0 * thick), Vec3{1.45 * thick, 30 * size * p.ws, 36 * size * p.ws}, along, outward);
    sp.box = sp.body.box(8);
}

void buildLiver(Anatomy& a) {
    const Patient& p = a.patient;
    const Scale S{p.ws, p.hs};
    Rng rng(hashTag(p.seed, "liver"));
    const double size = 1 + rng.jitter(0.1, 0.2);
    const Vec3 shift = rng.jitter3(5, 10);
    const Vec3 anchor = S(-40, 0, 185);
    auto lobe = [&](Vec3 c, Vec3 r, Vec3 axis, Vec3 hint) {
        const Vec3 cj = anchor + (c - anchor) * size + shift;
        a.liver.lobes.push_back(ellipsoid(cj, r * (size * p.ws), axis, hint));
    };
    const double tilt = rng.jitter(0.1, 0.2);
    lobe(S(-72, 8, 172), {70, 88, 90}, {0, 0, 1}, {1, tilt, 0});
    lobe(S(-15, -48, 190), {48, 46, 46}, {0, 0, 1}, {1, 0, 0});
    lobe(S(42, -48, 200), {58, 30, 32}, {0.25, 0, 1}, {1, 0, 0});
    lobe(S(-18, 22, 175), {20, 20, 32}, {0, 0, 1}, {1, 0, 0});
    Box box;
    for (const Ellipsoid& e : a.liver.lobes) {
        const Box b = e.box(20);
        box.add(b.lo, 0);
        box.add(b.hi, 0);
    }
    a.liver.box = box;
    a.liver.coarseAmp = rng.range(9, 16);
}

void buildSmallOrgans(Anatomy& a) {
    const Patient& p = a.patient;
    const Scale S{p.ws, p.hs};
    Rng rng(hashTag(p.seed, "small-organs"));
    Organ& gb = a.gallbladder;
    gb.present = rng.chance(0.9);
    const double gbSize = rng.range(0.6, 1.3);
    gb.shape = ellipsoid(S(-52, -56, 128) + rng.jitter3(5, 10), Vec3{15, 15, 38} * (gbSize * p.ws), {0.15, -0.6, -0.8});
    gb.box = gb.shape.box(1);
    Organ& bl = a.bladder;
    const double blSize = rng.range(0.5, 1.3);
    bl.shape = ellipsoid(S(0, -42, -165) + Vec3{0, 0, 20 * (blSize - 1)}, Vec3{45, 34, 34} * (blSize * p.ws), {0, 0, 1});
    bl.box = bl.shape.box(1);
    Heart& h = a.heart;
    const double hsz = rng.range(0.9, 1.15) * p.ws;
    const double zc = a.diaphragm.central.z + 42 * hsz;
    h.body = ellipsoid(Vec3{a.spine.x(zc) + 35 * p.ws, -32 * p.ws, zc}, Vec3{44, 38, 64} * hsz, {0.7, -0.45, -0.55}, {1, 1, 0});
    h.septumNormal = normalized(Vec3{0.6, 0.75, -0.1});
    h.box = h.body.box(10);
}

void buildPancreas(Anatomy& a) {
    const Patient& p = a.patient;
    const Scale S{p.ws, p.hs};
    Rng rng(hashTag(p.seed, "pancreas"));
    const double size = 1 + rng.jitter(0.1, 0.2);
    const Vec3 shift = rng.jitter3(4, 8);
    const std::uint32_t tube = a.solids.addTube(TubeInfo{kPancreas, 0});
    std::vector<Vec3> pts;
    for (const Vec3& c : {S(-38, -12, 98), S(-24, -28, 110), S(-5, -38, 116), S(25, -32, 123), S(55, -8, 133),
                          S(80, 18, 145)})
        pts.push_back(c + shift);
    std::vector<double> radii{17, 13, 11, 11, 10, 8.5};
    for (double& r : radii) r *= size;
    a.solids.addPath(tube, pts, radii);
}

void buildLesions(Anatomy& a) {
    const Patient& p = a.patient;
    Rng rng(hashTag(p.seed, "lesions"));
    if (rng.chance(0.45)) return;
    const int count = 1 + rng.below(6);
    for (int i = 0; i < count; ++i) {
        Lesion les;
        les.r = rng.range(4, 22);
        const double r = les.r;
        const auto c = samplePoints(rng, a.liver.box, 1, 400, [&a, r](Vec3 q) { return liverSdf(a, probeAt(a, q)) < -0.6 * r; });
        if (c.empty()) continue;
        les.c = c.front();
        if (rng.chance(0.35)) {
            les.hu = rng.range(3, 15);
        } else {
            les.hu = std::max(10.0, a.hu.liver - rng.range(30, 65));
            les.rimHu = rng.range(0, 25);
        }
        a.liver.lesions.push_back(les);
    }
}

}  // namespace cbr::phantom_detail
