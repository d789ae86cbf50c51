// How viewing rays are sampled, shared by the ray caster and the visibility pass so both see
// exactly the same samples: the sample grid along a pixel's ray (fixed mm steps counted from
// the ray origin, so neighbouring rays sample on common planes or shells), trilinear
// interpolation of float HU voxels, the nearest-bin LUT index and the opacity correction,
// empty-space skipping over min/max bricks, and marching a few rays in turn to keep the core
// busy. Compositing is the callers' job.
#pragma once

#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <functional>
#include <vector>

#include "render/camera.h"
#include "tf/transfer_lut.h"
#include "volume/volume.h"

namespace cbr {

// Samples k = first..last of a ray lie at index-space position origin + k * delta, i.e. at
// t = k * step mm from the ray's origin, inside the box of voxel centres.
struct RaySegment {
    std::array<float, 3> origin{}, delta{};
    int first = 0, last = -1;  // empty when first > last
};

// The step in mm that `requestedMm` means: 0 picks half the smallest voxel spacing (two
// samples per voxel along the finest axis). Throws Error for a negative, non-finite or
// absurdly small step (under 1/100 of the smallest spacing).
double sampleStepMm(const Geometry& volume, double requestedMm);

// Throws Error for a ray that would need 2^24 samples or more.
RaySegment raySegment(const Geometry& volume, const Ray& ray, double stepMm);
// The segment of pixel (i, j): the ray through its centre.
RaySegment pixelSegment(const Geometry& volume, const Camera& camera, int i, int j, double stepMm);

// Throws Error(reason, where) unless the LUT is usable: at least 2 entries (at most 65536,
// so bins fit 16 bits), huMax > huMin, a positive reference step, values finite, and a
// component table that is empty or one entry per bin.
void checkLut(const TransferLut& lut, const char* where);

// Opacity per `referenceStepMm` turned into opacity per `stepMm`.
inline float correctedOpacity(float alpha, double stepMm, float referenceStepMm) {
    if (alpha <= 0) return 0;
    if (alpha >= 1) return 1;
    return float(1 - std::pow(1 - double(alpha), stepMm / referenceStepMm));
}

// The nearest LUT entry of an intensity, as every sampler of rays computes it.
struct BinIndex {
    float scale = 1, offset = 0, lastBin = 0;
    BinIndex() = default;
    explicit BinIndex(const TransferLut& lut)
        : scale(1 / lut.binWidth()), offset(0.5f - lut.huMin / lut.binWidth()), lastBin(float(lut.rgba.size() - 1)) {}
    int operator()(float hu) const {
        float t = hu * scale + offset;
        t = t > 0 ? t : 0;
        return int(t < lastBin ? t : lastBin);
    }
};

// Min/max HU per brick of kBrick^3 cells (a cell is the 2x2x2 voxels trilinear sampling
// blends), so each brick's range covers every value a sample inside it can take.
struct BrickMap {
    static constexpr int kBrickShift = 3;
    static constexpr int kBrick = 1 << kBrickShift;
    std::array<int, 3> dims{0, 0, 0};  // voxels of the volume it was built for
    std::array<int, 3> count{0, 0, 0};  // bricks per axis
    std::vector<float> lo, hi;
};

// `threads` 0 means the hardware's count.
BrickMap buildBrickMap(const CtVolume& ct, unsigned threads = 0);

// Per brick, 1 when some LUT bin that its HU range can reach has activeBin[bin] != 0.
std::vector<std::uint8_t> brickOccupancy(const BrickMap& bricks, const TransferLut& lut,
                                         const std::vector<std::uint8_t>& activeBin);

// Per brick, the Chebyshev distance in bricks to the nearest occupied one (0 when occupied
// itself, at most 255): the cube of bricks within distance - 1 of an empty brick is empty,
// so a ray can cross it in one jump.
std::vector<std::uint8_t> brickDistance(const BrickMap& bricks, const std::vector<std::uint8_t>& occupied);

// Runs job(0..count-1) on `threads` workers (0: the hardware's count), taking jobs in turn.
void parallelJobs(std::size_t count, unsigned threads, const std::function<void(std::size_t)>& job);

// Four floats or ints in one SSE/NEON register (GCC and Clang vector extensions): the
// sampler works on (x, y, z, unused) at once.
using Float4 = float __attribute__((vector_size(16)));
using Int4 = int __attribute__((vector_size(16)));

// Trilinear sampling of float voxels with precomputed strides.
struct VoxelSampler {
    const float* voxels = nullptr;
    int nx = 0, ny = 0, nz = 0;
    std::ptrdiff_t sy = 0, sz = 0;
    Float4 lastCell{0, 0, 0, 0};  // dims - 2: the highest cell (lower voxel) per axis
    Float4 lastVoxel{0, 0, 0, 0};

