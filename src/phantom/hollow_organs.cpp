// Stomach, duodenum, oesophagus, colon and small bowel (hollow_organs.h).
#include "phantom/hollow_organs.h"

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "phantom/anatomy.h"
#include "phantom/tissue_classifier.h"

namespace cbr::phantom_detail {
namespace {

TubeInfo gutInfo(std::uint8_t structure, ViscusKind kind, Content content, double hu, double gas, double wall) {
    return {structure, kind, content, float(hu), float(gas), float(wall)};
}

// The stomach as a J-shaped tube: fundus under the left dome, body, antrum, pylorus. Gas
// floats to the front (the patient is supine) above a horizontal level.
struct Stomach {
    std::vector<Vec3> centre;
    double fundusRadius = 38;
    double fill = 20;  // HU of the content, shared with the duodenum
};

Stomach addStomach(Anatomy& a, Rng& rng) {
    const Patient& p = a.patient;
    const double size = rng.range(0.65, 1.25);
    Stomach st;
    st.fill = p.oralContrast && rng.chance(0.8) ? a.hu.oral : (rng.chance(0.3) ? 45 : a.hu.fluid);
    const double domeL = a.diaphragm.height(55 * p.ws, 20 * p.ws);
    st.fundusRadius = 38 * size * p.ws;
    const double zF = domeL - st.fundusRadius * 0.7;
    const Vec3 shift = rng.jitter3(4, 8);
    st.centre = {Vec3{55 * p.ws, 22 * p.ws, zF}, Vec3{62 * p.ws, -12 * p.ws, zF - 35 * p.hs},
                 Vec3{45 * p.ws, -45 * p.ws, zF - 62 * p.hs}, Vec3{10 * p.ws, -60 * p.ws, zF - 78 * p.hs},
                 Vec3{-22 * p.ws, -50 * p.ws, zF - 76 * p.hs}};
    for (Vec3& v : st.centre) v = v + shift;
    const std::vector<double> radii{st.fundusRadius, 36 * size * p.ws, 30 * size * p.ws, 24 * size * p.ws, 11};
    double yMin = kFar, yMax = -kFar;
    for (std::size_t i = 0; i < st.centre.size(); ++i) {
        yMin = std::min(yMin, st.centre[i].y - radii[i]);
        yMax = std::max(yMax, st.centre[i].y + radii[i]);
    }
    const double gasLevel = yMin + rng.range(0.0, 0.4) * (yMax - yMin);
    const double wall = lerp(7, 4, clamp01((size - 0.65) / 0.6));  // a collapsed stomach has a thick wall
    const std::uint32_t tube = a.viscera.addTube(gutInfo(kStomach, kViscusStomach, kContentFluid, st.fill, gasLevel, wall));
    a.viscera.addPath(tube, st.centre, radii);
    return st;
}

// Duodenal C-loop round the pancreatic head; its third part crosses between the aorta and
// the superior mesenteric artery.
void addDuodenum(Anatomy& a, const Stomach& st, Rng& rng) {
    const Patient& p = a.patient;
    const Scale S{p.ws, p.hs};
    const Vec3 pylorus = st.centre.back();
    const double sfLow = a.spine.front(65 * p.hs);
    const std::vector<Vec3> pts{pylorus, Vec3{-42 * p.ws, -35 * p.ws, pylorus.z + 3}, Vec3{-55 * p.ws, -8 * p.ws, pylorus.z - 15},
                                S(-55, 0, 72), Vec3{-25 * p.ws, sfLow - 30, 62 * p.hs}, Vec3{15 * p.ws, sfLow - 30, 65 * p.hs},
                                Vec3{32 * p.ws, a.spine.front(90 * p.hs) - 30, 92 * p.hs}};
    const std::uint32_t tube = a.viscera.addTube(gutInfo(kDuodenum, kViscusLoop, kContentFluid, st.fill, rng.range(0.0, 0.3), 2.5));
    a.viscera.addPath(tube, pts, {11, 14, 13, 13, 12, 12, 11});
}

// Oesophagus in front of the spine, right of the descending aorta, down to the cardia.
void addEsophagus(Anatomy& a, const Stomach& st) {
    const Patient& p = a.patient;
    const Spine& s = a.spine;
    std::vector<Vec3> pts;
    for (double z : {480.0, 380.0, 300.0}) {
        const double zz = z * p.hs;
        pts.push_back({s.x(zz) + 3, s.front(zz) - 14 - 0.04 * (z - 300), zz});
    }
    const double zHiatus = st.centre.front().z + 20;
    pts.push_back({s.x(zHiatus) + 18, s.front(zHiatus) - 32, zHiatus});
    pts.push_back(st.centre.front() + Vec3{-st.fundusRadius * 0.6, 0, st.fundusRadius * 0.3});
    const std::uint32_t tube = a.viscera.addTube(gutInfo(kEsophagus, kViscusLoop, kContentFluid, 40, 0.1, 5));
    a.viscera.addPath(tube, pts, {8, 8, 8, 8, 9});
}

}  // namespace

void buildUpperGi(Anatomy& a) {
    Rng rng(hashTag(a.patient.seed, "stomach"));
    const Stomach st = addStomach(a, rng);
    addDuodenum(a, st, rng);
    addEsophagus(a, st);
}

void buildColon(Anatomy& a) {
    const Patient& p = a.patient;
    const Scale S{p.ws, p.hs};
    Rng rng(hashTag(p.seed, "colon"));
    const bool contrast = p.oralContrast && rng.chance(0.5);
    const Content content = contrast ? kContentFluid : kContentStool;
    // Caecum, ascending, transverse (sagging), descending, sigmoid colon and rectum; parts
    // share their end points so the flexures join.
    const std::vector<std::array<double, 4>> ctrl{
        {-85, -25, -50, 28}, {-95, 5, 0, 25},    {-98, 12, 60, 24},   {-85, -20, 105, 23}, {-50, -68, 95, 22},
        {0, -76, 75, 21},    {50, -65, 100, 22}, {85, -15, 145, 22},  {100, -2, 110, 19},  {102, 25, 40, 18},
        {95, 15, -20, 18},   {70, -20, -70, 18}, {30, -30, -90, 17},  {0, 20, -115, 16},   {0, 55, -150, 20},
        {0, 62, -200, 18}};
    std::vector<Vec3> centre;
    std::vector<double> radius;
    for (const auto& c : ctrl) {
        const Vec3 j = rng.jitter3(4, 9);
        centre.push_back(S(c[0], c[1], c[2]) + j);
        radius.push_back(c[3] * p.ws * (1 + rng.jitter(0.1, 0.2)));
    }
    struct Part { std::size_t first, last; double gas; };
    for (const Part& part : {Part{0, 3, 0.25}, Part{3, 7, 0.5}, Part{7, 10, 0.3}, Part{10, 15, 0.2}}) {
        const double gas = clamp01(part.gas + rng.jitter(0.1, 0.2));
        const std::uint32_t tube = a.viscera.addTube(gutInfo(kColon, kViscusLoop, content, a.hu.oral * 0.8, gas, 2.5));
        std::vector<Vec3> pts{centre[part.first]};
        std::vector<double> radii{radius[part.first]};
        for (std::size_t i = part.first + 1; i <= part.last; ++i) {
            // Haustra: the radius alternates every ~18 mm.
            const Vec3 from = centre[i - 1], to = centre[i];
            const int n = std::max(1, int(norm(to - from) / 18));
            for (int k = 1; k < n; ++k) {
                pts.push_back(from + (to - from) * (double(k) / n));
                radii.push_back(radius[i] * (k % 2 ? 0.82 : 1.05));
            }
            pts.push_back(to);
            radii.push_back(radius[i]);
        }
        a.viscera.addPath(tube, pts, radii);
    }
}

namespace {

// Small bowel: self-avoiding walks through the free cells of a coarse grid laid over the fat
// that the other organs leave, drawn as smooth tubes; each run of a walk has its own content.
struct BowelGrid {
    Vec3 lo;
    double cell = 18;
    std::array<int, 3> n{0, 0, 0};
    std::vector<char> free;
    std::vector<std::array<int, 3>> freeCells;
    std::size_t id(const std::array<int, 3>& c) const { return (std::size_t(c[2]) * n[1] + c[1]) * n[0] + c[0]; }
    Vec3 centre(const std::array<int, 3>& c) const { return lo + Vec3{c[0] * cell, c[1] * cell, c[2] * cell}; }
    bool inside(const std::array<int, 3>& c) const {
        for (int a = 0; a < 3; ++a)
            if (c[a] < 0 || c[a] >= n[a]) return false;
        return true;
    }
};

BowelGrid freeBowelCells(const Anatomy& a) {
    const Patient& p = a.patient;
    BowelGrid g;
    g.cell = 18 * p.ws;
    g.lo = {-135 * p.ws, -105 * p.ws, -150 * p.hs};
    g.n = {int(270 * p.ws / g.cell) + 1, int(150 * p.ws / g.cell) + 1, int(270 * p.hs / g.cell) + 1};
    g.free.assign(std::size_t(g.n[0]) * g.n[1] * g.n[2], 0);
    for (int k = 0; k < g.n[2]; ++k)
        for (int j = 0; j < g.n[1]; ++j)
            for (int i = 0; i < g.n[0]; ++i) {
                const Vec3 c = g.centre({i, j, k});
                bool ok = true;
                for (const Vec3& d : {Vec3{0, 0, 0}, Vec3{5, 0, 0}, Vec3{-5, 0, 0}, Vec3{0, 5, 0}, Vec3{0, -5, 0},
                                      Vec3{0, 0, 5}, Vec3{0, 0, -5}})
                    if (structureAt(a, c + d) != kFat) {
                        ok = false;
                        break;
                    }
                if (ok) {
                    g.free[g.id({i, j, k})] = 1;
                    g.freeCells.push_back({i, j, k});
                }
            }
    return g;
}

// One walk: cells visited in order until it is stuck or the bowel has its length.
std::vector<std::array<int, 3>> bowelWalk(const BowelGrid& g, std::vector<char>& used, std::array<int, 3> cur,
                                          int budget, Rng& rng) {
    static constexpr std::array<std::array<int, 3>, 6> kSteps{{{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}}};
    std::vector<std::array<int, 3>> walk{cur};
    used[g.id(cur)] = 1;
    int dir = rng.below(6);
    while (int(walk.size()) < budget) {
        std::array<int, 6> options{};
        int count = 0;
        for (int d = 0; d < 6; ++d) {
            const std::array<int, 3> c{cur[0] + kSteps[d][0], cur[1] + kSteps[d][1], cur[2] + kSteps[d][2]};
            if (g.inside(c) && g.free[g.id(c)] && !used[g.id(c)]) options[count++] = d;
        }
        if (count == 0) break;
        bool straight = false;
        for (int c = 0; c < count; ++c) straight = straight || options[c] == dir;
        if (!(straight && rng.chance(0.4))) dir = options[rng.below(count)];
        cur = {cur[0] + kSteps[dir][0], cur[1] + kSteps[dir][1], cur[2] + kSteps[dir][2]};
        used[g.id(cur)] = 1;
        walk.push_back(cur);
    }
    return walk;
}

TubeInfo bowelContent(const Anatomy& a, Rng& rng, bool& collapsed) {
    collapsed = rng.chance(0.2);
    const double hu = a.patient.oralContrast && rng.chance(0.7) ? a.hu.oral * rng.range(0.5, 1.1) : a.hu.fluid;
    const double gas = rng.chance(0.15) ? rng.range(0.2, 0.6) : 0;
    return gutInfo(kBowel, kViscusLoop, kContentFluid, hu, gas, collapsed ? 6 : 2.2);
}

// Rounds the corners of a walk with quadratic Bezier arcs between the midpoints of its steps.
void addBowelWalk(Anatomy& a, const std::vector<Vec3>& pts, const std::vector<std::uint32_t>& tubes,
                  const std::vector<double>& radii) {
    const std::size_t n = pts.size();
    if (n < 2) return;
    auto mid = [&](std::size_t i) { return (pts[i] + pts[i + 1]) * 0.5; };
    a.viscera.addSegment(tubes[0], pts[0], mid(0), radii[0], radii[0]);
    for (std::size_t i = 1; i + 1 < n; ++i) {
        const Vec3 from = mid(i - 1), to = mid(i);
        const Vec3 apex = from * 0.25 + pts[i] * 0.5 + to * 0.25;
        a.viscera.addSegment(tubes[i], from, apex, radii[i], radii[i]);
        a.viscera.addSegment(tubes[i], apex, to, radii[i], radii[i]);
    }
    a.viscera.addSegment(tubes[n - 1], mid(n - 2), pts[n - 1], radii[n - 1], radii[n - 1]);
}

}  // namespace

void buildSmallBowel(Anatomy& a) {
    const Patient& p = a.patient;
    Rng rng(hashTag(p.seed, "small-bowel"));
    const BowelGrid g = freeBowelCells(a);
    if (g.freeCells.empty()) return;
    const int target = int(rng.range(0.65, 0.92) * double(g.freeCells.size()));
    std::vector<char> used(g.free.size(), 0);
    int visited = 0;
    for (int attempt = 0; attempt < 4 * int(g.freeCells.size()) && visited < target; ++attempt) {
        const std::array<int, 3> start = g.freeCells[rng.below(int(g.freeCells.size()))];
        if (used[g.id(start)]) continue;
        const auto walk = bowelWalk(g, used, start, target - visited, rng);
        visited += int(walk.size());
        std::vector<Vec3> pts;
        std::vector<std::uint32_t> tubes;
        std::vector<double> radii;
        std::uint32_t tube = 0;
        double radius = 0;
        int runLeft = 0;
        for (const auto& c : walk) {
            const Vec3 centre = g.centre(c);
            if (runLeft-- <= 0) {
                bool collapsed = false;
                tube = a.viscera.addTube(bowelContent(a, rng, collapsed));
                const bool jejunum = centre.x > -20 * p.ws && centre.z > 40 * p.hs;
                radius = collapsed ? 6.5 * p.ws : (jejunum ? 11.5 : 10) * p.ws * rng.range(0.9, 1.15);
                runLeft = 3 + rng.below(6);
            }
            const Vec3 j = rng.jitter3(2.5, 5);
            pts.push_back(centre + j);
            tubes.push_back(tube);
            radii.push_back(radius);
        }
        addBowelWalk(a, pts, tubes, radii);
    }
}

}  // namespace cbr::phantom_detail
