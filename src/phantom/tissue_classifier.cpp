// Classifying a point of the anatomy into a structure and its CT value (tissue_classifier.h).
#include "phantom/tissue_classifier.h"

#include <algorithm>
#include <cmath>

#include "phantom/anatomy.h"

namespace cbr::phantom_detail {
namespace {

double texture(const Anatomy& a, Vec3 q, int c) { return a.noise.fine(q + channel(c)); }
double shade(const Anatomy& a, Vec3 q, double mean, double amp, int c) { return mean + amp * texture(a, q, c); }
Voxel fatVoxel(const Anatomy& a, Vec3 q) {
    return {kFat, a.hu.fat + 14 * texture(a, q, 3)};
}
Voxel muscleVoxel(const Anatomy& a, Vec3 q, std::uint8_t s = kMuscle) { return {s, shade(a, q, a.hu.muscle, 9, 4)}; }

// Cortical shell and cancellous core of a bone, from the depth below its surface.
Voxel boneByDepth(const Anatomy& a, Vec3 q, double depth, double cortex) {
    if (depth < cortex) return {kBone, a.hu.cortex * (0.85 + 0.15 * texture(a, q, 5))};
    return {kBone, a.hu.cancellous + 45 * texture(a, q, 6) + 20 * a.noise.detail(q + channel(6))};
}

// --- skeleton ---------------------------------------------------------------------------

std::optional<Voxel> vertebraAt(const Anatomy& a, Vec3 q) {
    const Spine& s = a.spine;
    if (q.z < s.levels.front().archLow || q.z > s.levels.back().nextLow) return std::nullopt;
    const double bx = q.x - s.x(q.z), by = q.y - s.y(q.z);
    const double rx = s.rx(q.z), ry = s.ry(q.z);
    if (std::abs(bx) > rx + 16 || by < -ry - 4 || by > ry + 2 * s.canalRy(q.z) + 12) return std::nullopt;
    auto it = std::upper_bound(s.levels.begin(), s.levels.end(), q.z,
                               [](double z, const Vertebra& v) { return z < v.zLow; });
    const Vertebra* body = it == s.levels.begin() ? nullptr : &*(it - 1);
    if (body && q.z < body->nextLow) {
        const double h = body->zHigh - body->zLow;
        const bool inBody = q.z <= body->zHigh;
        const double mid = inBody ? (q.z - body->zLow) / h : 0;
        const double waist = inBody ? 1 - 0.06 * bump(2 * mid - 1) : 1.03;
        const double ex = bx / (rx * waist), ey = by / (ry * waist);
        const double e = std::sqrt(ex * ex + ey * ey);
        if (e < 1) {
            if (!inBody) return Voxel{kDisc, shade(a, q, a.hu.disc, 6, 7)};
            const double rim = (1 - e) * std::min(rx, ry);
            const double plate = std::min(q.z - body->zLow, body->zHigh - q.z);
            return boneByDepth(a, q, std::min(rim, plate), s.cortex);
        }
    }
    const double cy = q.y - s.canalY(q.z);
    const double crx = s.canalRx(q.z), cry = s.canalRy(q.z);
    const double ce = std::sqrt((bx / crx) * (bx / crx) + (cy / cry) * (cy / cry));
    if (ce < 1) return Voxel{kSpinalCanal, shade(a, q, a.hu.csf, 5, 8)};
    for (const Vertebra& v : s.levels) {
        if (q.z < v.archLow || q.z > v.archHigh) continue;
        const double ox = bx / (crx + 6), oy = cy / (cry + 6);
        const double oe = std::sqrt(ox * ox + oy * oy);
        if (oe < 1) return boneByDepth(a, q, (1 - oe) * 6, 1.6);
    }
    return std::nullopt;
}

std::optional<Voxel> sacrumAt(const Anatomy& a, Vec3 q) {
    const Spine& s = a.spine;
    const double dz = s.sacrumTop - q.z;
    if (dz < 0 || dz > s.sacrumLength) return std::nullopt;
    const double t = dz / s.sacrumLength;
    const double hw = lerp(52, 14, t) * a.patient.ws, hd = lerp(19, 7, t) * a.patient.ws;
    const double bx = q.x - s.x(q.z), by = q.y - s.y(q.z);
    // Alae: the upper sacrum is a wide, thin bean; wings taper backwards.
    const double thick = hd * (1 - 0.45 * smoothstep(0.3, 1.0, std::abs(bx) / hw));
    const double e = std::sqrt((bx / hw) * (bx / hw) + (by / thick) * (by / thick));
    if (e >= 1) return std::nullopt;
    const double canal = std::sqrt((bx / 11) * (bx / 11) + ((by - 0.35 * hd) / 5) * ((by - 0.35 * hd) / 5));
    if (canal < 1 && t < 0.8) return Voxel{kSpinalCanal, shade(a, q, a.hu.csf, 5, 8)};
    const double plate = dz < 2.5 ? dz : 99;
    return boneByDepth(a, q, std::min((1 - e) * thick, plate), 1.8);
}

struct WingPoint {
    double dist;   // signed distance to the mid-surface (negative: fossa side)
    double half;   // half thickness there
    double crest;  // z of the crest at this angle
    bool inArc;
};

WingPoint wingPoint(const IliacWing& w, Vec3 q) {
    const double lx = w.side * q.x - w.cx(q.z), ly = q.y - w.cy(q.z);
    const double ra = w.ra(q.z), rb = w.rb(q.z);
    const double rho = std::sqrt(lx * lx + ly * ly);
    const double e = std::sqrt((lx / ra) * (lx / ra) + (ly / rb) * (ly / rb));
    const double psi = detAtan2(lx, ly);
    const double p0 = w.psi0(q.z), p1 = w.psi1(q.z);
    WingPoint wp;
    wp.dist = e > 1e-9 ? rho * (1 - 1 / e) : -rho;
    wp.inArc = psi >= p0 && psi <= p1;
    const double along = (psi - 0.9) / 1.15;
    wp.crest = w.crestTop - 22 * along * along;
    const double nearSi = smoothstep(0.35, -0.15, psi - p0);
    const double nearCrest = smoothstep(-14, -2, q.z - wp.crest);
    const double low = smoothstep(-60, -130, q.z / w.hs);
    wp.half = w.thin + 5 * nearCrest + 9 * nearSi + 9 * low;
    return wp;
}

std::optional<Voxel> iliumAt(const Anatomy& a, Vec3 q) {
    for (const IliacWing& w : a.pelvis.wings) {
        if (w.side * q.x < 0 || q.z > w.crestTop + 6) continue;
        const WingPoint wp = wingPoint(w, q);
        if (!wp.inArc || q.z > wp.crest) continue;
        const double depth = wp.half - std::abs(wp.dist);
        if (depth > 0) return boneByDepth(a, q, std::min(depth, wp.crest - q.z), 1.6);
    }
    return std::nullopt;
}

std::optional<Voxel> hipAt(const Anatomy& a, Vec3 q) {
    for (const Ball& head : a.pelvis.femoralHeads) {
        const double d = norm(q - head.c) - head.r;
        if (d < 0) return boneByDepth(a, q, -d, 1.5);
        // Acetabular roof: a cup over the upper half of the head, past the joint space.
        if (d > 1.5 && d < 10 && q.z > head.c.z - 6) return boneByDepth(a, q, std::min(d - 1.5, 10 - d), 1.5);
    }
    return std::nullopt;
}

std::optional<Voxel> skeletonAt(const Anatomy& a, Vec3 q) {
    if (auto v = vertebraAt(a, q)) return v;
    if (q.z < a.spine.sacrumTop + 1) {
        if (auto v = sacrumAt(a, q)) return v;
        if (auto v = iliumAt(a, q)) return v;
        if (auto v = hipAt(a, q)) return v;
    } else if (q.z < a.pelvis.wings[0].crestTop + 8 || q.z < a.pelvis.wings[1].crestTop + 8) {
        if (auto v = iliumAt(a, q)) return v;
    }
    const TubeHit hit = a.bones.nearest(q);
    if (hit.sdf >= 0) return std::nullopt;
    if (a.bones.info(hit.tube).kind == kCartilageTube) {
        const double calc = texture(a, q, 9);
        return Voxel{kCostalCartilage, a.hu.cartilage + (calc > 0.45 ? 250 * (calc - 0.45) : 0) + 10 * calc};
    }
    return boneByDepth(a, q, -hit.sdf, 1.7);
}

// --- organs -----------------------------------------------------------------------------

double kidneySdf(const Kidney& k, Vec3 q) {
    if (!k.box.contains(q)) return kFar;
    const Vec3 l = k.o.local(q);
    const double outer = ellipsoidSdf(l, k.r);
    const Vec3 h{l.x - k.r.x * 1.25, l.y, l.z + 0.05 * k.r.z};
    return smax(outer, -(norm(h) - k.r.x * 0.55), 5);
}

Voxel kidneyVoxel(const Anatomy& a, const Kidney& k, Vec3 q, double sdf) {
    const TissueHu& hu = a.hu;
    const Vec3 l = k.o.local(q);
    const Vec3 sinusC{k.r.x * 0.55, 0, -0.05 * k.r.z};
    const double sinus = ellipsoidSdf(l - sinusC, Vec3{k.r.x * 0.45, k.r.y * 0.36, k.r.z * 0.48});
    if (sinus < 0) {
        // Renal pelvis: a funnel from the centre widening towards the hilum.
        const double t = clamp01((l.x - sinusC.x + k.r.x * 0.4) / (k.r.x * 0.9));
        const double radial = std::sqrt(l.y * l.y + (l.z - sinusC.z) * (l.z - sinusC.z));
        if (radial < lerp(3, 8, t) + 2 * texture(a, q, 10)) return {k.structure, shade(a, q, hu.urine, 4, 10)};
        return {kFat, shade(a, q, hu.fat + 20, 12, 10)};
    }
    if (-sdf < k.cortex) return {k.structure, shade(a, q, hu.kidneyCortex, 10, 11)};
    // Pyramids separated by columns of cortex, arranged around the sinus.
    const double phi = detAtan2(l.y, l.x - sinusC.x);
    const double column = detSinCos(5 * phi + 2.2 * l.z / k.r.z).c;
    if (column > 0.7) return {k.structure, shade(a, q, hu.kidneyCortex, 10, 11)};
    return {k.structure, shade(a, q, hu.kidneyMedulla, 8, 12)};
}

double spleenSdf(const Anatomy& a, const Probe& pr) {
    const Spleen& s = a.spleen;
    if (!s.box.contains(pr.q)) return kFar;
    double d = smax(s.body.sdf(pr.q), -s.notch.sdf(pr.q), 8);
    d += 5 * a.noise.medium(pr.q + channel(12));
    d = std::max(d, pr.q.z - (pr.dome - a.diaphragm.thickness - 1));
    d = std::max(d, (pr.layers.wallEnd + 1) - pr.layers.depth);
    return std::max(d, -(kidneySdf(a.kidneys[1], pr.q) - 4));
}

}  // namespace

double liverSdf(const Anatomy& a, const Probe& pr) {
    const Liver& lv = a.liver;
    if (!lv.box.contains(pr.q)) return kFar;
    double d = kFar;
    for (const Ellipsoid& e : lv.lobes) d = smin(d, e.sdf(pr.q), 28);
    d += lv.coarseAmp * a.noise.coarse(pr.q + channel(13)) + 5 * a.noise.medium(pr.q + channel(14));
    d = std::max(d, pr.q.z - (pr.dome - a.diaphragm.thickness - 1));
    d = std::max(d, (pr.layers.wallEnd + 1.5) - pr.layers.depth);
    return std::max(d, -(kidneySdf(a.kidneys[0], pr.q) - 5));
}

namespace {

Voxel liverVoxel(const Anatomy& a, Vec3 q) {
    for (const Lesion& les : a.liver.lesions) {
        const double d = norm(q - les.c) - les.r + 2.5 * a.noise.detail(q + channel(15));
        if (d < 0) {
            const double rim = les.rimHu * smoothstep(-3, -0.5, d);
            return {kLiver, shade(a, q, les.hu + rim, 5, 16)};
        }
    }
    return {kLiver, a.hu.liver + 5 * texture(a, q, 17) + 4 * a.noise.detail(q + channel(17))};
}

Voxel spleenVoxel(const Anatomy& a, Vec3 q) {
    const double mottle = 0.6 * a.noise.detail(q + channel(18)) + 0.4 * texture(a, q, 18);
    return {kSpleen, a.hu.spleen + a.hu.spleenMottle * 2.2 * mottle + 4 * texture(a, q, 19)};
}

}  // namespace

double heartSdf(const Anatomy& a, const Probe& pr) {
    const Heart& h = a.heart;
    if (!h.box.contains(pr.q)) return kFar;
    return std::max(h.body.sdf(pr.q), (pr.dome + 2) - pr.q.z);
}

namespace {

Voxel heartVoxel(const Anatomy& a, const Probe& pr, double sdf) {
    const Heart& h = a.heart;
    const double septum = dot(pr.q - h.body.o.c, h.septumNormal);
    if (-sdf < 9 || std::abs(septum) < 5) return {kHeart, shade(a, pr.q, a.hu.myocardium, 8, 20)};
    return {kHeart, shade(a, pr.q, septum > 0 ? a.hu.heartLeft : a.hu.heartRight, 8, 20)};
}

// --- hollow organs ----------------------------------------------------------------------

Voxel lumenVoxel(const Anatomy& a, const TubeHit& hit, const TubeInfo& info, Vec3 q) {
    const double depth = -hit.sdf;
    if (depth < info.wall) return {info.structure, shade(a, q, a.hu.bowelWall, 10, 21)};
    const bool gas = info.kind == kViscusStomach ? q.y < info.gas
                                                 : q.y - hit.axis.y < hit.radius * (2 * info.gas - 1);
    if (gas) return {info.structure, -1000 + 15 * texture(a, q, 22)};
    const double t = a.noise.detail(q + channel(23));
    if (info.content == kContentStool) {
        if (t > 0.3) return {info.structure, -900 + 1500 * (t - 0.3) * (t - 0.3)};
        return {info.structure, 20 + 50 * t + 20 * texture(a, q, 24)};
    }
    return {info.structure, info.hu + (info.hu > 100 ? 35 : 6) * t + 5 * texture(a, q, 24)};
}

}  // namespace

// --- lungs ------------------------------------------------------------------------------

std::optional<std::uint8_t> lungSide(const Anatomy& a, const Probe& pr, double heartSdf) {
    const Vec3 q = pr.q;
    if (q.z <= pr.dome + 0.5) return std::nullopt;
    if (pr.layers.depth < pr.layers.wallEnd + 2) return std::nullopt;
    if (heartSdf < 7 || pr.vessel.sdf < 4 || pr.muscle.sdf < 1) return std::nullopt;
    const double midX = a.spine.x(q.z) + 4, front = a.spine.front(q.z);
    if (std::abs(q.x - midX) < 17 && q.y > front - 28) return std::nullopt;
    if (std::abs(q.x - midX) < 3) return std::nullopt;
    return q.x > midX ? kLeftLung : kRightLung;
}

namespace {

Voxel lungVoxel(const Anatomy& a, const Probe& pr, std::uint8_t side) {
    const Vec3 q = pr.q;
    const TubeHit v = a.lungVessels.nearest(q);
    if (v.sdf < 0) return {side, shade(a, q, a.hu.lungVessel, 15, 25)};
    const double dependent = clamp01((q.y + 60) / 160);
    const double edge = v.sdf < 1.5 ? 120 * (1.5 - v.sdf) : 0;  // partial volume of tiny vessels
    return {side, a.hu.lung + a.hu.lungGradient * dependent * dependent + 22 * texture(a, q, 26) +
                      12 * a.noise.detail(q + channel(26)) + edge};
}

// --- the classifier -----------------------------------------------------------------------

Probe makeProbe(const Anatomy& a, Vec3 q, const Layers& layers) {
    Probe pr;
    pr.q = q;
    pr.layers = layers;
    pr.dome = a.diaphragm.height(q.x, q.y);
    pr.muscle = a.muscles.nearest(q);
    pr.vessel = a.vessels.nearest(q);
    return pr;
}

std::optional<Voxel> vesselAt(const Anatomy& a, const Probe& pr) {
    if (pr.vessel.sdf >= 0) return std::nullopt;
    const TubeInfo& info = a.vessels.info(pr.vessel.tube);
    if (info.kind == kVesselInLiver && liverSdf(a, pr) > -0.5) return std::nullopt;
    return Voxel{info.structure, shade(a, pr.q, info.hu, 6, 27)};
}

// Above the abdomen only the oesophagus of the gut continues.
std::optional<Voxel> esophagusAt(const Anatomy& a, Vec3 q) {
    const TubeHit gut = a.viscera.nearest(q);
    if (gut.sdf >= 0 || a.viscera.info(gut.tube).structure != kEsophagus) return std::nullopt;
    return lumenVoxel(a, gut, a.viscera.info(gut.tube), q);
}

Voxel thoraxAt(const Anatomy& a, const Probe& pr) {
    const double heart = heartSdf(a, pr);
    if (heart < 0) return heartVoxel(a, pr, heart);
    if (auto v = esophagusAt(a, pr.q)) return *v;
    if (auto side = lungSide(a, pr, heart)) return lungVoxel(a, pr, *side);
    return fatVoxel(a, pr.q);
}

std::optional<Voxel> iliacusAt(const Anatomy& a, Vec3 q) {
    for (const IliacWing& w : a.pelvis.wings) {
        if (w.side * q.x < 0 || q.z > w.crestTop || q.z < -150 * a.patient.hs) continue;
        const WingPoint wp = wingPoint(w, q);
        if (wp.inArc && q.z < wp.crest - 4 && wp.dist < 0 && wp.dist > -(wp.half + a.pelvis.iliacusDepth))
            return muscleVoxel(a, q);
    }
    return std::nullopt;
}

Voxel abdomenAt(const Anatomy& a, const Probe& pr) {
    const Vec3 q = pr.q;
    for (const Kidney& k : a.kidneys) {
        const double d = kidneySdf(k, q);
        if (d < 0) return kidneyVoxel(a, k, q, d);
    }
    if (spleenSdf(a, pr) < 0) return spleenVoxel(a, q);
    if (a.gallbladder.present && a.gallbladder.box.contains(q)) {
        const double d = a.gallbladder.shape.sdf(q);
        if (d < 0) return {kGallbladder, -d < 1.8 ? shade(a, q, a.hu.bowelWall - 20, 8, 28) : shade(a, q, a.hu.bile, 4, 28)};
    }
    const TubeHit panc = a.solids.nearest(q);
    if (panc.sdf + 3 * a.noise.detail(q + channel(29)) < 0) {
        const double lobule = texture(a, q, 30);
        return {kPancreas, a.hu.pancreas + 12 * lobule - (lobule > 0.5 ? 60 * (lobule - 0.5) : 0)};
    }
    const TubeHit gut = a.viscera.nearest(q);
    const bool gutHere = gut.sdf < 0;
    const TubeInfo* gutInfo = gutHere ? &a.viscera.info(gut.tube) : nullptr;
    const bool upperGi = gutHere && (gutInfo->structure != kBowel && gutInfo->structure != kColon);
    if (upperGi) return lumenVoxel(a, gut, *gutInfo, q);
    if (liverSdf(a, pr) < 0) return liverVoxel(a, q);
    if (pr.muscle.sdf < 0) return muscleVoxel(a, q, a.muscles.info(pr.muscle.tube).structure);
    if (auto v = iliacusAt(a, q)) return *v;
    if (a.bladder.present && a.bladder.box.contains(q)) {
        const double d = a.bladder.shape.sdf(q);
        if (d < 0) return {kBladder, -d < 3 ? shade(a, q, a.hu.muscle, 8, 31) : shade(a, q, a.hu.urine, 4, 31)};
    }
    if (gutHere) return lumenVoxel(a, gut, *gutInfo, q);
    const TubeHit mes = a.mesentery.nearest(q);
    if (mes.sdf < 0) return {a.mesentery.info(mes.tube).structure, shade(a, q, a.mesentery.info(mes.tube).hu, 6, 27)};
    return fatVoxel(a, q);
}

}  // namespace

Voxel classify(const Anatomy& a, Vec3 q) {
    const Layers layers = torsoLayers(a.torso, a.noise, q);
    if (layers.depth <= 0) return {kAir, a.hu.air};
    if (layers.depth < a.torso.skin) return {kSkin, shade(a, q, a.hu.skin, 8, 1)};
    if (auto v = skeletonAt(a, q)) return *v;
    if (layers.depth < layers.fatEnd) return fatVoxel(a, q);
    const Probe pr = makeProbe(a, q, layers);
    if (pr.muscle.sdf < 0 && a.muscles.info(pr.muscle.tube).kind == kMuscleBack) return muscleVoxel(a, q);
    if (layers.depth < layers.wallEnd) return muscleVoxel(a, q);
    if (auto v = vesselAt(a, pr)) return *v;
    if (q.z > pr.dome) return thoraxAt(a, pr);
    if (q.z > pr.dome - a.diaphragm.thickness) {
        if (auto v = esophagusAt(a, q)) return *v;
        return muscleVoxel(a, q, kDiaphragm);
    }
    return abdomenAt(a, pr);
}

std::uint8_t structureAt(const Anatomy& a, Vec3 q) { return classify(a, q).structure; }

Probe probeAt(const Anatomy& a, Vec3 q) { return makeProbe(a, q, torsoLayers(a.torso, a.noise, q)); }

}  // namespace cbr::phantom_detail
