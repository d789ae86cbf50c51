// Sample grids along viewing rays, LUT checks, min/max bricks and their distance map, and the
// job scheduler.
#include "render/ray_march.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include "core/error.h"
#include "core/parallel.h"

namespace cbr {

double sampleStepMm(const Geometry& g, double requestedMm) {
    const double finest = std::min({g.spacing.x, g.spacing.y, g.spacing.z});
    if (requestedMm == 0) return 0.5 * finest;
    if (!std::isfinite(requestedMm) || requestedMm < 0) throw Error("sample step must be a positive number of mm", "stepMm");
    if (requestedMm < finest / 100) throw Error("sample step is under 1/100 of the voxel spacing", "stepMm");
    return requestedMm;
}

void checkAddressable(const std::array<int, 3>& dims) {
    if (std::uint64_t(dims[0]) * std::uint64_t(dims[1]) * std::uint64_t(dims[2]) >= (std::uint64_t(1) << 32))
        throw Error("a volume of 2^32 voxels or more cannot be ray cast (" + std::to_string(dims[0]) + " x " +
                        std::to_string(dims[1]) + " x " + std::to_string(dims[2]) + ")",
                    "volume");
}

namespace {

// The samples of the ray from index point o along d (index units per mm) in the volume box.
RaySegment indexSegment(Vec3 o, Vec3 d, const std::array<int, 3>& dims, double stepMm) {
    RaySegment s;
    const auto t = clipInIndexSpace(o, d, dims);
    if (!t) return s;
    for (int a = 0; a < 3; ++a) {
        s.origin[a] = float(o[a]);
        s.delta[a] = float(stepMm * d[a]);
    }
    // Sample numbers are carried in floats, exact below 2^24.
    if ((*t)[1] / stepMm >= double(1 << 24)) throw Error("sample step too small for this view", "stepMm");
    s.first = int(std::ceil((*t)[0] / stepMm));
    s.last = int(std::floor((*t)[1] / stepMm));
    return s;
}

}  // namespace

RaySegment raySegment(const Geometry& g, const Ray& ray, double stepMm, double startOffset) {
    return indexSegment(g.physicalToIndex(ray.at(startOffset * stepMm)), indexDirection(g, ray.direction), g.dims, stepMm);
}

namespace {

// The PCG hash (Jarzynski and Olano 2020): one LCG step and a permutation of its output.
std::uint32_t pcgHash(std::uint32_t v) {
    const std::uint32_t state = v * 747796405u + 2891336453u;
    const std::uint32_t word = ((state >> ((state >> 28) + 4)) ^ state) * 277803737u;
    return (word >> 22) ^ word;
}

}  // namespace

double pixelJitter(int i, int j) {
    const std::uint32_t h = pcgHash(std::uint32_t(i) ^ pcgHash(std::uint32_t(j)));
    return double(h >> 8) / double(1 << 24);
}

PixelSegments::PixelSegments(const Geometry& g, const Camera& camera, double stepMm, bool jitter)
    : camera_(camera), step_(stepMm), jitter_(jitter),
      dims_(g.dims),
      eye_(g.physicalToIndex(camera.eye)), right_(indexDirection(g, camera.right)), up_(indexDirection(g, camera.up)),
      forward_(indexDirection(g, camera.forward)) {}

RaySegment PixelSegments::operator()(int i, int j) const {
    // pixelRay in index space: a parallel view moves the origin, a perspective one turns the
    // direction (normalised in mm, as pixelRay does, then mapped).
    const double u = (i + 0.5 - 0.5 * camera_.width) * camera_.pixelSize, v = (0.5 * camera_.height - (j + 0.5)) * camera_.pixelSize;
    Vec3 o = eye_, d = forward_;
    if (camera_.projection == Projection::orthographic) {
        o = eye_ + u * right_ + v * up_;
    } else {
        const Vec3 mm = camera_.forward + u * camera_.right + v * camera_.up;
        d = (forward_ + u * right_ + v * up_) * (1 / norm(mm));
    }
    if (jitter_) o = o + d * (pixelJitter(i, j) * step_);
    return indexSegment(o, d, dims_, step_);
}

void checkLut(const TransferLut& lut, const char* where) {
    if (lut.rgba.size() < 2 || lut.rgba.size() > 65536) throw Error("a transfer LUT needs 2..65536 entries", where);
    if (!std::isfinite(lut.huMin) || !std::isfinite(lut.huMax) || !(lut.huMax > lut.huMin))
        throw Error("a transfer LUT needs finite huMin < huMax", where);
    if (!std::isfinite(lut.referenceStepMm) || !(lut.referenceStepMm > 0))
        throw Error("a transfer LUT needs a positive reference step", where);
    for (const auto& e : lut.rgba)
        for (float c : e)
            if (!(c >= 0 && c <= 1)) throw Error("transfer LUT colours and opacities must lie in [0, 1]", where);
    if (!lut.component.empty() && lut.component.size() != lut.rgba.size())
        throw Error("a transfer LUT's component table must have one entry per bin", where);
    if (!std::has_single_bit(lut.gradientRows) || lut.gradientRows > std::size_t(kGradientLevels) ||
        lut.rgba.size() % lut.gradientRows != 0 || lut.huBins() < 2)
        throw Error("a transfer LUT needs 1..256 gradient rows (a power of two) of at least 2 entries each", where);
}

GradientRows::GradientRows(const TransferLut& lut, const std::uint8_t* levelMap) {
    if (lut.gradientRows == 1) return;
    if (!levelMap) throw Error("a 2D transfer LUT needs the volume's gradient levels", "levels");
    levels = levelMap;
    for (int l = 0; l < kGradientLevels; ++l) start[std::size_t(l)] = std::uint32_t(lut.rowStart(std::uint8_t(l)));
}

BrickMap buildBrickMap(const CtVolume& ct, unsigned threads) {
    constexpr int kSub = BrickMap::kBrick / 2;
    BrickMap m;
    m.dims = ct.geom.dims;
    for (int a = 0; a < 3; ++a) {
        if (m.dims[a] < 2) throw Error("the volume needs at least 2 voxels along every axis", "volume");
        m.count[a] = (m.dims[a] - 2) / BrickMap::kBrick + 1;  // bricks over cells 0..dims-2
    }
    const std::size_t n = std::size_t(m.count[0]) * m.count[1] * m.count[2];
    m.lo.assign(n, 0);
    m.hi.assign(n, 0);
    m.subLo.assign(8 * n, INFINITY);
    m.subHi.assign(8 * n, -INFINITY);
    const int nx = m.dims[0], ny = m.dims[1], nz = m.dims[2];
    const std::size_t sy = nx, sz = std::size_t(nx) * ny;
    const int halvesX = 2 * m.count[0];
    // One job per brick slab. A sub-brick's cells c..c+3 blend voxels c..c+4: one voxel of
    // overlap with the next; cells start at 0 and end at dims-2.
    parallelFor(std::size_t(m.count[2]), threads, [&](std::size_t bk) {
        // Per sub-brick along the row: the first four voxels of its window four at a time,
        // the fifth (and any window cut short by the volume's end) one by one.
        const Float4 inf4{INFINITY, INFINITY, INFINITY, INFINITY};
        std::vector<Float4> lo4(static_cast<std::size_t>(halvesX)), hi4(static_cast<std::size_t>(halvesX));
        std::vector<float> lo1(static_cast<std::size_t>(halvesX)), hi1(static_cast<std::size_t>(halvesX));
        const int whole = nx >= kSub + 1 ? std::min(halvesX, (nx - kSub - 1) / kSub + 1) : 0;  // windows inside the row
        for (int hz = 0; hz < 2; ++hz) {
            const int z0 = int(bk) * BrickMap::kBrick + hz * kSub, z1 = std::min(z0 + kSub, nz - 1);
            if (z0 > nz - 2) break;
            for (int hy = 0; hy < 2 * m.count[1]; ++hy) {
                const int y0 = hy * kSub, y1 = std::min(y0 + kSub, ny - 1);
                if (y0 > ny - 2) break;
                std::fill(lo4.begin(), lo4.end(), inf4);
                std::fill(hi4.begin(), hi4.end(), -inf4);
                std::fill(lo1.begin(), lo1.end(), INFINITY);
                std::fill(hi1.begin(), hi1.end(), -INFINITY);
                for (int z = z0; z <= z1; ++z)
                    for (int y = y0; y <= y1; ++y) {
                        const float* row = ct.voxels.data() + z * sz + y * sy;
                        for (int hx = 0; hx < whole; ++hx) {
                            Float4 a;
                            std::memcpy(&a, row + hx * kSub, sizeof a);
                            // As std::min/max: the accumulator wins unless the voxel is beyond it.
                            lo4[hx] = a < lo4[hx] ? a : lo4[hx];
                            hi4[hx] = a > hi4[hx] ? a : hi4[hx];
                            lo1[hx] = std::min(lo1[hx], row[hx * kSub + kSub]);
                            hi1[hx] = std::max(hi1[hx], row[hx * kSub + kSub]);
                        }
                        for (int hx = whole; hx < halvesX && hx * kSub <= nx - 2; ++hx)
                            for (int x = hx * kSub; x <= std::min(hx * kSub + kSub, nx - 1); ++x) {
                                lo1[hx] = std::min(lo1[hx], row[x]);
                                hi1[hx] = std::max(hi1[hx], row[x]);
                            }
                    }
                const std::size_t brickRow = (bk * m.count[1] + std::size_t(hy / 2)) * m.count[0];
                for (int hx = 0; hx < halvesX && hx * kSub <= nx - 2; ++hx) {
                    const std::size_t at = 8 * (brickRow + std::size_t(hx / 2)) + std::size_t(hx % 2 + 2 * (hy % 2) + 4 * hz);
                    const Float4 l = lo4[hx], h = hi4[hx];
                    m.subLo[at] = std::min({lo1[hx], l[0], l[1], l[2], l[3]});
                    m.subHi[at] = std::max({hi1[hx], h[0], h[1], h[2], h[3]});
                }
            }
        }
        for (std::size_t b = bk * m.count[1] * m.count[0]; b < (bk + 1) * m.count[1] * m.count[0]; ++b) {
            m.lo[b] = *std::min_element(m.subLo.begin() + std::ptrdiff_t(8 * b), m.subLo.begin() + std::ptrdiff_t(8 * b + 8));
            m.hi[b] = *std::max_element(m.subHi.begin() + std::ptrdiff_t(8 * b), m.subHi.begin() + std::ptrdiff_t(8 * b + 8));
        }
    });
    return m;
}

namespace {

// Whether some bin of the HU range [lo, hi] is active, by activeBefore[b] (the active bins
// among 0..b-1) in O(1).
struct RangeActivity {
    std::vector<std::uint32_t> activeBefore;
    BinIndex bin;
    // A 2D LUT's HU bin counts as active when it is in some gradient row: the brick map
    // holds no gradients.
    RangeActivity(const TransferLut& lut, const std::vector<std::uint8_t>& activeBin)
        : activeBefore(lut.huBins() + 1, 0), bin(lut) {
        if (activeBin.size() != lut.rgba.size()) throw Error("one activity flag per LUT bin is needed", "activeBin");
        const std::size_t n = lut.huBins();
        for (std::size_t b = 0; b < n; ++b) {
            bool any = false;
            for (std::size_t r = 0; r < lut.gradientRows && !any; ++r) any = activeBin[r * n + b] != 0;
            activeBefore[b + 1] = activeBefore[b] + (any ? 1 : 0);
        }
    }
    bool operator()(float lo, float hi) const {
        if (!(lo <= hi)) return false;  // no cells
        // Widened by far more than trilinear rounding, and than a sample that float rounding
        // puts a hair across the brick's face can differ from the face, so a skipped brick is
        // surely empty.
        const float margin = 0.5f + 1e-5f * std::max(std::abs(lo), std::abs(hi));
        const int b0 = bin(lo - margin), b1 = bin(hi + margin);
        return activeBefore[std::size_t(b1) + 1] > activeBefore[std::size_t(b0)];
    }
};

}  // namespace

std::vector<std::uint8_t> brickOccupancy(const BrickMap& bricks, const TransferLut& lut,
                                         const std::vector<std::uint8_t>& activeBin) {
    const RangeActivity active(lut, activeBin);
    std::vector<std::uint8_t> occupied(bricks.lo.size());
    for (std::size_t i = 0; i < occupied.size(); ++i) occupied[i] = active(bricks.lo[i], bricks.hi[i]);
    return occupied;
}

std::vector<std::uint8_t> subBrickOccupancy(const BrickMap& bricks, const TransferLut& lut,
                                            const std::vector<std::uint8_t>& activeBin) {
    if (bricks.subLo.size() != 8 * bricks.lo.size()) throw Error("the brick map has no sub-bricks", "bricks");
    const RangeActivity active(lut, activeBin);
    std::vector<std::uint8_t> masks(bricks.lo.size(), 0);
    for (std::size_t i = 0; i < masks.size(); ++i) {
        if (!active(bricks.lo[i], bricks.hi[i])) continue;
        for (std::size_t o = 0; o < 8; ++o)
            if (active(bricks.subLo[8 * i + o], bricks.subHi[8 * i + o])) masks[i] |= std::uint8_t(1u << o);
    }
    return masks;
}

std::vector<std::uint8_t> brickDistance(const BrickMap& bricks, const std::vector<std::uint8_t>& occupied) {
    const int nx = bricks.count[0], ny = bricks.count[1], nz = bricks.count[2];
    std::vector<std::uint8_t> d(occupied.size());
    for (std::size_t i = 0; i < d.size(); ++i) d[i] = occupied[i] ? 0 : 255;
    // Two chamfer passes over the 26-neighbourhood with unit steps give the exact Chebyshev
    // distance: forwards from the 13 neighbours already visited, then backwards.
    auto pass = [&](int sign) {
        const int z0 = sign > 0 ? 0 : nz - 1, y0 = sign > 0 ? 0 : ny - 1, x0 = sign > 0 ? 0 : nx - 1;
        for (int z = z0; z >= 0 && z < nz; z += sign)
            for (int y = y0; y >= 0 && y < ny; y += sign)
                for (int x = x0; x >= 0 && x < nx; x += sign) {
                    const std::size_t at = (std::size_t(z) * ny + y) * nx + x;
                    int best = d[at];
                    for (int dz = -1; dz <= 0; ++dz)
                        for (int dy = -1; dy <= 1; ++dy)
                            for (int dx = -1; dx <= 1; ++dx) {
                                if (dz == 0 && (dy > 0 || (dy == 0 && dx >= 0))) continue;  // not yet visited
                                const int qz = z + sign * dz, qy = y + sign * dy, qx = x + sign * dx;
                                if (qz < 0 || qz >= nz || qy < 0 || qy >= ny || qx < 0 || qx >= nx) continue;
                                best = std::min(best, d[(std::size_t(qz) * ny + qy) * nx + qx] + 1);
                            }
                    d[at] = std::uint8_t(std::min(best, 255));
                }
    };
    pass(1);
    pass(-1);
    return d;
}

}  // namespace cbr
