// How viewing rays are sampled, shared by the ray caster and the visibility pass so both see
// exactly the same samples: the sample grid along a pixel's ray (fixed mm steps counted from
// the ray origin, optionally started a per-pixel fraction of a step later: jitter), trilinear
// interpolation of float HU voxels, the nearest-bin LUT index and the opacity correction,
// empty-space skipping over min/max bricks and their octants, and marching a few rays in
// turn to keep the core busy. Compositing is the callers' job.
#pragma once

#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#if defined(__x86_64__)
#include <emmintrin.h>
#endif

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

// Samples at t = (k + startOffset) * stepMm for integer k; the offset is folded into the
// segment's origin, so positions stay origin + k * delta and skipping stays exact. Throws
// Error for a ray that would need 2^24 samples or more.
RaySegment raySegment(const Geometry& volume, const Ray& ray, double stepMm, double startOffset = 0);

// The start offset of pixel (i, j) in [0, 1) of a step: a hash of (i, j), a fixed function of
// the pixel, so renders stay reproducible. Without it, rays of an orthographic view sample on
// common planes, which beat against thin layers of the TF and the voxel grid into wood-grain
// bands; offsets that differ between neighbours turn those bands into fine noise. White
// noise, not a low-discrepancy pattern (interleaved gradient noise was tried): a regular
// pattern beats against smooth surfaces into moire contours of its own.
double pixelJitter(int i, int j);

// The segments of a frame's pixels: for pixel (i, j), the ray through its centre, started
// pixelJitter(i, j) of a step late when `jitter` is set; raySegment of pixelRay up to
// rounding. What every pixel shares (the camera's axes in index space, the eye, a parallel
// view's direction) is worked out once, not per pixel (4% of a frame's instructions).
class PixelSegments {
public:
    PixelSegments(const Geometry& volume, const Camera& camera, double stepMm, bool jitter);
    RaySegment operator()(int i, int j) const;

private:
    Camera camera_;
    double step_;
    bool jitter_;
    std::array<int, 3> dims_{};
    // Index-space images of the eye (a point), and of the camera's right, up and forward
    // (directions: mm along them in index units).
    Vec3 eye_, right_, up_, forward_;
};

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

// Four floats or ints in one SSE/NEON register (GCC and Clang vector extensions): the
// sampler works on (x, y, z, unused) at once.
using Float4 = float __attribute__((vector_size(16)));
using Int4 = int __attribute__((vector_size(16)));
using UInt4 = unsigned __attribute__((vector_size(16)));

// The nearest LUT entry of an intensity within a row, as every sampler of rays computes it.
struct BinIndex {
    float scale = 1, offset = 0, lastBin = 0;
    BinIndex() = default;
    explicit BinIndex(const TransferLut& lut)
        : scale(1 / lut.binWidth()), offset(0.5f - lut.huMin / lut.binWidth()), lastBin(float(lut.huBins() - 1)) {}
    // Clamped in a vector register, where the compiler selects without branching.
    int operator()(float hu) const {
        const Float4 zero{0, 0, 0, 0}, top{lastBin, 0, 0, 0};
        Float4 t{hu * scale + offset, 0, 0, 0};
        t = t > zero ? t : zero;
        t = t < top ? t : top;
        return int(t[0]);
    }
    // Four at once, lane for lane as operator() computes them.
    Int4 four(Float4 hu) const {
        const Float4 zero{0, 0, 0, 0}, top = zero + lastBin;
        Float4 t = hu * scale + offset;
        t = t > zero ? t : zero;
        t = t < top ? t : top;
        return __builtin_convertvector(t, Int4);
    }
};

// Min/max HU per brick of kBrick^3 cells (a cell is the 2x2x2 voxels trilinear sampling
// blends), so each brick's range covers every value a sample inside it can take; and the
// same per octant of a brick (its sub-bricks), so that the parts of an occupied brick that
// a TF leaves clear can be skipped too.
struct BrickMap {
    static constexpr int kBrickShift = 3;
    static constexpr int kBrick = 1 << kBrickShift;
    static constexpr int kSubShift = kBrickShift - 1;
    std::array<int, 3> dims{0, 0, 0};  // voxels of the volume it was built for
    std::array<int, 3> count{0, 0, 0};  // bricks per axis
    std::vector<float> lo, hi;
    // Per brick, its 8 sub-bricks in the order x + 2y + 4z of their halves; an octant past
    // the volume's last cell has lo > hi.
    std::vector<float> subLo, subHi;
};

