// Sample grids along viewing rays, LUT checks, min/max bricks and their distance map, and the
// job scheduler.
#include "render/ray_march.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <mutex>
#include <thread>

#include "core/error.h"

namespace cbr {

double sampleStepMm(const Geometry& g, double requestedMm) {
    const double finest = std::min({g.spacing.x, g.spacing.y, g.spacing.z});
    if (requestedMm == 0) return 0.5 * finest;
    if (!std::isfinite(requestedMm) || requestedMm < 0) throw Error("sample step must be a positive number of mm", "stepMm");
    if (requestedMm < finest / 100) throw Error("sample step is under 1/100 of the voxel spacing", "stepMm");
    return requestedMm;
}

RaySegment raySegment(const Geometry& g, const Ray& ray, double stepMm) {
    RaySegment s;
    const auto clipped = clipToVolume(ray, g);
    if (!clipped) return s;
    const Vec3 o = g.physicalToIndex(ray.origin);
    for (int a = 0; a < 3; ++a) {
        s.origin[a] = float(o[a]);
        s.delta[a] = float(stepMm * dot(ray.direction, g.axisDirection(a)) / g.spacing[a]);
    }
    // Sample numbers are carried in floats, exact below 2^24.
    if (clipped->tExit / stepMm >= double(1 << 24)) throw Error("sample step too small for this view", "stepMm");
    s.first = int(std::ceil(clipped->tEntry / stepMm));
    s.last = int(std::floor(clipped->tExit / stepMm));
    return s;
}

RaySegment pixelSegment(const Geometry& g, const Camera& camera, int i, int j, double stepMm) {
    return raySegment(g, pixelRay(camera, i + 0.5, j + 0.5), stepMm);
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
}

void parallelJobs(std::size_t count, unsigned threads, const std::function<void(std::size_t)>& job) {
    if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
    threads = unsigned(std::min<std::size_t>(threads, std::max<std::size_t>(count, 1)));
    std::atomic<std::size_t> next{0};
    std::exception_ptr failure;
    std::mutex m;
    auto work = [&] {
        try {
            for (std::size_t i; (i = next.fetch_add(1)) < count;) job(i);
        } catch (...) {
            std::lock_guard lock(m);
            if (!failure) failure = std::current_exception();
            next = count;
        }
    };
    std::vector<std::thread> pool;  // the calling thread is one of the workers
    for (unsigned t = 1; t < threads; ++t) pool.emplace_back(work);
    work();
    for (auto& t : pool) t.join();
    if (failure) std::rethrow_exception(failure);
}

BrickMap buildBrickMap(const CtVolume& ct, unsigned threads) {
    BrickMap m;
    m.dims = ct.geom.dims;
    for (int a = 0; a < 3; ++a) {
        if (m.dims[a] < 2) throw Error("the volume needs at least 2 voxels along every axis", "volume");
        m.count[a] = (m.dims[a] - 2) / BrickMap::kBrick + 1;  // bricks over cells 0..dims-2
    }
    const std::size_t n = std::size_t(m.count[0]) * m.count[1] * m.count[2];
    m.lo.assign(n, 0);
    m.hi.assign(n, 0);
    const int nx = m.dims[0], ny = m.dims[1], nz = m.dims[2];
    const std::size_t sy = nx, sz = std::size_t(nx) * ny;
    // One job per brick slab: the voxels of slab bk span z = 8bk..8bk+8, one voxel of overlap.
    parallelJobs(std::size_t(m.count[2]), threads, [&](std::size_t bk) {
        const int z0 = int(bk) * BrickMap::kBrick, z1 = std::min(z0 + BrickMap::kBrick, nz - 1);
        std::vector<float> rowLo(std::size_t(m.count[0])), rowHi(std::size_t(m.count[0]));
        for (int bj = 0; bj < m.count[1]; ++bj) {
            const int y0 = bj * BrickMap::kBrick, y1 = std::min(y0 + BrickMap::kBrick, ny - 1);
            std::fill(rowLo.begin(), rowLo.end(), INFINITY);
            std::fill(rowHi.begin(), rowHi.end(), -INFINITY);
            for (int z = z0; z <= z1; ++z)
                for (int y = y0; y <= y1; ++y) {
                    const float* row = ct.voxels.data() + z * sz + y * sy;
                    for (int bi = 0; bi < m.count[0]; ++bi) {
                        const int x0 = bi * BrickMap::kBrick, x1 = std::min(x0 + BrickMap::kBrick, nx - 1);
                        float lo = rowLo[bi], hi = rowHi[bi];
                        for (int x = x0; x <= x1; ++x) {
                            lo = std::min(lo, row[x]);
                            hi = std::max(hi, row[x]);
                        }
                        rowLo[bi] = lo;
                        rowHi[bi] = hi;
                    }
                }
            const std::size_t base = (bk * m.count[1] + bj) * m.count[0];
            std::copy(rowLo.begin(), rowLo.end(), m.lo.begin() + base);
            std::copy(rowHi.begin(), rowHi.end(), m.hi.begin() + base);
        }
    });
    return m;
}

std::vector<std::uint8_t> brickOccupancy(const BrickMap& bricks, const TransferLut& lut,
                                         const std::vector<std::uint8_t>& activeBin) {
    if (activeBin.size() != lut.rgba.size()) throw Error("one activity flag per LUT bin is needed", "activeBin");
    // activeBefore[b]: active bins among 0..b-1, so a bin range is tested in O(1).
    std::vector<std::uint32_t> activeBefore(activeBin.size() + 1, 0);
    for (std::size_t b = 0; b < activeBin.size(); ++b) activeBefore[b + 1] = activeBefore[b] + (activeBin[b] ? 1 : 0);
    const BinIndex bin(lut);
    std::vector<std::uint8_t> occupied(bricks.lo.size());
    for (std::size_t i = 0; i < occupied.size(); ++i) {
        // Widened by far more than trilinear rounding, and than a sample that float rounding
        // puts a hair across the brick's face can differ from the face, so a skipped brick is
        // surely empty.
        const float margin = 0.5f + 1e-5f * std::max(std::abs(bricks.lo[i]), std::abs(bricks.hi[i]));
        const int b0 = bin(bricks.lo[i] - margin), b1 = bin(bricks.hi[i] + margin);
        occupied[i] = activeBefore[std::size_t(b1) + 1] > activeBefore[std::size_t(b0)];
    }
    return occupied;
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
