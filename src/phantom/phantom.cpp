// The phantom population (../shared/PHANTOM.md): one deterministic CT-like abdominal patient
// per (population seed, index). The anatomy is a set of implicit shapes (a layered body wall,
// a vertebral column, ellipsoid organs, networks of tapered tubes for vessels, ribs and bowel)
// deformed by smooth noise and classified voxel by voxel; CT values follow tissue, contrast
// phase and patient, then get a small blur and Gaussian noise. No I/O here: the NIfTI and
// 3D-IRCADb layouts are design/phantom_population.h's job.
//
// This file is the entry point: it draws the patient (patient.h), has the anatomy built
// (anatomy.h), places it in the scanner, lays the voxel grid over it, classifies the voxels
// (tissue_classifier.h), then blurs and adds noise. It builds no part of the anatomy.

#include "phantom/phantom.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/parallel.h"
#include "phantom/anatomy.h"
#include "phantom/body_wall.h"
#include "phantom/det_math.h"
#include "phantom/patient.h"
#include "phantom/random_streams.h"
#include "phantom/shapes.h"
#include "phantom/structure_table.h"
#include "phantom/tissue_classifier.h"

namespace cbr {

using namespace phantom_detail;

namespace {

// anatomy = rot * (scanner - shift)
struct Placement {
    std::array<double, 9> rot{1, 0, 0, 0, 1, 0, 0, 0, 1};
    Vec3 shift;
    Vec3 toAnatomy(Vec3 p) const {
        const Vec3 d = p - shift;
        return {rot[0] * d.x + rot[1] * d.y + rot[2] * d.z, rot[3] * d.x + rot[4] * d.y + rot[5] * d.z,
                rot[6] * d.x + rot[7] * d.y + rot[8] * d.z};
    }
    Vec3 toScanner(Vec3 q) const {
        return Vec3{rot[0] * q.x + rot[3] * q.y + rot[6] * q.z, rot[1] * q.x + rot[4] * q.y + rot[7] * q.z,
                    rot[2] * q.x + rot[5] * q.y + rot[8] * q.z} + shift;
    }
};

std::array<double, 9> rotation(Vec3 angles) {
    const SinCos x = detSinCos(angles.x), y = detSinCos(angles.y), z = detSinCos(angles.z);
    const std::array<double, 9> rx{1, 0, 0, 0, x.c, -x.s, 0, x.s, x.c};
    const std::array<double, 9> ry{y.c, 0, y.s, 0, 1, 0, -y.s, 0, y.c};
    const std::array<double, 9> rz{z.c, -z.s, 0, z.s, z.c, 0, 0, 0, 1};
    auto mul = [](const std::array<double, 9>& a, const std::array<double, 9>& b) {
        std::array<double, 9> m{};
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) m[i * 3 + j] = a[i * 3] * b[j] + a[i * 3 + 1] * b[3 + j] + a[i * 3 + 2] * b[6 + j];
        return m;
    };
    return mul(rz, mul(rx, ry));
}

// Field of view from the body outline: like a scanner's reconstruction FOV, the in-plane
// spacing follows the body size within 1.2-1.8 mm, and the grid grows when that is not enough.
Geometry chooseGeometry(const Anatomy& a, Placement& place) {
    const Patient& p = a.patient;
    Rng rng(hashTag(p.seed, "geometry"));
    place.rot = rotation(p.angles);
    Box body;
    for (double z = p.zLo; z <= p.zHi + 1e-9; z += 10)
        for (int i = 0; i < 72; ++i) {
            const SinCos sc = detSinCos(2 * kPi * i / 72);
            const double r = frameRadius(a.torso, a.noise, sc.s, sc.c, z) + fatThickness(a.torso, a.noise, sc.s, sc.c, z) + 3;
            body.add(place.toScanner({r * sc.s, r * sc.c, z}), 0);
        }
    const double extent = std::max(body.hi.x - body.lo.x, body.hi.y - body.lo.y) + 24;
    const double spacing = std::clamp(extent / 256 + rng.jitter(0.05, 0.1), 1.2, 1.8);
    const int n = std::max(256, int(std::ceil(extent / spacing / 2)) * 2);
    const double dx = rng.jitter(4, 8), dy = rng.jitter(4, 8);
    Geometry g;
    g.dims = {n, n, int(std::round((p.zHi - p.zLo) / p.spacingZ)) + 1};
    g.dims[2] = std::clamp(g.dims[2], 80, 200);
    g.spacing = {spacing, spacing, p.spacingZ};
    const double tableZ = std::round(rng.range(-400, 100));
    g.origin = {0.5 * (body.lo.x + body.hi.x) + dx - 0.5 * (n - 1) * spacing,
                0.5 * (body.lo.y + body.hi.y) + dy - 0.5 * (n - 1) * spacing, tableZ};
    // The first slice sits at the bottom of the scan range.
    place.shift.z = tableZ - place.toScanner({0, 0, p.zLo}).z;
    return g;
}

// The grid's direction is the identity by construction; computing the position here keeps the
// phantom's arithmetic in this file, under its floating-point contract.
Vec3 voxelCentre(const Geometry& g, double i, double j, double k) {
    return {g.origin.x + i * g.spacing.x, g.origin.y + j * g.spacing.y, g.origin.z + k * g.spacing.z};
}

// Per row of slice k, the voxel range that may hold the body (outline plus a margin that
// covers the tilt of the slice), so the air around the patient needs no classification.
std::vector<std::array<int, 2>> bodySpans(const Anatomy& a, const Placement& place, const Geometry& g, int k) {
    const int nx = g.dims[0], ny = g.dims[1];
    const double z = place.toAnatomy(voxelCentre(g, 0.5 * (nx - 1), 0.5 * (ny - 1), k)).z;
    constexpr int kAngles = 180;
    std::vector<Vec3> outline;
    for (int i = 0; i < kAngles; ++i) {
        const SinCos sc = detSinCos(2 * kPi * i / kAngles);
        const double r = frameRadius(a.torso, a.noise, sc.s, sc.c, z) + fatThickness(a.torso, a.noise, sc.s, sc.c, z) +
                         a.torso.skin + 8;
        outline.push_back(place.toScanner({r * sc.s, r * sc.c, z}));
    }
    std::vector<std::array<int, 2>> spans(ny, {0, -1});
    for (int j = 0; j < ny; ++j) {
        const double y = g.origin.y + j * g.spacing.y;
        double lo = kFar, hi = -kFar;
        for (int i = 0; i < kAngles; ++i) {
            const Vec3 p0 = outline[i], p1 = outline[(i + 1) % kAngles];
            if ((p0.y - y) * (p1.y - y) > 0 || p0.y == p1.y) continue;
            const double x = p0.x + (p1.x - p0.x) * (y - p0.y) / (p1.y - p0.y);
            lo = std::min(lo, x);
            hi = std::max(hi, x);
        }
        if (lo > hi) continue;
        spans[j] = {std::max(0, int(std::floor((lo - g.origin.x) / g.spacing.x)) - 1),
                    std::min(nx - 1, int(std::ceil((hi - g.origin.x) / g.spacing.x)) + 1)};
    }
    return spans;
}

void rasterize(const Anatomy& a, const Placement& place, const Geometry& g, LabelVolume& structures,
               std::vector<float>& hu) {
    parallelFor(std::size_t(g.dims[2]), 0, [&](std::size_t kIndex) {
        const int k = int(kIndex);
        const auto spans = bodySpans(a, place, g, k);
        for (int j = 0; j < g.dims[1]; ++j)
            for (int i = 0; i < g.dims[0]; ++i) {
                const std::size_t idx = structures.index(i, j, k);
                if (i < spans[j][0] || i > spans[j][1]) {
                    hu[idx] = float(a.hu.air);
                    continue;
                }
                const Voxel v = classify(a, place.toAnatomy(voxelCentre(g, i, j, k)));
                structures.voxels[idx] = v.structure;
                hu[idx] = float(v.hu);
            }
    });
}

std::vector<double> gaussianKernel(double sigma) {
    std::vector<double> w(5);
    double sum = 0;
    for (int t = -2; t <= 2; ++t) sum += (w[t + 2] = detExp(-0.5 * t * t / (sigma * sigma)));
    for (double& v : w) v /= sum;
    return w;
}

// Separable 5-tap Gaussian (partial volume and the reconstruction kernel); edges replicate.
void blur(std::vector<float>& v, const std::array<int, 3>& dims, double sigmaXY, double sigmaZ) {
    const int nx = dims[0], ny = dims[1], nz = dims[2];
    const std::vector<double> wxy = gaussianKernel(sigmaXY), wz = gaussianKernel(sigmaZ);
    const std::size_t slice = std::size_t(nx) * ny;
    std::vector<float> tmp(v.size());
    parallelFor(std::size_t(nz), 0, [&](std::size_t kIndex) {
        const int k = int(kIndex);
        for (int j = 0; j < ny; ++j) {
            const float* row = &v[k * slice + std::size_t(j) * nx];
            float* out = &tmp[k * slice + std::size_t(j) * nx];
            for (int i = 0; i < nx; ++i) {
                double s = 0;
                if (i >= 2 && i + 2 < nx) {
                    for (int t = -2; t <= 2; ++t) s += wxy[t + 2] * row[i + t];
                } else {
                    for (int t = -2; t <= 2; ++t) s += wxy[t + 2] * row[std::clamp(i + t, 0, nx - 1)];
                }
                out[i] = float(s);
            }
        }
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                double s = 0;
                for (int t = -2; t <= 2; ++t) s += wxy[t + 2] * tmp[k * slice + std::size_t(std::clamp(j + t, 0, ny - 1)) * nx + i];
                v[k * slice + std::size_t(j) * nx + i] = float(s);
            }
    });
    parallelFor(std::size_t(ny), 0, [&](std::size_t jIndex) {
        const int j = int(jIndex);
        for (int k = 0; k < nz; ++k)
            for (int i = 0; i < nx; ++i) {
                double s = 0;
                for (int t = -2; t <= 2; ++t) s += wz[t + 2] * v[std::clamp(k + t, 0, nz - 1) * slice + std::size_t(j) * nx + i];
                tmp[k * slice + std::size_t(j) * nx + i] = float(s);
            }
    });
    v.swap(tmp);
}