    explicit VoxelSampler(const CtVolume& ct)
        : voxels(ct.voxels.data()), nx(ct.geom.dims[0]), ny(ct.geom.dims[1]), nz(ct.geom.dims[2]),
          sy(ct.geom.dims[0]), sz(std::ptrdiff_t(ct.geom.dims[0]) * ct.geom.dims[1]),
          lastCell{float(nx - 2), float(ny - 2), float(nz - 2), 0},
          lastVoxel{float(nx - 1), float(ny - 1), float(nz - 1), 0} {}

    // The cell holding index-space point p, and p's fraction within it. Along the ray p lies
    // in [0, dims-1] up to rounding, so clamping the cell (not p) is all that is needed.
    Int4 cell(Float4 p, Float4& fraction) const {
        const Float4 zero{0, 0, 0, 0};
        Float4 c = p > zero ? p : zero;
        c = c < lastCell ? c : lastCell;
        const Int4 i = __builtin_convertvector(c, Int4);
        fraction = p - __builtin_convertvector(i, Float4);
        return i;
    }
    float atCell(Int4 c, Float4 f) const {
        const float* v = voxels + (c[2] * sz + c[1] * sy + c[0]);
        const Float4 lo = pairs(v, v + sy), hi = pairs(v + sz, v + sz + sy);
        // Along z: (x0 y0, x1 y0, x0 y1, x1 y1); then y in the low pair; then x.
        const Float4 e = lo + __builtin_shufflevector(f, f, 2, 2, 2, 2) * (hi - lo);
        const Float4 g = e + __builtin_shufflevector(f, f, 1, 1, 1, 1) * (__builtin_shufflevector(e, e, 2, 3, 2, 3) - e);
        return g[0] + f[0] * (g[1] - g[0]);
    }
    // (a[0], a[1], b[0], b[1]) in two 8-byte loads.
    static Float4 pairs(const float* a, const float* b) {
        using Double2 = double __attribute__((vector_size(16)));
        double x, y;
        std::memcpy(&x, a, sizeof x);
        std::memcpy(&y, b, sizeof y);
        return std::bit_cast<Float4>(Double2{x, y});
    }
    // Any point; outside the box of voxel centres the nearest point of the box is sampled.
    float at(Float4 p) const {
        const Float4 zero{0, 0, 0, 0};
        p = p > zero ? p : zero;
        p = p < lastVoxel ? p : lastVoxel;
        Float4 f;
        const Int4 c = cell(p, f);
        return atCell(c, f);
    }
};

// Where samples may be skipped: brickDistance() of the occupied bricks; a null `distance`
// disables skipping.
struct SkipMap {
    const std::uint8_t* distance = nullptr;
    std::array<int, 3> count{0, 0, 0};
    std::array<int, 3> dims{0, 0, 0};
};

// The sample number at which the ray leaves the empty cube of bricks within `reach` - 1 of
// brick `b`, rounded down so that every sample before it is surely inside. `inverse` holds
// 1 / seg.delta per axis (0 where the ray does not move along that axis).
inline int emptyExit(const SkipMap& skip, const RaySegment& seg, const Float4& inverse, Int4 b, int reach) {
    constexpr int sh = BrickMap::kBrickShift;
    float exit = float(seg.last) + 1;
    for (int a = 0; a < 3; ++a) {
        if (inverse[a] == 0) continue;
        const float bound = inverse[a] > 0 ? float(std::min((b[a] + reach) << sh, skip.dims[a] - 1))
                                           : float(std::max((b[a] - reach + 1) << sh, 0));
        const float at = (bound - seg.origin[a]) * inverse[a];
        exit = at < exit ? at : exit;  // not std::fmin/std::floor: those are library calls here
    }
    return exit > 0 ? int(exit) : 0;
}

// One ray's march, front to back, a step at a time: a jump over empty bricks (and the empty
// bricks around them), or up to four samples, each passed to visit(hu, p) -> keep going,
// with p the index-space position. The values are exactly those of a march without
// skipping, since each position is computed from its sample number. Four samples are
// fetched together so that their trilinear loads overlap; only the first is checked for
// skipping, so a visitor may also see samples of an empty brick, which are clear by
// construction.
class RayMarch {
public:
    RayMarch() = default;  // an empty ray
    explicit RayMarch(const RaySegment& seg)
        : seg_(&seg), o_{seg.origin[0], seg.origin[1], seg.origin[2], 0}, d_{seg.delta[0], seg.delta[1], seg.delta[2], 0},
          k_(seg.first), last_(seg.last), kf_(float(seg.first)) {
        for (int a = 0; a < 3; ++a) inverse_[a] = d_[a] != 0 ? 1 / d_[a] : 0;
    }
    bool done() const { return k_ > last_; }

