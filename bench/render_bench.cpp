// Google Benchmark for the CPU renderer and the visibility pass (issue 4's speed targets):
// a 512 x 512 DVR of a 512 x 512 x 200 CT-like volume (phantom patient 0 of seed 1,
// resampled; see render_fixture.h) unshaded, shaded (nearest-voxel normals) and shaded with
// smooth normals, and with 2D (gradient-row) LUTs (issue 16), with the brick and normal maps
// built in the call or once beforehand
// (RenderCache), their build times, and the optimiser's pattern on a 256^3 volume seen at
// 256 x 256: one compileView, then evaluations with changing apex opacities. All threads
// of the machine, wall-clock time; run with --benchmark_repetitions and read the medians.
#include <benchmark/benchmark.h>

#include <string>

#include "render/raycaster.h"
#include "render/visibility.h"
#include "render_fixture.h"

using namespace cbr;
using namespace cbr::bench;

namespace {

const CtVolume& bigVolume() {
    static const CtVolume v = benchVolume({512, 512, 200});
    return v;
}
const RenderCache& bigCache() {
    static const RenderCache b = buildRenderCache(bigVolume());
    return b;
}
const CtVolume& cubeVolume() {
    static const CtVolume v = benchVolume({256, 256, 256});
    return v;
}

// The bench TF with a gradient opacity on every tent (a third of its opacity inside
// tissue, all of it from 40 HU/mm on, at borders): a 2D TF as a user would make one.
TransferLut gradientLut() {
    TransferFunction tf = tentTf(benchTents());
    for (TfComponent& c : tf.components) c.gradientOpacity = {{0, 0.3}, {40, 1}};
    return toLut(tf);
}

enum class Tf { oneD, sameRows, gradient };

void dvr(benchmark::State& state, bool shading, bool cached, bool smoothNormals = false, Tf kind = Tf::oneD) {
    const CtVolume& ct = bigVolume();
    const TransferLut lut = kind == Tf::gradient   ? gradientLut()
                            : kind == Tf::sameRows ? sameInEveryRow(tentLut(benchTents()))
                                                   : tentLut(benchTents());
    const Camera cam = makeCamera(ct.geom, benchCameraSpec(512));
    RenderOptions o;
    o.shading = shading;
    o.smoothNormals = smoothNormals;
    const RenderCache& cache = bigCache();
    for (auto _ : state) {
        RgbImage im = cached ? renderDvr(ct, cache, lut, cam, o) : renderDvr(ct, lut, cam, o);
        benchmark::DoNotOptimize(im.rgb.data());
    }
    state.SetLabel("step " + std::to_string(sampleStepMm(ct.geom, 0)).substr(0, 5) + " mm");
}

void BM_DvrUnshaded(benchmark::State& s) { dvr(s, false, false); }
void BM_DvrShaded(benchmark::State& s) { dvr(s, true, false); }
void BM_DvrUnshadedCached(benchmark::State& s) { dvr(s, false, true); }
void BM_DvrShadedCached(benchmark::State& s) { dvr(s, true, true); }
void BM_DvrShadedSmoothNormalsCached(benchmark::State& s) { dvr(s, true, true, true); }
void BM_Dvr2DSameRowsUnshadedCached(benchmark::State& s) { dvr(s, false, true, false, Tf::sameRows); }
void BM_Dvr2DSameRowsShadedCached(benchmark::State& s) { dvr(s, true, true, false, Tf::sameRows); }
void BM_Dvr2DGradientUnshadedCached(benchmark::State& s) { dvr(s, false, true, false, Tf::gradient); }
void BM_Dvr2DGradientShadedCached(benchmark::State& s) { dvr(s, true, true, false, Tf::gradient); }

void BM_BrickMap(benchmark::State& state) {
    const CtVolume& ct = bigVolume();
    for (auto _ : state) benchmark::DoNotOptimize(buildBrickMap(ct).lo.data());
}

void BM_NormalMap(benchmark::State& state) {
    const CtVolume& ct = bigVolume();
    for (auto _ : state) benchmark::DoNotOptimize(buildNormalMap(ct).code.get());
}

Camera cubeCamera() { return makeCamera(cubeVolume().geom, benchCameraSpec(256)); }

void BM_VisibilityCompile(benchmark::State& state) {
    const TransferLut lut = tentLut(benchTents());
    const Camera cam = cubeCamera();
    std::size_t kept = 0;
    for (auto _ : state) kept = compileView(cubeVolume(), lut, cam).samples.size();
    state.SetLabel(std::to_string(kept) + " kept samples");
}

// Apex scales the way a simplex search would vary them: every call a different LUT.
std::vector<TransferLut> optimiserLuts(int n) {
    std::vector<TransferLut> luts;
    for (int i = 0; i < n; ++i) {
        auto tents = benchTents();
        for (std::size_t m = 0; m < tents.size(); ++m) tents[m].apex *= 0.2f + 1.6f * float((i * 7 + m * 3) % 17) / 16;
        luts.push_back(tentLut(tents));
    }
    return luts;
}

void BM_VisibilityEvaluate(benchmark::State& state) {
    const CompiledView view = compileView(cubeVolume(), tentLut(benchTents()), cubeCamera());
    const std::vector<TransferLut> luts = optimiserLuts(16);
    std::size_t i = 0;
    for (auto _ : state) benchmark::DoNotOptimize(evaluate(view, luts[i++ % luts.size()]).shares.data());
}

void BM_VisibilityCompilePlus200Evaluations(benchmark::State& state) {
    const std::vector<TransferLut> luts = optimiserLuts(200);
    const Camera cam = cubeCamera();
    for (auto _ : state) {
        const CompiledView view = compileView(cubeVolume(), luts[0], cam);
        for (const auto& lut : luts) benchmark::DoNotOptimize(evaluate(view, lut).shares.data());
    }
}

void BM_VisibilityOneShot(benchmark::State& state) {
    const TransferLut lut = tentLut(benchTents());
    const Camera cam = cubeCamera();
    for (auto _ : state) benchmark::DoNotOptimize(visibility(cubeVolume(), lut, cam).shares.data());
}

}  // namespace

BENCHMARK(BM_DvrUnshaded)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DvrShaded)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DvrUnshadedCached)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DvrShadedCached)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DvrShadedSmoothNormalsCached)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Dvr2DSameRowsUnshadedCached)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Dvr2DSameRowsShadedCached)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Dvr2DGradientUnshadedCached)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Dvr2DGradientShadedCached)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_BrickMap)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_NormalMap)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_VisibilityCompile)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_VisibilityEvaluate)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_VisibilityCompilePlus200Evaluations)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_VisibilityOneShot)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
