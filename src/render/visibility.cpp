// Visibility per TF component: the one-shot pass, and the compile/evaluate split the
// optimiser uses. Both composite each ray with RayVisibility over the same kept samples and
// add the results in fixed point, where addition is exact and order-free: so they agree to
// the last bit, whatever the thread count or the order rays are worked in.
#include "render/visibility.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "core/error.h"
#include "core/parallel.h"
#include "render/normal_map.h"

namespace cbr {
namespace {

constexpr int kTile = 16;

struct BinOpacity {
    float a;    // corrected opacity
    int comp;   // owning component, or -1
};

std::vector<BinOpacity> opacityTable(const TransferLut& lut, double stepMm) {
    std::vector<BinOpacity> t(lut.rgba.size());
    for (std::size_t i = 0; i < t.size(); ++i)
        t[i] = {correctedOpacity(lut.rgba[i][3], stepMm, lut.referenceStepMm), std::max(-1, int(lut.component[i]))};
    return t;
}

std::size_t componentCount(const TransferLut& lut) {
    int top = -1;
    for (auto c : lut.component) top = std::max(top, int(c));
    return std::size_t(top + 1);
}

std::vector<std::uint8_t> keptBins(const TransferLut& lut) {
    std::vector<std::uint8_t> kept(lut.component.size());
    for (std::size_t i = 0; i < kept.size(); ++i) kept[i] = lut.component[i] >= 0;
    return kept;
}

void checkComponents(const TransferLut& lut, const char* where) {
    checkLut(lut, where);
    if (lut.component.size() != lut.rgba.size()) throw Error("visibility needs the LUT's component table", where);
}

void checkView(const VisibilityOptions& o, const Camera& camera) {
    if (!std::isfinite(o.earlyTermination) || !(o.earlyTermination > 0 && o.earlyTermination <= 1))
        throw Error("early termination threshold must be in (0, 1]", "earlyTermination");
    if (camera.width < 16 || camera.width > 4096 || camera.height < 16 || camera.height > 4096)
        throw Error("image size must be 16..4096 pixels", "camera");
}

// Visibility sums in units of 2^-32: a run's float sum loses nothing noticeable, and 2^63
// units hold the visibility of far more rays than a 4096 x 4096 image has.
using FixedSum = std::int64_t;
constexpr double kFixedUnit = 4294967296.0;

// One ray's compositing. Consecutive samples of one component are summed in a register and
// added to V once per run, which keeps the loop short. A sample of no component is passed
// over, as the one-shot pass never keeps it: a compiled view of a 2D LUT holds samples that
// a later LUT may leave to no component in another gradient row, and they must not split
// the runs around them (each run is rounded once).
struct RayVisibility {
    float t = 1;  // 1 - A(p - dp)
    float acc = 0;
    int cur = -1;