// Two standard normal values for counter `i`: Marsaglia's polar form of Box-Muller, with
// each rejection retried on the next hash of the same counter.
std::array<double, 2> gaussianPair(std::uint64_t key, std::uint64_t i) {
    for (std::uint64_t attempt = 0;; ++attempt) {
        const std::uint64_t h = hashPair(key + attempt * kGolden, i);
        const double u = double(h >> 32) * 0x1.0p-31 - 1, v = double(h & 0xffffffffu) * 0x1.0p-31 - 1;
        const double s = u * u + v * v;
        if (s > 0 && s < 1) {
            const double f = std::sqrt(-2 * detLog(s) / s);
            return {u * f, v * f};
        }
    }
}

// Gaussian noise from a counter-based hash of the voxel index, so the result does not depend
// on how slices are split between threads.
void addNoise(std::vector<float>& v, const std::array<int, 3>& dims, std::uint64_t seed, double sigma) {
    const std::size_t slice = std::size_t(dims[0]) * dims[1];
    const std::uint64_t key = hashTag(seed, "image-noise");
    parallelFor(std::size_t(dims[2]), 0, [&](std::size_t kIndex) {
        const int k = int(kIndex);
        const std::size_t end = (k + 1) * slice;
        for (std::size_t i = k * slice; i < end; i += 2) {
            const auto g = gaussianPair(key, i);
            v[i] = float(std::clamp(v[i] + sigma * g[0], -1024.0, 3071.0));
            if (i + 1 < end) v[i + 1] = float(std::clamp(v[i + 1] + sigma * g[1], -1024.0, 3071.0));
        }
    });
}

