// Hashing and random numbers for the phantom. Every component draws from its own stream,
// keyed by a tag, so adding a draw in one organ never shifts another's anatomy. Also the
// smooth fields made from them: value-noise octaves, and ZTable, a smooth function of z
// through control points. Owns no anatomy and no shapes. Internal to src/phantom/.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "core/vec3.h"
#include "phantom/det_math.h"

namespace cbr::phantom_detail {

inline constexpr std::uint64_t kGolden = 0x9e3779b97f4a7c15ull;

std::uint64_t fmix(std::uint64_t z);
std::uint64_t hashPair(std::uint64_t a, std::uint64_t b);
std::uint64_t hashTag(std::uint64_t seed, std::string_view tag);

// xoshiro256**, seeded through splitmix64. Never pass two draws as arguments of one call:
// argument evaluation order is unspecified, braced initialisers are sequenced.
class Rng {
public:
    explicit Rng(std::uint64_t seed) {
        for (auto& w : s_) {
            seed += kGolden;
            w = fmix(seed);
        }
    }
    std::uint64_t next() {
        const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
        const std::uint64_t t = s_[1] << 17;
        s_[2] ^= s_[0];
        s_[3] ^= s_[1];
        s_[1] ^= s_[2];
        s_[0] ^= s_[3];
        s_[2] ^= t;
        s_[3] = rotl(s_[3], 45);
        return result;
    }
    double uniform() { return double(next() >> 11) * 0x1.0p-53; }
    double range(double lo, double hi) { return lo + (hi - lo) * uniform(); }
    int below(int n) { return std::min(n - 1, int(uniform() * n)); }
    bool chance(double p) { return uniform() < p; }
    double normal() {
        const double u1 = double((next() >> 11) + 1) * 0x1.0p-53;
        const double u2 = double(next() >> 11) * 0x1.0p-53;
        return std::sqrt(-2 * detLog(u1)) * detSinCos(2 * kPi * u2).c;
    }
    double jitter(double sd, double limit) { return std::clamp(normal() * sd, -limit, limit); }
    Vec3 jitter3(double sd, double limit) {
        const double x = jitter(sd, limit);
        const double y = jitter(sd, limit);
        const double z = jitter(sd, limit);
        return {x, y, z};
    }

private:
    static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
    std::array<std::uint64_t, 4> s_{};
};

// Smooth random fields.

// One octave of value noise: random values on a periodic 64^3 lattice of `cellMm` spacing,
// interpolated with smoothstep weights. Periodic, so shifted copies need no bounds.
class ValueNoise {
public:
    ValueNoise(std::uint64_t seed, double cellMm) : inv_(1.0 / cellMm), v_(std::size_t(kN) * kN * kN) {
        for (std::size_t i = 0; i < v_.size(); ++i)
            v_[i] = float(double(fmix(seed + kGolden * (i + 1)) >> 40) * 0x1.0p-23 - 1.0);
    }
    double operator()(Vec3 p) const {
        const Axis x = axis(p.x * inv_), y = axis(p.y * inv_), z = axis(p.z * inv_);
        auto at = [&](int i, int j, int k) { return double(v_[(std::size_t(k) * kN + j) * kN + i]); };
        const double y0z0 = lerp(at(x.i0, y.i0, z.i0), at(x.i1, y.i0, z.i0), x.w);
        const double y1z0 = lerp(at(x.i0, y.i1, z.i0), at(x.i1, y.i1, z.i0), x.w);
        const double y0z1 = lerp(at(x.i0, y.i0, z.i1), at(x.i1, y.i0, z.i1), x.w);
        const double y1z1 = lerp(at(x.i0, y.i1, z.i1), at(x.i1, y.i1, z.i1), x.w);
        return lerp(lerp(y0z0, y1z0, y.w), lerp(y0z1, y1z1, y.w), z.w);
    }

private:
    static constexpr int kN = 64;
    struct Axis {
        int i0, i1;
        double w;
    };
    static Axis axis(double t) {
        const double f = std::floor(t);
        const int i0 = int(static_cast<std::int64_t>(f) & (kN - 1));
        const double u = t - f;
        return {i0, (i0 + 1) & (kN - 1), u * u * (3 - 2 * u)};
    }
    double inv_;
    std::vector<float> v_;
};

// The patient's noise octaves. Independent uses sample them at fixed, far-apart offsets.
struct NoiseBank {
    ValueNoise coarse, medium, detail, fine;
    explicit NoiseBank(std::uint64_t seed)
        : coarse(hashTag(seed, "noise-coarse"), 45), medium(hashTag(seed, "noise-medium"), 18),
          detail(hashTag(seed, "noise-detail"), 8), fine(hashTag(seed, "noise-fine"), 3.5) {}
};

Vec3 channel(int c);

// A function of z sampled every millimetre by cubic Hermite interpolation of control points.
class ZTable {
public:
    ZTable() : v_(kN, 0.0) {}
    explicit ZTable(std::vector<std::array<double, 2>> ctrl) : v_(kN) {
        const std::size_t n = ctrl.size();
        std::vector<double> m(n, 0.0);
        for (std::size_t i = 0; i < n; ++i) {
            const std::size_t a = i == 0 ? 0 : i - 1, b = i + 1 == n ? i : i + 1;
            if (b > a) m[i] = (ctrl[b][1] - ctrl[a][1]) / (ctrl[b][0] - ctrl[a][0]);
        }
        for (int s = 0; s < kN; ++s) {
            const double z = kZ0 + s;
            if (z <= ctrl.front()[0]) { v_[s] = ctrl.front()[1]; continue; }
            if (z >= ctrl.back()[0]) { v_[s] = ctrl.back()[1]; continue; }
            std::size_t i = 0;
            while (ctrl[i + 1][0] < z) ++i;
            const double h = ctrl[i + 1][0] - ctrl[i][0], t = (z - ctrl[i][0]) / h;
            const double t2 = t * t, t3 = t2 * t;
            v_[s] = (2 * t3 - 3 * t2 + 1) * ctrl[i][1] + (t3 - 2 * t2 + t) * h * m[i] +
                    (-2 * t3 + 3 * t2) * ctrl[i + 1][1] + (t3 - t2) * h * m[i + 1];
        }
    }
    double operator()(double z) const {
        const double s = std::clamp(z - kZ0, 0.0, double(kN - 1) - 1e-9);
        const int i = int(s);
        return lerp(v_[i], v_[i + 1], s - i);
    }

private:
    static constexpr double kZ0 = -420;
    static constexpr int kN = 1041;
    std::vector<double> v_;
};

}  // namespace cbr::phantom_detail