    bool add(const BinOpacity& e, FixedSum* v, float stopTransmittance) {
        if (e.comp < 0) return true;
        if (e.comp != cur) {
            flush(v);
            cur = e.comp;
        }
        acc += e.a * t;
        t *= 1 - e.a;
        return t > stopTransmittance;
    }
    void flush(FixedSum* v) {
        if (cur >= 0) v[cur] += FixedSum(double(acc) * kFixedUnit + 0.5);
        acc = 0;
    }
};

VisibilityResult finish(const std::vector<FixedSum>& perTile, std::size_t components) {
    VisibilityResult r;
    std::vector<FixedSum> total(components, 0);
    for (std::size_t i = 0; i < perTile.size(); ++i) total[i % components] += perTile[i];
    r.visibility.resize(components);
    double sum = 0;
    for (std::size_t m = 0; m < components; ++m) sum += r.visibility[m] = double(total[m]) / kFixedUnit;
    r.shares.assign(components, 0);
    if (sum > 0)
        for (std::size_t m = 0; m < components; ++m) r.shares[m] = r.visibility[m] / sum;
    return r;
}

// Composites rays r0..r1-1 of a compiled view.
void evaluateRays(const CompiledView& view, std::uint32_t r0, std::uint32_t r1, const BinOpacity* table, float stop,
                  FixedSum* v) {
    for (std::uint32_t r = r0; r < r1; ++r) {
        const std::uint16_t* s = view.samples.data() + view.raySamples[r];
        const std::uint16_t* end = view.samples.data() + view.raySamples[r + 1];
        RayVisibility ray;
        while (s != end && ray.add(table[*s++], v, stop)) {
        }
        ray.flush(v);
    }
}

struct Tiles {
    int x, y;
    std::size_t count() const { return std::size_t(x) * y; }
};
Tiles tilesOf(int width, int height) { return {(width + kTile - 1) / kTile, (height + kTile - 1) / kTile}; }

// Rays are marched kRays at a time, as the renderer marches them (marchRays).
constexpr int kRays = 8;

// Calls group(i, j, n) for the pixels of tile `tile` in raster order within the tile, in
// groups of n <= kRays neighbours along a row starting at pixel (i, j).
template <class F>
void forTileRayGroups(const Tiles& tiles, std::size_t tile, int width, int height, F&& group) {
    const int tx = int(tile % tiles.x) * kTile, ty = int(tile / tiles.x) * kTile, x1 = std::min(tx + kTile, width);
    for (int j = ty; j < std::min(ty + kTile, height); ++j)
        for (int i = tx; i < x1; i += kRays) group(i, j, std::min(kRays, x1 - i));
}

// A sample's LUT bin, in the row of its gradient level for a 2D LUT, as the renderer finds it.
struct SampleBin {
    const VoxelSampler* sampler = nullptr;
    BinIndex bin;
    GradientRows rows;
    int operator()(float hu, Float4 p) const {
        const int b = bin(hu);
        return rows.levels ? b + int(rows(sampler->nearestVoxel(p))) : b;
    }
};

// compileView's visitor: collects the bins of a ray's kept samples.
struct KeptBins {
    const std::uint8_t* kept = nullptr;
    const SampleBin* bin = nullptr;
    std::vector<std::uint16_t>* out = nullptr;
    bool operator()(float hu, Float4 p) {
        const int b = (*bin)(hu, p);
        if (kept[b]) out->push_back(std::uint16_t(b));
        return true;
    }
};

// The one-shot pass's visitor: composites a ray's kept samples as they come.
struct CompositeKept {
    const std::uint8_t* kept = nullptr;
    const BinOpacity* table = nullptr;
    const SampleBin* bin = nullptr;
    float stop = 0;
    FixedSum* v = nullptr;
    RayVisibility ray;
    bool operator()(float hu, Float4 p) {
        const int b = (*bin)(hu, p);
        return !kept[b] || ray.add(table[b], v, stop);
    }
};

SkipMap skipMapFor(const BrickMap& bricks, const std::vector<std::uint8_t>& distance) {
    return {distance.empty() ? nullptr : distance.data(), bricks.count, bricks.dims};
}

}  // namespace

CompiledView compileView(const CtVolume& ct, const BrickMap& bricks, const TransferLut& rangeLut, const Camera& camera,
                         const VisibilityOptions& options, const std::uint8_t* levels) {
    checkComponents(rangeLut, "rangeLut");
    checkView(options, camera);
    if (options.emptySpaceSkipping && bricks.dims != ct.geom.dims)
        throw Error("the brick map was built for another volume", "bricks");
    CompiledView view;
    view.huMin = rangeLut.huMin;
    view.huMax = rangeLut.huMax;
    view.bins = rangeLut.rgba.size();
    view.gradientRows = rangeLut.gradientRows;
    view.stepMm = sampleStepMm(ct.geom, options.stepMm);
    view.earlyTermination = options.earlyTermination;
    view.width = camera.width;
    view.height = camera.height;
    view.kept = keptBins(rangeLut);
    const std::vector<std::uint8_t> distance = options.emptySpaceSkipping
                                                   ? brickDistance(bricks, brickOccupancy(bricks, rangeLut, view.kept))
                                                   : std::vector<std::uint8_t>{};
    const SkipMap skip = skipMapFor(bricks, distance);
    const VoxelSampler sampler(ct);
    const SampleBin bin{&sampler, BinIndex(rangeLut), GradientRows(rangeLut, levels)};
    const Tiles tiles = tilesOf(camera.width, camera.height);
    const PixelSegments segments(ct.geom, camera, view.stepMm, options.jitter);

    struct TileStreams {
        std::vector<std::uint32_t> rayLengths;
        std::vector<std::uint16_t> samples;
    };
    std::vector<TileStreams> perTile(tiles.count());
    parallelFor(tiles.count(), options.threads, [&](std::size_t tile) {
        TileStreams& out = perTile[tile];
        std::array<std::vector<std::uint16_t>, kRays> streams;
        forTileRayGroups(tiles, tile, camera.width, camera.height, [&](int i, int j, int n) {
            std::array<RaySegment, kRays> segs;
            std::array<RayMarch, kRays> marches;
            std::array<KeptBins, kRays> visitors;
            for (int r = 0; r < n; ++r) {
                segs[r] = segments(i + r, j);
                marches[r] = RayMarch(segs[r], sampler);
                streams[r].clear();
                visitors[r] = {view.kept.data(), &bin, &streams[r]};
            }
            marchRays(sampler, skip, marches, visitors);
            for (int r = 0; r < n; ++r) {
                if (streams[r].empty()) continue;
                out.rayLengths.push_back(std::uint32_t(streams[r].size()));
                out.samples.insert(out.samples.end(), streams[r].begin(), streams[r].end());
            }
        });
    });

    std::size_t rays = 0, total = 0;
    for (const auto& t : perTile) rays += t.rayLengths.size(), total += t.samples.size();
    view.tileRays.reserve(perTile.size() + 1);
    view.raySamples.reserve(rays + 1);
    view.samples.reserve(total);
    view.raySamples.push_back(0);
    for (auto& t : perTile) {
        view.tileRays.push_back(std::uint32_t(view.raySamples.size() - 1));
        for (auto n : t.rayLengths) view.raySamples.push_back(view.raySamples.back() + n);
        view.samples.insert(view.samples.end(), t.samples.begin(), t.samples.end());
        t = {};
    }
    view.tileRays.push_back(std::uint32_t(view.raySamples.size() - 1));
    return view;
}

CompiledView compileView(const CtVolume& ct, const TransferLut& rangeLut, const Camera& camera,
                         const VisibilityOptions& options) {
    checkComponents(rangeLut, "rangeLut");
    checkView(options, camera);
    BrickMap bricks;
    bricks.dims = ct.geom.dims;
    if (options.emptySpaceSkipping) bricks = buildBrickMap(ct, options.threads);
    NormalMap gradients;
    if (rangeLut.gradientRows > 1) gradients = buildNormalMap(ct, options.threads);
    return compileView(ct, bricks, rangeLut, camera, options, gradients.level.get());
}

VisibilityResult evaluate(const CompiledView& view, const TransferLut& lut, unsigned threads) {
    if (view.tileRays.empty() || view.kept.size() != view.bins) throw Error("the view was never compiled", "view");
    checkComponents(lut, "lut");
    if (lut.huMin != view.huMin || lut.huMax != view.huMax || lut.rgba.size() != view.bins ||
        lut.gradientRows != view.gradientRows)
        throw Error("the LUT's grid (huMin, huMax, size, gradient rows) differs from the compiled view's", "lut");
    for (std::size_t b = 0; b < view.bins; ++b)
        if (!view.kept[b] && lut.rgba[b][3] > 0)
            throw Error("the LUT has opacity outside the TF ranges the view was compiled for", "lut");
    const std::vector<BinOpacity> table = opacityTable(lut, view.stepMm);
    const std::size_t components = componentCount(lut);
    const std::size_t tiles = view.tileRays.size() - 1;
    std::vector<FixedSum> perTile(tiles * components, 0);
    if (components == 0) return finish(perTile, 0);
    const float stop = float(1 - view.earlyTermination);
    parallelFor(tiles, threads, [&](std::size_t tile) {
        // Summed locally: neighbouring tiles' sums share cache lines across threads.
        std::vector<FixedSum> v(components, 0);
        evaluateRays(view, view.tileRays[tile], view.tileRays[tile + 1], table.data(), stop, v.data());
        std::copy(v.begin(), v.end(), perTile.begin() + std::ptrdiff_t(tile * components));
    });
    return finish(perTile, components);
}

VisibilityResult visibility(const CtVolume& ct, const TransferLut& lut, const Camera& camera,
                            const VisibilityOptions& options) {
    checkComponents(lut, "lut");
    checkView(options, camera);
    const double step = sampleStepMm(ct.geom, options.stepMm);
    const std::vector<std::uint8_t> kept = keptBins(lut);
    BrickMap bricks;
    std::vector<std::uint8_t> distance;
    if (options.emptySpaceSkipping) {
        bricks = buildBrickMap(ct, options.threads);
        distance = brickDistance(bricks, brickOccupancy(bricks, lut, kept));
    }
    const SkipMap skip = skipMapFor(bricks, distance);
    const std::vector<BinOpacity> table = opacityTable(lut, step);
    const std::size_t components = componentCount(lut);
    const Tiles tiles = tilesOf(camera.width, camera.height);
    const PixelSegments segments(ct.geom, camera, step, options.jitter);
    std::vector<FixedSum> perTile(tiles.count() * components, 0);
    if (components == 0) return finish(perTile, 0);
    const VoxelSampler sampler(ct);
    NormalMap gradients;
    if (lut.gradientRows > 1) gradients = buildNormalMap(ct, options.threads);
    const SampleBin bin{&sampler, BinIndex(lut), GradientRows(lut, gradients.level.get())};
    const float stop = float(1 - options.earlyTermination);
    parallelFor(tiles.count(), options.threads, [&](std::size_t tile) {
        std::vector<FixedSum> sums(components, 0);  // local, as in evaluate
        FixedSum* v = sums.data();
        forTileRayGroups(tiles, tile, camera.width, camera.height, [&](int i, int j, int n) {
            std::array<RaySegment, kRays> segs;
            std::array<RayMarch, kRays> marches;
            std::array<CompositeKept, kRays> visitors;
            for (int r = 0; r < n; ++r) {
                segs[r] = segments(i + r, j);
                marches[r] = RayMarch(segs[r], sampler);
                visitors[r] = {kept.data(), table.data(), &bin, stop, v, {}};
            }
            marchRays(sampler, skip, marches, visitors);
            for (int r = 0; r < n; ++r) visitors[r].ray.flush(v);
        });
        std::copy(sums.begin(), sums.end(), perTile.begin() + std::ptrdiff_t(tile * components));
    });
    return finish(perTile, components);
}

}  // namespace cbr
