// Skin, subcutaneous fat and muscle wall by radial depth, and the trunk muscles (body_wall.h).
#include "phantom/body_wall.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <initializer_list>
#include <vector>

#include "phantom/anatomy.h"

namespace cbr::phantom_detail {

Torso buildTorso(const Patient& p) {
    Rng rng(hashTag(p.seed, "torso"));
    Torso t;
    const double ws = p.ws, hs = p.hs;
    auto curve = [&](std::initializer_list<std::array<double, 2>> pts, double scale, double sd) {
        std::vector<std::array<double, 2>> c;
        for (const auto& q : pts) {
            const double j = rng.jitter(sd, 2 * sd);
            c.push_back({q[0] * hs, q[1] * scale + j});
        }
        return ZTable(c);
    };
    t.halfWidth = curve({{-220, 160}, {-120, 162}, {-40, 155}, {10, 148}, {70, 140}, {130, 140},
                         {190, 146}, {250, 150}, {330, 148}, {460, 145}}, ws, 3);
    std::vector<std::array<double, 2>> front;
    for (const auto& q : std::initializer_list<std::array<double, 2>>{
             {-220, 95}, {-120, 95}, {-40, 96}, {10, 98}, {70, 100}, {130, 98}, {190, 98}, {250, 102},
             {330, 106}, {460, 108}}) {
        const double belly = p.belly * bump((q[0] - 50) / 170);
        front.push_back({q[0] * hs, q[1] * ws + belly});
    }
    t.halfDepthFront = ZTable(front);
    t.back = curve({{-220, 100}, {-120, 102}, {-40, 104}, {10, 104}, {70, 104}, {130, 104}, {190, 106},
                    {250, 108}, {330, 110}, {460, 112}}, ws, 2);
    t.fatProfile = ZTable({{-200 * hs, 1.1}, {-20 * hs, 1.1}, {120 * hs, 1.0}, {230 * hs, 0.75}, {460 * hs, 0.7}});
    t.fat = p.fat;
    t.muscularity = p.muscularity;
    t.skin = rng.range(1.5, 2.5);
    t.groove = rng.range(3, 9);
    t.ws = ws;
    t.hs = hs;
    return t;
}

double frameRadius(const Torso& t, const NoiseBank& nb, double ux, double uy, double z) {
    const double a = t.halfWidth(z), back = t.back(z);
    const double b = uy < 0 ? t.halfDepthFront(z) : back * 1.15;
    double r = 1 / std::sqrt((ux / a) * (ux / a) + (uy / b) * (uy / b));
    if (uy > 0.02) r = smin(r, back / uy, 30);
    if (uy > 0) r -= t.groove * uy * uy * uy * uy * bump(ux / 0.12);
    return r * (1 + 0.035 * nb.coarse(Vec3{ux * 120, uy * 120, z} + channel(1)));
}

double fatThickness(const Torso& t, const NoiseBank& nb, double ux, double uy, double z) {
    const double ant = std::max(0.0, -uy), post = std::max(0.0, uy);
    const double shape = 0.85 + 0.6 * ant * ant + 0.35 * ux * ux - 0.45 * post;
    const double wobble = 0.35 * nb.coarse(Vec3{ux * 160, uy * 160, z} + channel(2));
    return std::max(1.0, t.fat * t.fatProfile(z) * (shape + wobble));
}

namespace {

// Ribs, intercostals and the chest wall muscles thicken the wall above the costal margin,
// which is lower at the back and sides than at the front.
double ribZone(const Torso& t, double uy, double z) {
    const double margin = lerp(115, 205, smoothstep(-0.2, -0.9, uy)) * t.hs;
    return smoothstep(margin - 10, margin + 25, z);
}

}  // namespace

double muscleThickness(const Torso& t, double ux, double uy, double z) {
    const double ant = std::max(0.0, -uy);
    const double rectus = smoothstep(0.72, 0.9, ant) * (std::abs(ux) < 0.045 ? 0.15 : 1.0);
    const double obliques = smoothstep(0.3, 0.8, std::abs(ux)) * (1 - smoothstep(0.2, 0.6, uy));
    const double gluteal = smoothstep(25 * t.hs, -50 * t.hs, z) * smoothstep(-0.25, 0.35, uy);
    return t.ws * (t.muscularity * (11 + 6 * rectus + 9 * obliques + 30 * gluteal) + 11 * ribZone(t, uy, z));
}

Layers torsoLayers(const Torso& t, const NoiseBank& nb, Vec3 q) {
    const double rho = std::sqrt(q.x * q.x + q.y * q.y);
    const double ux = rho > 1e-9 ? q.x / rho : 0, uy = rho > 1e-9 ? q.y / rho : -1;
    const double fat = fatThickness(t, nb, ux, uy, q.z);
    Layers l;
    l.depth = frameRadius(t, nb, ux, uy, q.z) + fat + t.skin - rho;
    l.fatEnd = t.skin + fat;
    l.wallEnd = l.fatEnd + muscleThickness(t, ux, uy, q.z);
    return l;
}

Vec3 framePoint(const Torso& t, const NoiseBank& nb, double s, double theta, double z, double inset) {
    const SinCos sc = detSinCos(theta);
    const double ux = s * sc.s, uy = sc.c;
    const double r = frameRadius(t, nb, ux, uy, z) - inset;
    return {r * ux, r * uy, z};
}

void addMuscles(Anatomy& a) {
    const Spine& s = a.spine;
    const Patient& p = a.patient;
    const Scale S{p.ws, p.hs};
    Rng rng(hashTag(p.seed, "muscles"));
    const double m = p.muscularity;
    const std::uint32_t back = a.muscles.addTube(TubeInfo{kMuscle, kMuscleBack});
    for (double side : {-1.0, 1.0}) {
        std::vector<Vec3> medial, lateral;
        std::vector<double> rm, rl;
        for (double z = s.sacrumTop - 50 * p.hs; z <= 480 * p.hs; z += 25) {
            const double thoracic = smoothstep(150 * p.hs, 220 * p.hs, z);
            const double sacral = smoothstep(s.sacrumTop, s.sacrumTop - 50 * p.hs, z);
            const double cy = z < s.sacrumTop ? s.y(z) + 22 : s.canalY(z);
            const double rMedial = m * lerp(17, 13, thoracic) * (1 - 0.4 * sacral);
            const double rLateral = m * lerp(23, 17, thoracic) * (1 - 0.7 * sacral);
            medial.push_back({s.x(z) + side * (6 + rMedial * 0.7), cy + s.canalRy(z) + rMedial + 2, z});
            rm.push_back(rMedial);
            lateral.push_back({s.x(z) + side * (18 + rLateral), cy + rLateral * 0.6, z});
            rl.push_back(rLateral);
        }
        a.muscles.addPath(back, medial, rm);
        a.muscles.addPath(back, lateral, rl);
    }
    const std::uint32_t psoas = a.muscles.addTube(TubeInfo{kPsoas, kMuscleTrunk});
    const std::uint32_t ql = a.muscles.addTube(TubeInfo{kMuscle, kMuscleTrunk});
    for (double side : {-1.0, 1.0}) {
        std::vector<Vec3> pts;
        std::vector<double> radii;
        const double jx = rng.jitter(2, 4);
        for (const auto& c : std::initializer_list<std::array<double, 4>>{
                 {150, 4, 3, 6}, {110, 9, 0, 13}, {60, 14, -3, 19}, {10, 18, -6, 24}}) {
            const double z = c[0] * p.hs, r = c[3] * m;
            pts.push_back({s.x(z) + side * (s.rx(z) + r * 0.75 + jx), s.y(z) + c[2], z});
            radii.push_back(r);
        }
        for (const auto& c : std::initializer_list<std::array<double, 4>>{
                 {-40, 52, 12, 25}, {-90, 58, -4, 23}, {-140, 66, -22, 20}, {-190, 72, -40, 17}}) {
            pts.push_back(S(side * c[1] + jx, c[2], c[0]));
            radii.push_back(c[3] * m);
        }
        a.muscles.addPath(psoas, pts, radii);
        std::vector<Vec3> q;
        for (const auto& c : std::initializer_list<std::array<double, 3>>{{150, 40, 8}, {100, 50, 13}, {40, 54, 15}, {5, 56, 11}}) {
            const double z = c[0] * p.hs;
            q.push_back({s.x(z) + side * (s.rx(z) + c[1]), s.y(z) + 32, z});
        }
        a.muscles.addPath(ql, q, {9 * m, 14 * m, 16 * m, 12 * m});
    }
}

}  // namespace cbr::phantom_detail