std::string describe(const Anatomy& a, const Geometry& g) {
    const Patient& p = a.patient;
    char buf[400];
    std::snprintf(buf, sizeof buf,
                  "%s, z %.0f..%.0f mm, %s phase%s, body scale %.2f, fat %.0f mm, liver with %d lesion(s), "
                  "%dx%dx%d voxels of %.2fx%.2fx%.2f mm, %.1f mm slices, %s kernel, noise %.1f HU",
                  protocolName(p.protocol), p.zLo, p.zHi, contrastPhaseName(p.phase), p.oralContrast ? ", oral contrast" : "",
                  p.ws, p.fat, int(a.liver.lesions.size()), g.dims[0], g.dims[1], g.dims[2], g.spacing.x, g.spacing.y,
                  g.spacing.z, p.sliceThickness, kernelName(p.kernel), p.noiseSigma);
    return buf;
}

}  // namespace

PhantomCase generatePhantom(std::uint64_t populationSeed, int index) {
    if (index < 0) throw Error("phantom index must be >= 0, got " + std::to_string(index));
    const std::uint64_t seed = hashPair(populationSeed, std::uint64_t(index));
    const Patient patient = drawPatient(populationSeed, index, seed);
    const Anatomy anatomy = buildAnatomy(patient);
    Placement place;
    const Geometry geom = chooseGeometry(anatomy, place);

    PhantomCase out;
    char id[32];
    std::snprintf(id, sizeof id, "phantom_%03d", index);
    out.id = id;
    out.structures = LabelVolume(geom);
    out.structureTable = structureTable();
    std::vector<float> hu(geom.voxelCount());
    rasterize(anatomy, place, geom, out.structures, hu);
    blur(hu, geom.dims, patient.blurXY, patient.blurZ);
    addNoise(hu, geom.dims, seed, patient.noiseSigma);
    out.ct.geom = geom;
    out.ct.voxels = std::move(hu);

    out.labels.geom = geom;
    out.labels.voxels.resize(geom.voxelCount());
    for (std::size_t i = 0; i < out.labels.voxels.size(); ++i)
        out.labels.voxels[i] = out.structureTable[out.structures.voxels[i]].soiLabel;
    out.info.seed = seed;
    out.info.phase = patient.phase;
    out.info.noiseSigmaHu = patient.noiseSigma;
    out.info.description = describe(anatomy, geom);
    return out;
}

}  // namespace cbr