    // One step; false once the ray is finished (past its end, or the visitor said stop).
    template <class Visit>
    bool step(const VoxelSampler& s, const SkipMap& skip, Visit&& visit) {
        constexpr int sh = BrickMap::kBrickShift;
        const Float4 p = o_ + kf_ * d_;
        Float4 f;
        const Int4 c = s.cell(p, f);
        if (skip.distance) {
            const Int4 b = c >> sh;
            const std::ptrdiff_t cx = skip.count[0], cxy = cx * skip.count[1];
            if (const int reach = skip.distance[b[2] * cxy + b[1] * cx + b[0]]) {
                const int exit = emptyExit(skip, *seg_, inverse_, b, reach);
                k_ = exit > k_ ? exit : k_ + 1;
                kf_ = float(k_);  // exact: sample numbers stay below 2^24 (raySegment checks)
                return !done();
            }
        }
        if (k_ + 3 > last_) {  // the ray's last few samples, one by one
            const bool more = visit(s.atCell(c, f), p);
            ++k_;
            kf_ += 1;
            return more && !done();
        }
        Float4 f1, f2, f3;
        const Float4 p1 = o_ + (kf_ + 1) * d_, p2 = o_ + (kf_ + 2) * d_, p3 = o_ + (kf_ + 3) * d_;
        const Int4 c1 = s.cell(p1, f1), c2 = s.cell(p2, f2), c3 = s.cell(p3, f3);
        const float v = s.atCell(c, f), v1 = s.atCell(c1, f1), v2 = s.atCell(c2, f2), v3 = s.atCell(c3, f3);
        if (!visit(v, p) || !visit(v1, p1) || !visit(v2, p2) || !visit(v3, p3)) return false;
        k_ += 4;
        kf_ += 4;
        return !done();
    }

private:
    const RaySegment* seg_ = nullptr;
    Float4 o_{0, 0, 0, 0}, d_{0, 0, 0, 0}, inverse_{0, 0, 0, 0};
    int k_ = 0, last_ = -1;
    float kf_ = 0;  // float(k_), kept alongside to save a conversion per step
};

// Several rays marched in turn, a step each: one ray's chain of dependent loads and jumps
// then overlaps the others' work, where a single ray leaves the core waiting.
template <class Visit, std::size_t N>
void marchRays(const VoxelSampler& s, const SkipMap& skip, std::array<RayMarch, N>& rays, std::array<Visit, N>& visit) {
    std::array<bool, N> go;
    std::size_t active = 0;
    for (std::size_t r = 0; r < N; ++r) active += go[r] = !rays[r].done();
    while (active > 0)
        for (std::size_t r = 0; r < N; ++r)
            if (go[r] && !(go[r] = rays[r].step(s, skip, visit[r]))) --active;
}

}  // namespace cbr