// `threads` 0 means the hardware's count.
BrickMap buildBrickMap(const CtVolume& ct, unsigned threads = 0);

// Per brick, 1 when some LUT bin that its HU range can reach has activeBin[bin] != 0.
std::vector<std::uint8_t> brickOccupancy(const BrickMap& bricks, const TransferLut& lut,
                                         const std::vector<std::uint8_t>& activeBin);
// Per brick, bit x + 2y + 4z set when that sub-brick is occupied in the same sense: nonzero
// exactly where the brick holds an occupied sub-brick (which brickOccupancy, from the whole
// brick's range, may say of more bricks).
std::vector<std::uint8_t> subBrickOccupancy(const BrickMap& bricks, const TransferLut& lut,
                                            const std::vector<std::uint8_t>& activeBin);

// Per brick, the Chebyshev distance in bricks to the nearest occupied one (0 when occupied
// itself, at most 255): the cube of bricks within distance - 1 of an empty brick is empty,
// so a ray can cross it in one jump.
std::vector<std::uint8_t> brickDistance(const BrickMap& bricks, const std::vector<std::uint8_t>& occupied);


// Four samples taken together, an axis per register (lane k: sample k): their cells (as
// VoxelSampler::cell gives them), fractions and the voxel index of each cell, for visitors
// that need more of a sample than its value.
struct FourCells {
    Int4 x, y, z;
    Float4 fx, fy, fz;
    UInt4 offset;
    Int4 cell(int k) const { return Int4{x[k], y[k], z[k], 0}; }
    Float4 fraction(int k) const { return Float4{fx[k], fy[k], fz[k], 0}; }
};

// Whether a volume of these dims can be ray cast: four samples' voxel indices are computed
// in 32-bit lanes, so it must have under 2^32 voxels. Throws Error otherwise.
void checkAddressable(const std::array<int, 3>& dims);

// Trilinear sampling of float voxels with precomputed strides.
struct VoxelSampler {
    const float* voxels = nullptr;
    int nx = 0, ny = 0, nz = 0;
    std::size_t sy = 0, sz = 0;
    Float4 lastCell{0, 0, 0, 0};  // dims - 2: the highest cell (lower voxel) per axis
    Float4 lastVoxel{0, 0, 0, 0};

