// Major vessels and vessel trees (vessels.h).
#include "phantom/vessels.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "phantom/anatomy.h"
#include "phantom/tissue_classifier.h"

namespace cbr::phantom_detail {
namespace {

// Aorta-like centre: pushed out of the vertebral body along a direction `phi` from anterior
// towards the patient's left, so it clears the bone by `gap`.
Vec3 besideSpine(const Spine& s, double z, double phi, double radius, double gap) {
    const SinCos sc = detSinCos(phi);
    const double dx = sc.s, dy = -sc.c;
    const double rx = s.rx(z), ry = s.ry(z);
    const double er = 1 / std::sqrt((dx / rx) * (dx / rx) + (dy / ry) * (dy / ry));
    const double r = er + radius + gap;
    return {s.x(z) + r * dx, s.y(z) + r * dy, z};
}

TubeInfo vesselInfo(std::uint8_t structure, VesselKind kind, double hu) {
    return {structure, kind, kContentFluid, float(hu), 0, 0};
}

// The aorta's centre line: descending thoracic aorta left of the spine, abdominal aorta
// left-anterior of it, ending at the bifurcation.
struct Aorta {
    std::vector<Vec3> centre;
    std::vector<double> radius;
    // Centre and radius at height z (clamped to the ends).
    std::pair<Vec3, double> at(double z) const {
        for (std::size_t i = 0; i + 1 < centre.size(); ++i)
            if (z <= centre[i].z && z >= centre[i + 1].z) {
                const double t = (centre[i].z - z) / (centre[i].z - centre[i + 1].z);
                return {centre[i] + (centre[i + 1] - centre[i]) * t, lerp(radius[i], radius[i + 1], t)};
            }
        return {centre.back(), radius.back()};
    }
};

Aorta buildAorta(const Anatomy& a, Rng& rng) {
    const Patient& p = a.patient;
    const double scale = (1 + rng.jitter(0.05, 0.08)) * std::sqrt(p.ws);
    struct Ctrl { double z, phi, r, gap; };
    const std::vector<Ctrl> ctrl{{480, 1.1, 13.5, 3}, {380, 1.05, 13.2, 3}, {290, 0.95, 12.8, 3}, {210, 0.65, 12.2, 3},
                                 {160, 0.45, 11.8, 2}, {120, 0.4, 11.5, 2}, {70, 0.4, 11, 2}, {30, 0.3, 10.8, 2}};
    Aorta ao;
    for (const Ctrl& c : ctrl) {
        const Vec3 wobble = rng.jitter3(1.5, 3);
        ao.centre.push_back(besideSpine(a.spine, c.z * p.hs, c.phi, c.r * scale, c.gap) + Vec3{wobble.x, wobble.y, 0});
        ao.radius.push_back(c.r * scale);
    }
    return ao;
}

// Iliac, coeliac, mesenteric, renal and lumbar arteries.
void addArterialBranches(Anatomy& a, const Aorta& ao, std::uint32_t artery, Rng& rng) {
    const Patient& p = a.patient;
    const Spine& s = a.spine;
    const Scale S{p.ws, p.hs};
    const Vec3 end = ao.centre.back();
    const double rEnd = ao.radius.back();
    const Vec3 bif = end + Vec3{-4, 0, -12 * p.hs};
    a.vessels.addSegment(artery, end, bif, rEnd, rEnd * 0.95);
    for (double side : {-1.0, 1.0}) {
        const Vec3 ci = Vec3{side * 28 * p.ws, s.front(-40 * p.hs) - 8, -40 * p.hs};
        a.vessels.addSegment(artery, bif, ci, rEnd * 0.7, 6.5);
        a.vessels.addPath(artery, {ci, S(side * 40, -12, -85), S(side * 52, -32, -130), S(side * 64, -48, -178)},
                          {6.5, 5.5, 5.2, 5});
        a.vessels.addPath(artery, {ci, S(side * 42, 30, -85), S(side * 48, 45, -120)}, {5, 4, 3.2});
    }
    const auto [celiacRoot, celiacR] = ao.at(142 * p.hs);
    const Vec3 celiac = celiacRoot + Vec3{-2, -celiacR - 12, 4};
    a.vessels.addSegment(artery, celiacRoot, celiac, 4, 3.8);
    const Vec3 hepaticMid = S(-25, -40, 148);
    a.hepaticArteryEnd = S(-55, -15, 160);
    a.vessels.addPath(artery, {celiac, hepaticMid, S(-45, -28, 152), a.hepaticArteryEnd}, {3.5, 3.2, 3, 2.6});
    a.vessels.addPath(artery, {hepaticMid, S(-32, -38, 125), S(-36, -34, 100)}, {2.4, 2.2, 2});  // gastroduodenal
    a.vessels.addPath(artery, {celiac, S(10, -36, 165), S(25, -30, 182)}, {2.4, 2.2, 2});        // left gastric
    std::vector<Vec3> splenic{celiac};
    for (int i = 1; i <= 5; ++i) {
        const double t = i / 5.0;
        const Vec3 w = rng.jitter3(4, 7);
        splenic.push_back(Vec3{lerp(celiac.x, 82 * p.ws, t), lerp(celiac.y, 30 * p.ws, t), lerp(celiac.z, 160 * p.hs, t)} + w);
    }
    a.vessels.addPath(artery, splenic, {3.5, 3.3, 3.2, 3.1, 3, 2.8});
    const auto [smaRoot, smaR] = ao.at(125 * p.hs);
    const Vec3 sma1 = smaRoot + Vec3{-3, -smaR - 14, -10 * p.hs};
    a.smaPath = {smaRoot, sma1, Vec3{sma1.x - 4, s.front(70 * p.hs) - 58, 65 * p.hs},
                 Vec3{sma1.x - 14, s.front(10 * p.hs) - 55, 5 * p.hs}};
    a.vessels.addPath(artery, a.smaPath, {4.5, 4.2, 3.6, 3});
    const auto [imaRoot, imaR] = ao.at(55 * p.hs);
    a.vessels.addPath(artery, {imaRoot + Vec3{imaR * 0.5, -imaR * 0.8, 0}, S(24, -18, 20), S(30, -10, -30), S(15, 0, -80)},
                      {2.6, 2.4, 2.2, 2});
    for (const Kidney& k : a.kidneys) {
        const auto [root, r] = ao.at(k.hilum().z + 6);
        const double side = k.structure == kLeftKidney ? 1 : -1;
        const Vec3 start = root + Vec3{side * r * 0.8, 0, 0};
        // The right renal artery passes behind the vena cava.
        const Vec3 mid = side < 0 ? Vec3{s.x(start.z) - 28 * p.ws, s.front(start.z) + 2, start.z} : (start + k.hilum()) * 0.5;
        a.vessels.addPath(artery, {start, mid, k.hilum()}, {3.6, 3.3, 3});
    }
    // Lumbar arteries wind round the vertebral bodies into the back muscles.
    for (const Vertebra& v : s.levels) {
        if (v.thoracic || v.number == 5) continue;
        const double z = 0.5 * (v.zLow + v.zHigh);
        for (double side : {-1.0, 1.0})
            a.vessels.addPath(artery, {ao.at(z).first, besideSpine(s, z, side * 1.6, 1.6, 1), besideSpine(s, z, side * 2.4, 1.6, 2)},
                              {1.8, 1.6, 1.5});
    }
}

// Inferior vena cava right of the aorta, with the iliac and renal veins; the left renal vein
// crosses between the aorta and the superior mesenteric artery.
void addVenaCava(Anatomy& a, const Aorta& ao, Rng& rng) {
    const Patient& p = a.patient;
    const Spine& s = a.spine;
    const Scale S{p.ws, p.hs};
    const std::uint32_t ivcLow = a.vessels.addTube(vesselInfo(kVenous, kVesselPlain, a.hu.ivcLow));
    const std::uint32_t ivcHigh = a.vessels.addTube(vesselInfo(kVenous, kVesselPlain, a.hu.ivcHigh));
    const std::uint32_t renal = a.vessels.addTube(vesselInfo(kVenous, kVesselPlain, a.hu.renalVein));
    const double vr = (1 + rng.jitter(0.08, 0.15)) * p.ws;
    const double zRenal = a.kidneys[0].hilum().z + 4;
    std::vector<Vec3> low, high;
    for (double z : {-5.0, 40.0, 80.0}) low.push_back(besideSpine(s, z * p.hs, -0.55, 11 * vr, 3));
    low.push_back(besideSpine(s, zRenal, -0.6, 11.5 * vr, 3));
    for (double z : {150.0, 200.0}) high.push_back(besideSpine(s, z * p.hs, -0.5, 12 * vr, 9 + 0.1 * (z - 150)));
    const double zTop = a.diaphragm.right.z + 10;
    high.insert(high.begin(), low.back());
    high.push_back(besideSpine(s, zTop, -0.35, 12 * vr, 16));
    high.push_back(Vec3{high.back().x + 8, high.back().y - 25, zTop + 25});
    a.vessels.addPath(ivcLow, low, std::vector<double>(low.size(), 11 * vr));
    a.vessels.addPath(ivcHigh, high, std::vector<double>(high.size(), 12 * vr));
    for (double side : {-1.0, 1.0}) {
        const Vec3 ci = Vec3{side * 30 * p.ws, s.front(-45 * p.hs) - 2, -45 * p.hs};
        a.vessels.addPath(ivcLow, {low.front(), ci, S(side * 45, -2, -85), S(side * 55, -22, -130), S(side * 66, -40, -178)},
                          {10 * vr, 8.5, 7.5, 7, 6.5});
    }
    for (const Kidney& k : a.kidneys) {
        const bool left = k.structure == kLeftKidney;
        const Vec3 join = low.back() + Vec3{0, 0, left ? 2.0 : -4.0};
        std::vector<Vec3> path{k.hilum()};
        if (left) {
            const auto [c, r] = ao.at(join.z);
            path.push_back(Vec3{c.x + r + 6, c.y - r - 2, join.z});
            path.push_back(Vec3{c.x, c.y - r - 6, join.z});
        }
        path.push_back(join);
        a.vessels.addPath(renal, path, std::vector<double>(path.size(), 5));
    }
}

}  // namespace

void buildMajorVessels(Anatomy& a) {
    Rng rng(hashTag(a.patient.seed, "vessels"));
    const Aorta ao = buildAorta(a, rng);
    const std::uint32_t artery = a.vessels.addTube(vesselInfo(kArtery, kVesselPlain, a.hu.aorta));
    a.vessels.addPath(artery, ao.centre, ao.radius);
    addArterialBranches(a, ao, artery, rng);
    addVenaCava(a, ao, rng);
}

namespace {

struct TreeShape {
    double narrowing = 0.79;  // child / parent radius; 0.79 is Murray's law for two equal children
    double reach = 0.5;       // how far towards its group's centroid a branch runs before splitting
    double minRadius = 1.4;
};

// Grows a vessel tree from `root` into `targets` by recursive median splits: each branch runs
// part of the way to its group's centroid, then splits in two and narrows.
void growTree(TubeSet& set, std::uint32_t tube, Vec3 root, double radius, std::vector<Vec3> targets,
              const TreeShape& shape, Rng& rng) {
    if (targets.empty()) return;
    if (targets.size() == 1 || radius < shape.minRadius) {
        for (const Vec3& t : targets) set.addSegment(tube, root, t, radius, std::max(0.8, radius * 0.7));
        return;
    }
    Vec3 c;
    for (const Vec3& t : targets) c = c + t;
    c = c * (1.0 / double(targets.size()));
    const Vec3 w = rng.jitter3(2, 4);
    const Vec3 branch = root + (c - root) * shape.reach + w;
    set.addSegment(tube, root, branch, radius, radius * 0.95);
    Vec3 lo{kFar, kFar, kFar}, hi{-kFar, -kFar, -kFar};
    for (const Vec3& t : targets)
        for (int ax = 0; ax < 3; ++ax) {
            lo[ax] = std::min(lo[ax], t[ax]);
            hi[ax] = std::max(hi[ax], t[ax]);
        }
    int axis = 0;
    for (int ax = 1; ax < 3; ++ax)
        if (hi[ax] - lo[ax] > hi[axis] - lo[axis]) axis = ax;
    // A total order, so every standard library sorts the same way.
    std::sort(targets.begin(), targets.end(), [axis](const Vec3& u, const Vec3& v) {
        return std::array<double, 4>{u[axis], u.x, u.y, u.z} < std::array<double, 4>{v[axis], v.x, v.y, v.z};
    });
    const std::size_t half = targets.size() / 2;
    const double child = radius * shape.narrowing;
    growTree(set, tube, branch, child, std::vector<Vec3>(targets.begin(), targets.begin() + half), shape, rng);
    growTree(set, tube, branch, child, std::vector<Vec3>(targets.begin() + half, targets.end()), shape, rng);
}

}  // namespace

void buildLiverVessels(Anatomy& a) {
    const Patient& p = a.patient;
    const Scale S{p.ws, p.hs};
    Rng rng(hashTag(p.seed, "liver-vessels"));
    auto deepInLiver = [&](double depth) {
        return [&a, depth](Vec3 q) { return liverSdf(a, probeAt(a, q)) < -depth; };
    };
    // Extrahepatic portal system: splenic vein and SMV join behind the pancreatic neck.
    const std::uint32_t portal = a.vessels.addTube(vesselInfo(kPortal, kVesselPlain, a.hu.portal));
    const Vec3 confluence = S(-12, -22, 112);
    const Vec3 porta = S(-50, -18, 150) + rng.jitter3(3, 6);
    a.vessels.addPath(portal, {confluence, S(-30, -22, 130), porta}, {7.5, 7.5, 7.5});
    a.vessels.addPath(portal, {confluence, S(20, -18, 120), S(55, 5, 132), S(78, 25, 150)}, {5.5, 5.2, 5, 4.8});
    a.smvPath = {confluence, S(-8, -40, 90), S(-12, -48, 40), S(-20, -45, 0)};
    a.vessels.addPath(portal, a.smvPath, {6, 5.5, 4.5, 3.5});

    const std::uint32_t inPortal = a.vessels.addTube(vesselInfo(kPortal, kVesselInLiver, a.hu.portal));
    const std::uint32_t inHepatic = a.vessels.addTube(vesselInfo(kVenous, kVesselInLiver, a.hu.hepaticVein));
    const std::vector<Vec3> portalTargets = samplePoints(rng, a.liver.box, 48, 6000, deepInLiver(12));
    std::vector<Vec3> right, left;
    for (const Vec3& t : portalTargets) (t.x < porta.x + 25 ? right : left).push_back(t);
    const TreeShape liverTree;
    growTree(a.vessels, inPortal, porta, 6.5, right, liverTree, rng);
    growTree(a.vessels, inPortal, porta, 5.5, left, liverTree, rng);
    // The hepatic artery branches run with the portal branches, much thinner.
    const std::uint32_t inArtery = a.vessels.addTube(vesselInfo(kArtery, kVesselInLiver, a.hu.aorta * 0.9));
    const std::vector<Vec3> arteryTargets = samplePoints(rng, a.liver.box, 16, 3000, deepInLiver(12));
    growTree(a.vessels, inArtery, a.hepaticArteryEnd, 2.4, arteryTargets, TreeShape{0.85, 0.5, 1.2}, rng);

    // Hepatic veins converge on the IVC just below the diaphragm.
    const Vec3 ivcTop = besideSpine(a.spine, a.diaphragm.right.z - 15, -0.4, 12 * p.ws, 14);
    const std::vector<Vec3> hepaticTargets = samplePoints(rng, a.liver.box, 36, 6000, deepInLiver(10));
    std::array<std::vector<Vec3>, 3> groups;
    for (const Vec3& t : hepaticTargets) groups[t.x < -60 * p.ws ? 0 : (t.x < -10 * p.ws ? 1 : 2)].push_back(t);
    for (const auto& g : groups) growTree(a.vessels, inHepatic, ivcTop, 6, g, liverTree, rng);
}

void buildLungVessels(Anatomy& a) {
    const Patient& p = a.patient;
    Rng rng(hashTag(p.seed, "lung-vessels"));
    const std::uint32_t tube = a.lungVessels.addTube(TubeInfo{kLeftLung, 0});
    const double zMin = a.diaphragm.floor, zMax = std::max(p.zHi, zMin + 40);
    if (p.zHi < zMin) return;
    for (double side : {-1.0, 1.0}) {
        Box box;
        box.lo = {side < 0 ? -170 * p.ws : 0, -120 * p.ws, zMin};
        box.hi = {side < 0 ? 0 : 170 * p.ws, 120 * p.ws, zMax};
        const auto targets = samplePoints(rng, box, 420, 16000, [&a, side](Vec3 q) {
            const Probe pr = probeAt(a, q);
            const auto s = lungSide(a, pr, heartSdf(a, pr));
            return s && ((*s == kLeftLung) == (side > 0));
        });
        const double zh = std::max(zMax + 40, 330 * p.hs);
        const Vec3 hilum{side * 45 * p.ws, a.spine.front(zh) - 5, zh};
        growTree(a.lungVessels, tube, hilum, 8, targets, TreeShape{0.87, 0.6, 1.2}, rng);
    }
}

void buildMesentery(Anatomy& a) {
    const Patient& p = a.patient;
    Rng rng(hashTag(p.seed, "mesentery"));
    const std::uint32_t artery = a.mesentery.addTube(vesselInfo(kArtery, kVesselPlain, a.hu.aorta * 0.85));
    const std::uint32_t vein = a.mesentery.addTube(vesselInfo(kPortal, kVesselPlain, a.hu.portal * 0.9));
    auto inFat = [&a](Vec3 q) { return structureAt(a, q) == kFat || structureAt(a, q) == kBowel; };
    for (const auto& [path, tube] : {std::pair{a.smaPath, artery}, std::pair{a.smvPath, vein}}) {
        for (int b = 0; b < 9; ++b) {
            const double t = 1.0 + 2.0 * (b + 0.5) / 9;  // along the last two segments of the path
            const std::size_t i = std::min<std::size_t>(path.size() - 2, std::size_t(t));
            const Vec3 root = path[i] + (path[i + 1] - path[i]) * (t - double(i));
            Box box;
            box.lo = {-110 * p.ws, -95 * p.ws, root.z - 70 * p.hs};
            box.hi = {110 * p.ws, 15 * p.ws, root.z + 15 * p.hs};
            const auto targets = samplePoints(rng, box, 6, 300, inFat);
            growTree(a.mesentery, tube, root, 2.3, targets, TreeShape{0.82, 0.55, 1.0}, rng);
        }
    }
}

}  // namespace cbr::phantom_detail
