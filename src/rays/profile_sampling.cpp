// Profile sampling: the one place rays turn into samples.
#include "rays/profile_sampling.h"

#include <algorithm>
#include <cmath>

namespace cbr {

float sampleTrilinear(const CtVolume& v, Vec3 ijk) {
    if (!v.geom.containsIndex(ijk)) return kOutsideHu;
    const auto& d = v.geom.dims;
    int i0[3];
    double f[3];
    for (int a = 0; a < 3; ++a) {
        const double c = std::clamp(ijk[a], 0.0, double(d[a] - 1));
        i0[a] = std::min(int(c), d[a] - 2);
        f[a] = c - i0[a];
    }
    const std::size_t sx = 1, sy = std::size_t(d[0]), sz = std::size_t(d[0]) * d[1];
    const float* p = &v.voxels[v.index(i0[0], i0[1], i0[2])];
    auto lerp = [](double a, double b, double t) { return a + (b - a) * t; };
    const double c00 = lerp(p[0], p[sx], f[0]), c10 = lerp(p[sy], p[sy + sx], f[0]);
    const double c01 = lerp(p[sz], p[sz + sx], f[0]), c11 = lerp(p[sz + sy], p[sz + sy + sx], f[0]);
    return float(lerp(lerp(c00, c10, f[1]), lerp(c01, c11, f[1]), f[2]));
}

std::uint8_t sampleNearest(const LabelVolume& v, Vec3 ijk) {
    int idx[3];
    for (int a = 0; a < 3; ++a) {
        idx[a] = int(std::lround(ijk[a]));
        if (idx[a] < 0 || idx[a] >= v.geom.dims[a]) return SoiVocabulary::kBackground;
    }
    return v.at(idx[0], idx[1], idx[2]);
}

RayProfile sampleSegment(const CtVolume& ct, const LabelVolume* labels, Vec3 fromMm, Vec3 toMm, double stepMm) {
    RayProfile p;
    p.stepMm = stepMm;
    const double length = norm(toMm - fromMm);
    const Vec3 dir = normalized(toMm - fromMm);
    const int n = int(std::floor(length / stepMm + 1e-9)) + 1;
    p.intensity.resize(n);
    if (labels) p.labels.resize(n);
    for (int s = 0; s < n; ++s) {
        const Vec3 ijk = ct.geom.physicalToIndex(fromMm + (s * stepMm) * dir);
        p.intensity[s] = sampleTrilinear(ct, ijk);
        if (labels) p.labels[s] = sampleNearest(*labels, ijk);
    }
    p.entryMm = fromMm;
    p.exitMm = fromMm + ((n - 1) * stepMm) * dir;
    p.entryVoxel = ct.geom.physicalToIndex(p.entryMm);
    p.exitVoxel = ct.geom.physicalToIndex(p.exitMm);
    return p;
}

namespace {

// Index of the first sample of the first run of `minRun` samples satisfying `pred`.
template <class It, class Pred>
long firstRunStart(It begin, It end, int minRun, Pred pred) {
    int run = 0;
    for (It it = begin; it != end; ++it) {
        run = pred(*it) ? run + 1 : 0;
        if (run >= minRun) return long(it - begin) - (minRun - 1);
    }
    return -1;
}

}  // namespace

bool trimToRuns(RayProfile& p, const std::vector<bool>& inside, int minRun) {
    auto in = [](bool b) { return b; };
    const long first = firstRunStart(inside.begin(), inside.end(), minRun, in);
    if (first < 0) return false;
    const long last = long(inside.size()) - 1 - firstRunStart(inside.rbegin(), inside.rend(), minRun, in);
    const Vec3 dir = normalized(p.exitMm - p.entryMm);
    const Vec3 entry = p.entryMm;
    p.entryMm = entry + (first * p.stepMm) * dir;
    p.exitMm = entry + (last * p.stepMm) * dir;
    const Vec3 dv = p.exitVoxel - p.entryVoxel;
    const double n = std::max(1.0, double(inside.size() - 1));
    const Vec3 v0 = p.entryVoxel;
    p.entryVoxel = v0 + (first / n) * dv;
    p.exitVoxel = v0 + (last / n) * dv;
    p.intensity = std::vector<float>(p.intensity.begin() + first, p.intensity.begin() + last + 1);
    if (!p.labels.empty()) p.labels = std::vector<std::uint8_t>(p.labels.begin() + first, p.labels.begin() + last + 1);
    return true;
}

void reverseProfile(RayProfile& p) {
    std::swap(p.entryMm, p.exitMm);
    std::swap(p.entryVoxel, p.exitVoxel);
    std::reverse(p.intensity.begin(), p.intensity.end());
    std::reverse(p.labels.begin(), p.labels.end());
}

bool trimToBody(RayProfile& p, int minRun) {
    std::vector<bool> inside(p.labels.size());
    for (std::size_t i = 0; i < inside.size(); ++i) inside[i] = p.labels[i] != SoiVocabulary::kBackground;
    return trimToRuns(p, inside, minRun);
}

std::vector<std::uint8_t> soisAlong(const std::vector<std::uint8_t>& labels, const SoiVocabulary& vocab, int minRun) {
    std::vector<std::uint8_t> out;
    std::size_t s = 0;
    while (s < labels.size()) {
        std::size_t e = s;
        while (e < labels.size() && labels[e] == labels[s]) ++e;
        if (vocab.isSoi(labels[s]) && int(e - s) >= minRun) out.push_back(labels[s]);
        s = e;
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
}

}  // namespace cbr
