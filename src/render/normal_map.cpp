#include "render/normal_map.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>

#if defined(__x86_64__)
#include <emmintrin.h>
#endif

#include "core/error.h"
#include "core/parallel.h"
#include "tf/transfer_lut.h"

namespace cbr {
namespace {

int level(double u) {  // [-1, 1] -> 0 .. kNormalLevels - 1, with 0 exactly on the middle level
    return std::clamp(int(std::lround((u + 1) * 0.5 * (kNormalLevels - 1))), 0, kNormalLevels - 1);
}

}  // namespace

std::uint16_t encodeNormal(Vec3 n, double flat) {
    const double l1 = std::abs(n.x) + std::abs(n.y) + std::abs(n.z);
    if (!(norm(n) >= flat) || !std::isfinite(l1)) return kFlatNormal;
    if (n.z < 0) n = Vec3{-n.x, -n.y, -n.z};
    // The upper half of the octahedron |x| + |y| + z = 1 projects onto the diamond
    // |px| + |py| <= 1, which a 45-degree turn makes the square [-1, 1]^2.
    const double px = n.x / l1, py = n.y / l1;
    return std::uint16_t(level(px + py) * kNormalLevels + level(px - py));
}

Vec3 decodeNormal(std::uint16_t code) {
    if (code >= kNormalCodes) return {0, 0, 0};
    const double u = code / kNormalLevels * 2.0 / (kNormalLevels - 1) - 1;
    const double v = code % kNormalLevels * 2.0 / (kNormalLevels - 1) - 1;
    double px = 0.5 * (u + v), py = 0.5 * (u - v);
    // Corners of the square lie outside the diamond: pull them back onto its edge.
    const double l1 = std::abs(px) + std::abs(py);
    if (l1 > 1) {
        px /= l1;
        py /= l1;
    }
    const Vec3 n{px, py, std::max(0.0, 1 - std::abs(px) - std::abs(py))};
    return n * (1 / norm(n));
}

NormalMap buildNormalMap(const CtVolume& ct, unsigned threads) {
    NormalMap m;
    m.dims = ct.geom.dims;
    const int nx = m.dims[0], ny = m.dims[1], nz = m.dims[2];
    if (nx < 2 || ny < 2 || nz < 2) throw Error("the volume needs at least 2 voxels along every axis", "volume");
    m.code = largeArray<std::uint16_t>(std::size_t(nx) * ny * nz);
    m.level = largeArray<std::uint8_t>(std::size_t(nx) * ny * nz);
    const float ix = float(1 / ct.geom.spacing.x), iy = float(1 / ct.geom.spacing.y), iz = float(1 / ct.geom.spacing.z);
    const std::size_t sy = std::size_t(nx), sz = std::size_t(nx) * ny;
    const float* v = ct.voxels.data();
    // encodeNormal's arithmetic in float, four voxels at a time, for the tens of millions of
    // voxels of a CT. encodeNormal itself stays in double: there the code of a direction does
    // not depend on the vector's length, which float rounding breaks at the odd level edge.
    using F4 = float __attribute__((vector_size(16)));
    using I4 = int __attribute__((vector_size(16)));
    constexpr float kHalfSpan = 0.5f * (kNormalLevels - 1), kFlat2 = 1e-6f;
    // gradientLevel(|g|) = 255 sqrt(|g| / top) = 255 (|g|^2)^(1/4) / sqrt(top).
    const float levelScale = float(255 / std::sqrt(kGradientAtTopLevel));
    auto sqrt4 = [](F4 v) {
#if defined(__x86_64__)
        return F4(_mm_sqrt_ps(__m128(v)));
#else
        return F4{std::sqrt(v[0]), std::sqrt(v[1]), std::sqrt(v[2]), std::sqrt(v[3])};
#endif
    };
    // The codes and levels of n voxels (1 or 4) from `code` and `levels` on; pointers, not
    // indices into `m`, so that the byte stores (which may alias anything) reload nothing.
    auto codes = [&](F4 gx, F4 gy, F4 gz, std::uint16_t* code, std::uint8_t* levels, int n) {
        const F4 zero{0, 0, 0, 0};
        const I4 flip = gz < zero;
        gx = flip ? -gx : gx;
        gy = flip ? -gy : gy;
        gz = flip ? -gz : gz;
        const F4 l1 = (gx < zero ? -gx : gx) + (gy < zero ? -gy : gy) + gz;
        // As encodeNormal: short, or not finite (differences of huge voxels overflow).
        const I4 flat = !(gx * gx + gy * gy + gz * gz >= kFlat2 && l1 <= zero + FLT_MAX);
        const F4 s = kHalfSpan / (flat ? zero + 1 : l1);
        const I4 u = __builtin_convertvector((gx + gy) * s + (kHalfSpan + 0.5f), I4);
        const I4 w = __builtin_convertvector((gx - gy) * s + (kHalfSpan + 0.5f), I4);
        const I4 c = flat ? I4{} + kFlatNormal : u * kNormalLevels + w;
        F4 l = sqrt4(sqrt4(gx * gx + gy * gy + gz * gz)) * levelScale + 0.5f;
        l = flat ? zero : l;
        l = l < 255.f ? l : zero + 255.f;
        const I4 level = __builtin_convertvector(l, I4);
        for (int k = 0; k < n; ++k) {
            code[k] = std::uint16_t(c[k]);
            levels[k] = std::uint8_t(level[k]);
        }
    };
    auto load = [](const float* p) {
        F4 r;
        std::memcpy(&r, p, sizeof r);
        return r;
    };
    parallelFor(std::size_t(nz), threads, [&](std::size_t zi) {
        const std::size_t z = zi, z0 = zi > 0 ? zi - 1 : 0, z1 = std::min<std::size_t>(zi + 1, std::size_t(nz - 1));
        const float fz = iz / float(z1 - z0);
        for (std::size_t y = 0; y < std::size_t(ny); ++y) {
            const std::size_t y0 = y > 0 ? y - 1 : 0, y1 = std::min<std::size_t>(y + 1, std::size_t(ny - 1));
            const float fy = iy / float(y1 - y0);
            const float* row = v + z * sz + y * sy;
            const float *up = v + z * sz + y1 * sy, *down = v + z * sz + y0 * sy;
            const float *back = v + z1 * sz + y * sy, *front = v + z0 * sz + y * sy;
            std::uint16_t* out = m.code.get() + z * sz + y * sy;
            std::uint8_t* outLevel = m.level.get() + z * sz + y * sy;
            // x differences are one-sided at the row's ends, central (over 2 voxels) inside.
            auto one = [&](int x) {
                const int x0 = std::max(x - 1, 0), x1 = std::min(x + 1, nx - 1);
                const F4 gx{(row[x1] - row[x0]) * ix / float(x1 - x0), 0, 0, 0};
                codes(gx, F4{(up[x] - down[x]) * fy, 0, 0, 0}, F4{(back[x] - front[x]) * fz, 0, 0, 0}, out + x, outLevel + x, 1);
            };
            one(0);
            int x = 1;
            for (; x + 4 <= nx - 1; x += 4)
                codes((load(row + x + 1) - load(row + x - 1)) * (0.5f * ix), (load(up + x) - load(down + x)) * fy,
                      (load(back + x) - load(front + x)) * fz, out + x, outLevel + x, 4);
            for (; x < nx; ++x) one(x);
        }
    });
    return m;
}

double voxelGradient(const CtVolume& ct, std::array<int, 3> v) {
    const double spacing[3] = {ct.geom.spacing.x, ct.geom.spacing.y, ct.geom.spacing.z};
    double sum = 0;
    for (int a = 0; a < 3; ++a) {
        std::array<int, 3> lo = v, hi = v;
        lo[a] = std::max(v[a] - 1, 0);
        hi[a] = std::min(v[a] + 1, ct.geom.dims[a] - 1);
        if (lo[a] == hi[a]) continue;
        const double d = (double(ct.at(hi[0], hi[1], hi[2])) - double(ct.at(lo[0], lo[1], lo[2]))) /
                         (double(hi[a] - lo[a]) * spacing[a]);
        sum += d * d;
    }
    return std::sqrt(sum);
}

std::vector<double> gradientsAlong(const CtVolume& ct, Vec3 from, Vec3 to, std::size_t samples) {
    std::vector<double> out;
    out.reserve(samples);
    for (std::size_t k = 0; k < samples; ++k) {
        const double t = samples > 1 ? double(k) / double(samples - 1) : 0;
        const Vec3 p = from + (to - from) * t;
        const double c[3] = {p.x, p.y, p.z};
        std::array<int, 3> v{};
        for (int a = 0; a < 3; ++a) v[a] = std::clamp(int(std::floor(c[a] + 0.5)), 0, ct.geom.dims[a] - 1);
        out.push_back(voxelGradient(ct, v));
    }
    return out;
}

}  // namespace cbr