    explicit VoxelSampler(const CtVolume& ct)
        : voxels(ct.voxels.data()), nx(ct.geom.dims[0]), ny(ct.geom.dims[1]), nz(ct.geom.dims[2]),
          sy(std::size_t(ct.geom.dims[0])), sz(std::size_t(ct.geom.dims[0]) * std::size_t(ct.geom.dims[1])),
          lastCell{float(nx - 2), float(ny - 2), float(nz - 2), 0},
          lastVoxel{float(nx - 1), float(ny - 1), float(nz - 1), 0} {
        checkAddressable(ct.geom.dims);
    }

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
        const float* v = voxels + offset(c);
        return blend(pairs(v, v + sy), pairs(v + sz, v + sz + sy), f);
    }
    // The samples at o + k[i] * d (i = 0..3), each lane computed exactly as cell() and
    // atCell() compute one sample, with their cells in `at`: an axis per register, so that
    // the cell arithmetic and the blends along y and x are done once for all four.
    Float4 four(Float4 o, Float4 d, Float4 k, FourCells& at) const {
        cells(o, d, k, at);
        return blendFour(at);
    }
    // four()'s cells, fractions and voxel indices without the samples.
    void cells(Float4 o, Float4 d, Float4 k, FourCells& at) const {
        const Float4 px = o[0] + k * d[0], py = o[1] + k * d[1], pz = o[2] + k * d[2];
        at.x = __builtin_convertvector(clampCell(px, lastCell[0]), Int4);
        at.y = __builtin_convertvector(clampCell(py, lastCell[1]), Int4);
        at.z = __builtin_convertvector(clampCell(pz, lastCell[2]), Int4);
        at.fx = px - __builtin_convertvector(at.x, Float4);
        at.fy = py - __builtin_convertvector(at.y, Float4);
        at.fz = pz - __builtin_convertvector(at.z, Float4);
        at.offset = UInt4(at.x) + UInt4(at.y) * unsigned(sy) + UInt4(at.z) * unsigned(sz);
    }
    // What the samples of a ray along one index axis share: on the two axes it does not move
    // along, every sample's cell and fraction (o + k * 0 is o), and their part of the voxel
    // index. `axis` is -1 for a ray that moves along more than one axis (or none).
    struct AxisRay {
        int axis = -1;
        float origin = 0, delta = 0, lastCell = 0;  // on the moving axis
        unsigned stride = 0, base = 0;  // the moving axis' stride and the fixed axes' part of the voxel index
        Int4 cell{0, 0, 0, 0};          // on the fixed axes (the moving axis' lane unused)
        Float4 fraction{0, 0, 0, 0};
    };
    AxisRay axisRay(Float4 o, Float4 d) const {
        AxisRay r;
        const Float4 zero{0, 0, 0, 0};
        const Int4 moves = d != zero;
        if ((moves[0] ? 1 : 0) + (moves[1] ? 1 : 0) + (moves[2] ? 1 : 0) != 1) return r;
        const int a = moves[0] ? 0 : moves[1] ? 1 : 2;
        const unsigned stride[3] = {1, unsigned(sy), unsigned(sz)};
        r.axis = a;
        r.origin = o[a];
        r.delta = d[a];
        r.lastCell = lastCell[a];
        r.stride = stride[a];
        r.cell = cell(o, r.fraction);
        r.cell[a] = 0;
        r.base = unsigned(offset(r.cell));
        return r;
    }
    // four() for a ray along r.axis, lane for lane the same, with the fixed axes' arithmetic
    // done once per ray instead of once per four samples (3% of a front view's instructions).
    Float4 fourAlong(const AxisRay& r, Float4 k, FourCells& at) const {
        const Float4 p = r.origin + k * r.delta;
        const Int4 c = __builtin_convertvector(clampCell(p, r.lastCell), Int4);
        const Float4 f = p - __builtin_convertvector(c, Float4);
        at.x = r.cell[0] + Int4{0, 0, 0, 0};
        at.y = r.cell[1] + Int4{0, 0, 0, 0};
        at.z = r.cell[2] + Int4{0, 0, 0, 0};
        at.fx = r.fraction[0] + Float4{0, 0, 0, 0};
        at.fy = r.fraction[1] + Float4{0, 0, 0, 0};
        at.fz = r.fraction[2] + Float4{0, 0, 0, 0};
        at.offset = r.base + UInt4(c) * r.stride;
        if (const int a = r.axis; a == 0) {
            at.x = c;
            at.fx = f;
        } else if (a == 1) {
            at.y = c;
            at.fy = f;
        } else {
            at.z = c;
            at.fz = f;
        }
        return blendFour(at);
    }
    // The index of the voxel nearest index-space point p, as shading normals and gradient
    // levels are looked up: its cell's corner one up along the axes where p's fraction is at
    // least a half (a true comparison lane is -1).
    std::size_t nearestVoxel(Float4 p) const {
        Float4 f;
        const Int4 c = cell(p, f);  // before `f` is read
        return nearestVoxel(c, f);
    }
    // The same from p's cell and fraction, as cell() gives them.
    std::size_t nearestVoxel(Int4 c, Float4 f) const { return offset(c - (f >= Float4{0.5f, 0.5f, 0.5f, 0.5f})); }
    // The same for four samples' cells.
    UInt4 nearestVoxels(const FourCells& at) const {
        const Float4 half{0.5f, 0.5f, 0.5f, 0.5f};
        return at.offset - UInt4(at.fx >= half) + (UInt4(at.fy >= half) & unsigned(sy)) + (UInt4(at.fz >= half) & unsigned(sz));
    }
    // Positions clamped to [0, last] per lane, as cell() clamps one.
    static Float4 clampCell(Float4 p, float last) {
        const Float4 zero{0, 0, 0, 0};
        const Float4 c = p > zero ? p : zero;
        return c < last ? c : zero + last;
    }
    // The four samples of cells `at`: their corners loaded and blended.
    Float4 blendFour(const FourCells& at) const {
        std::array<Float4, 4> e;  // per sample, its cell's corners blended along z (as blend())
        for (int i = 0; i < 4; ++i) {
            const float* v = voxels + at.offset[i];
            const Float4 lo = pairs(v, v + sy), hi = pairs(v + sz, v + sz + sy);
            e[i] = lo + at.fz[i] * (hi - lo);
        }
        // Transposed to a corner per register: (x0 y0), (x1 y0), (x0 y1), (x1 y1) of the four.
        const Float4 t0 = __builtin_shufflevector(e[0], e[1], 0, 4, 1, 5);
        const Float4 t1 = __builtin_shufflevector(e[2], e[3], 0, 4, 1, 5);
        const Float4 t2 = __builtin_shufflevector(e[0], e[1], 2, 6, 3, 7);
        const Float4 t3 = __builtin_shufflevector(e[2], e[3], 2, 6, 3, 7);
        const Float4 x0y0 = __builtin_shufflevector(t0, t1, 0, 1, 4, 5), x1y0 = __builtin_shufflevector(t0, t1, 2, 3, 6, 7);
        const Float4 x0y1 = __builtin_shufflevector(t2, t3, 0, 1, 4, 5), x1y1 = __builtin_shufflevector(t2, t3, 2, 3, 6, 7);
        const Float4 y0 = x0y0 + at.fy * (x0y1 - x0y0), y1 = x1y0 + at.fy * (x1y1 - x1y0);
        return y0 + at.fx * (y1 - y0);
    }
    // The index of voxel c (non-negative lanes). On x86-64 the two products are one SSE2
    // 32 x 32 -> 64-bit multiply of lanes 0 and 2, which needs sy and sz below 2^32 (a
    // slice of under 2^32 voxels), and c stays in its register.
    std::size_t offset(Int4 c) const {
#if defined(__x86_64__)
        const __m128i yz = _mm_shuffle_epi32(__m128i(c), _MM_SHUFFLE(3, 2, 3, 1));
        const __m128i m = _mm_mul_epu32(yz, _mm_set_epi32(0, int(std::uint32_t(sz)), 0, int(std::uint32_t(sy))));
        return std::size_t(_mm_cvtsi128_si64(_mm_add_epi64(m, _mm_unpackhi_epi64(m, m)))) + unsignedLane(c, 0);
#else
        return unsignedLane(c, 2) * sz + unsignedLane(c, 1) * sy + unsignedLane(c, 0);
#endif
    }
    // Lane a of non-negative c, widened without the sign extension a signed lane would need.
    static std::size_t unsignedLane(Int4 c, int a) { return std::uint32_t(c[a]); }
    // (a[0], a[1], b[0], b[1]) in two 8-byte loads.
    static Float4 pairs(const float* a, const float* b) {
        using Double2 = double __attribute__((vector_size(16)));
        double x, y;
        std::memcpy(&x, a, sizeof x);
        std::memcpy(&y, b, sizeof y);
        return std::bit_cast<Float4>(Double2{x, y});
    }
    // The gradient at index-space point p (HU per voxel along each index axis; lane 3 is 0):
    // central differences of the interpolant one voxel either side of p, (at(p + e) -
    // at(p - e)) / 2 per axis. Inside the volume that equals the voxels' own central
    // differences at the cell's corners (differences(), 12 loads beside the cell's own)
    // blended with p's trilinear weights, instead of six more samples; samples along a ray
    // often share a cell, and then its differences. The outermost cells, whose neighbours
    // those loads would miss, take the six samples.
    struct CellDifferences {
        Float4 loX, hiX, loY, hiY, loZ, hiZ;  // per axis, atCell's corner lanes at z0 and z1
        bool inner = false;
    };
    Float4 gradient(Float4 p) const {
        Float4 f;
        const Int4 c = cell(p, f);
        return gradient(differences(c), c, f);
    }
    CellDifferences differences(Int4 c) const {
        const Int4 one{1, 1, 1, 0};
        const Int4 inner = (c >= one) & (c < __builtin_convertvector(lastCell, Int4));
        CellDifferences d;
        d.inner = inner[0] && inner[1] && inner[2];
        if (!d.inner) return d;
        const float* v = voxels + offset(c);
        Float4 r00, r10, r01, r11;  // voxels x-1 .. x+2 of the cell's four rows
        std::memcpy(&r00, v - 1, sizeof r00);
        std::memcpy(&r10, v + sy - 1, sizeof r10);
        std::memcpy(&r01, v + sz - 1, sizeof r01);
        std::memcpy(&r11, v + sz + sy - 1, sizeof r11);
        d.loX = __builtin_shufflevector(r00, r10, 2, 3, 6, 7) - __builtin_shufflevector(r00, r10, 0, 1, 4, 5);
        d.hiX = __builtin_shufflevector(r01, r11, 2, 3, 6, 7) - __builtin_shufflevector(r01, r11, 0, 1, 4, 5);
        const Float4 lo = pairs(v, v + sy), hi = pairs(v + sz, v + sz + sy);
        d.loY = pairs(v + sy, v + 2 * sy) - pairs(v - sy, v);
        d.hiY = pairs(v + sz + sy, v + sz + 2 * sy) - pairs(v + sz - sy, v + sz);
        d.loZ = hi - pairs(v - sz, v - sz + sy);
        d.hiZ = pairs(v + 2 * sz, v + 2 * sz + sy) - lo;
        return d;
    }
    // The gradient in cell c (with differences d of that cell) at fraction f.
    Float4 gradient(const CellDifferences& d, Int4 c, Float4 f) const {
        if (!d.inner) {
            const Float4 p = __builtin_convertvector(c, Float4) + f;
            const Float4 ex{1, 0, 0, 0}, ey{0, 1, 0, 0}, ez{0, 0, 1, 0};
            return Float4{at(p + ex) - at(p - ex), at(p + ey) - at(p - ey), at(p + ez) - at(p - ez), 0} * 0.5f;
        }
        return Float4{blend(d.loX, d.hiX, f), blend(d.loY, d.hiY, f), blend(d.loZ, d.hiZ, f), 0} * 0.5f;
    }
    // Trilinear weights f applied to a cell's corners, (x0 y0, x1 y0, x0 y1, x1 y1) at z0 and
    // at z1: along z, then y in the low pair, then x.
    static float blend(Float4 lo, Float4 hi, Float4 f) {
        const Float4 e = lo + __builtin_shufflevector(f, f, 2, 2, 2, 2) * (hi - lo);
        const Float4 g = e + __builtin_shufflevector(f, f, 1, 1, 1, 1) * (__builtin_shufflevector(e, e, 2, 3, 2, 3) - e);
        return g[0] + f[0] * (g[1] - g[0]);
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

// The row of a 2D LUT (transfer_lut.h) a sample falls in: that of its nearest voxel's
// gradient level (NormalMap::level), as the offset of the row's first bin. A 1D LUT needs no
// levels, and every sample is in row 0.
struct GradientRows {
    const std::uint8_t* levels = nullptr;  // null for a 1D LUT
    std::array<std::uint32_t, kGradientLevels> start{};
    GradientRows() = default;
    // Throws Error when `lut` has gradient rows and `levels` is null.
    GradientRows(const TransferLut& lut, const std::uint8_t* levels);
    std::uint32_t operator()(std::size_t voxel) const { return start[levels[voxel]]; }
};

// Where samples may be skipped: brickDistance() of the occupied bricks; a null `distance`
// disables skipping.
struct SkipMap {
    const std::uint8_t* distance = nullptr;
    std::array<int, 3> count{0, 0, 0};
    std::array<int, 3> dims{0, 0, 0};
    // subBrickOccupancy() masks, to skip the clear sub-brick of occupied bricks as well;
    // null: occupied bricks are marched whole.
    const std::uint8_t* subOccupied = nullptr;
};

// One ray's march, front to back, a step at a time: a jump over empty bricks (and the empty
// bricks around them), or up to four samples, each passed to visit(hu, p) -> keep going,
// with p the index-space position; or, where the visitor has it, four at once to
// visit.four(hu) -> keep going, hu a Float4 (or visit.four(hu, FourCells) -> keep going),
// which must act as the four calls would, stopping where one of them would. The values are
// exactly those of a march without skipping, since each position is computed from its
// sample number and a sample taken in a group of four equals the one taken alone. Four
// samples are fetched together so that their trilinear loads overlap. Occupancy is looked up once
// where the ray enters a brick (or, with sub-brick masks, a sub-brick), not per sample: the
// samples up to where the ray leaves an occupied one are taken unchecked, so a visitor may
// also see a few samples of an empty one, which are clear by construction.
class RayMarch {
public:
    RayMarch() = default;  // an empty ray
    // A ray of the volume that `s` samples.
    RayMarch(const RaySegment& seg, const VoxelSampler& s)
        : o_{seg.origin[0], seg.origin[1], seg.origin[2], 0}, d_{seg.delta[0], seg.delta[1], seg.delta[2], 0},
          k_(seg.first), last_(seg.last), kf_(float(seg.first)), end_(float(seg.last) + 1), axis_(s.axisRay(o_, d_)) {
        const Float4 zero{0, 0, 0, 0}, ones{1, 1, 1, 1}, forward = d_ > zero ? ones : zero;
        const Float4 infinity{INFINITY, INFINITY, INFINITY, INFINITY};
        inverse_ = d_ != zero ? ones / d_ : zero;
        faceStep_ = 2 * forward - 1;
        faceBase_ = 1 - forward;
        still_ = d_ != zero ? zero : infinity;
        still_[3] = INFINITY;
    }
    bool done() const { return k_ > last_; }

    // One step; false once the ray is finished (past its end, or the visitor said stop).
    template <class Visit>
    bool step(const VoxelSampler& s, const SkipMap& skip, Visit&& visit) {
        Float4 f;
        if (skip.distance && k_ >= checked_) {
            const Float4 p = o_ + kf_ * d_;
            const Int4 c = s.cell(p, f), b = c >> BrickMap::kBrickShift;
            const std::size_t cx = std::size_t(skip.count[0]), cxy = cx * std::size_t(skip.count[1]);
            const std::size_t at = VoxelSampler::unsignedLane(b, 2) * cxy + VoxelSampler::unsignedLane(b, 1) * cx +
                                   VoxelSampler::unsignedLane(b, 0);
            const int reach = skip.distance[at];
            if (reach) return jump(emptyExit(b, float(reach), float(BrickMap::kBrick)));
            if (skip.subOccupied) {
                const unsigned mask = skip.subOccupied[at];
                // A brick whose octants are all occupied is marched whole, as without masks.
                const Int4 h = c >> BrickMap::kSubShift;
                const int exit = mask == 0xFF ? emptyExit(b, 1, float(BrickMap::kBrick))
                                              : emptyExit(h, 1, float(BrickMap::kBrick / 2));
                if (!(mask >> octant(h) & 1)) return jump(exit);
                checked_ = exit > k_ ? exit : k_ + 1;
            } else {
                const int exit = emptyExit(b, 1, float(BrickMap::kBrick));
                checked_ = exit > k_ ? exit : k_ + 1;
            }
        }
        if (k_ + 3 > last_) {  // the ray's last few samples, one by one
            const Float4 p = o_ + kf_ * d_;
            const Int4 c = s.cell(p, f);
            const bool more = visit(s.atCell(c, f), p);
            ++k_;
            kf_ += 1;
            return more && !done();
        }
        const Float4 k = kf_ + Float4{0, 1, 2, 3};  // the same sums as kf_ + 1 etc., in one add
        FourCells at;
        const Float4 v = axis_.axis >= 0 ? s.fourAlong(axis_, k, at) : s.four(o_, d_, k, at);
        if constexpr (requires { visit.four(v, at); }) {
            if (!visit.four(v, at)) return false;
        } else if constexpr (requires { visit.four(v); }) {
            if (!visit.four(v)) return false;
        } else {
            const auto position = [&](int i) { return o_ + k[i] * d_; };
            if (!visit(v[0], position(0)) || !visit(v[1], position(1)) || !visit(v[2], position(2)) ||
                !visit(v[3], position(3)))
                return false;
        }
        k_ += 4;
        kf_ += 4;
        return !done();
    }

private:
    // The octant x + 2y + 4z of sub-brick h within its brick: the parities of its lanes.
    static int octant(Int4 h) {
#if defined(__x86_64__)
        return _mm_movemask_ps(_mm_castsi128_ps(__m128i(h << 31)));  // lane 3 is 0
#else
        return (h[0] & 1) | (h[1] & 1) << 1 | (h[2] & 1) << 2;
#endif
    }

    // Past an empty stretch, to sample `exit` (at least one sample on).
    bool jump(int exit) {
        k_ = exit > k_ ? exit : k_ + 1;
        kf_ = float(k_);  // exact: sample numbers stay below 2^24 (raySegment checks)
        return !done();
    }

    // The sample number at which the ray leaves the cube of blocks (bricks or sub-bricks,
    // `size` cells wide) within `reach` - 1 of block `b`, rounded down so that every sample
    // before it is surely inside; all three axes at once. The cube's faces are not clamped
    // to the volume: samples beyond a face the volume ends before do not exist, and those
    // that rounding puts a hair outside the volume fall in its outermost cells.
    int emptyExit(Int4 b, float reach, float size) const {
        const Float4 bound = (__builtin_convertvector(b, Float4) + reach * faceStep_ + faceBase_) * size;
        Float4 at = (bound - o_) * inverse_ + still_;
        at = at < __builtin_shufflevector(at, at, 1, 0, 3, 2) ? at : __builtin_shufflevector(at, at, 1, 0, 3, 2);
        at = at < __builtin_shufflevector(at, at, 2, 3, 0, 1) ? at : __builtin_shufflevector(at, at, 2, 3, 0, 1);
        const float exit = at[0] < end_ ? at[0] : end_;  // not std::fmin/std::floor: library calls here
        return exit > 0 ? int(exit) : 0;
    }

    Float4 o_{0, 0, 0, 0}, d_{0, 0, 0, 0}, inverse_{0, 0, 0, 0};
    // Per axis, the face of the cube of reach r around block b that the ray leaves by sits at
    // (b + r * faceStep_ + faceBase_) * block size; still_ is +infinity on the axes the ray
    // does not move along (and the unused lane), 0 elsewhere.
    Float4 faceStep_{0, 0, 0, 0}, faceBase_{0, 0, 0, 0}, still_{0, 0, 0, 0};
    int k_ = 0, last_ = -1;
    float kf_ = 0;  // float(k_), kept alongside to save a conversion per step
    float end_ = 0;  // last_ + 1
    int checked_ = 0;  // samples before this one lie in an occupied block already looked up
    VoxelSampler::AxisRay axis_;  // for a ray along an index axis, as most views' rays are
};

// Several rays marched in turn, a step each: one ray's chain of dependent loads and jumps
// then overlaps the others' work, where a single ray leaves the core waiting. A finished
// ray leaves the list of those in turn, so the others are not held up by testing it.
template <class Visit, std::size_t N>
void marchRays(const VoxelSampler& s, const SkipMap& skip, std::array<RayMarch, N>& rays, std::array<Visit, N>& visit) {
    std::array<std::size_t, N> live;
    std::size_t n = 0;
    for (std::size_t r = 0; r < N; ++r)
        if (!rays[r].done()) live[n++] = r;
    while (n > 0)
        for (std::size_t i = 0; i < n;) {
            const std::size_t r = live[i];
            if (rays[r].step(s, skip, visit[r]))
                ++i;
            else
                live[i] = live[--n];
        }
}

}  // namespace cbr
