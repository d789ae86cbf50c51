// Google Benchmark for src/features/: the image stage's per-query cost, i.e. features of
// the two co-planar images of a query (one batch of 2, fitted to 224 x 224) with the
// default CNN, the smallest shared CNN and the model-free builtin-v1, and the preprocessing
// alone. Aggregates over 7 repetitions of wall time (OpenCV runs two threads); read the
// median. The models come from CBRTF_SHARED_DIR/models (or $CBRTF_MODEL_PATH).
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <vector>

#include "features/extractor.h"

using namespace cbr;

namespace {

// A 512 x 512 axial slice at 0.7 mm and a 512 x 120 coronal one at 0.7 x 2.5 mm, the
// shapes of a query's image pair on a typical abdominal CT.
SliceImage querySlice(int width, int height, double uSpacing, double vSpacing) {
    SliceImage s;
    s.width = width;
    s.height = height;
    s.uSpacing = uSpacing;
    s.vSpacing = vSpacing;
    for (int r = 0; r < height; ++r)
        for (int c = 0; c < width; ++c) {
            const double x = (c - width / 2.0) * uSpacing / 160, y = (r - height / 2.0) * vSpacing / 120;
            const double d = x * x + y * y;
            s.pixels.push_back(d > 1 ? -1000.0f : static_cast<float>(40 + 200 * std::sin(17 * x) * std::cos(11 * y)));
        }
    return s;
}

const std::vector<SliceImage>& queryPair() {
    static const std::vector<SliceImage> pair = {querySlice(512, 512, 0.7, 0.7), querySlice(512, 120, 0.7, 2.5)};
    return pair;
}

std::string modelPath(const std::string& file) {
    const std::filesystem::path shared = std::filesystem::path(CBRTF_SHARED_DIR) / "models" / file;
    return std::filesystem::exists(shared) ? shared.string() : file;  // else findModel's search path
}

void runQueryPair(benchmark::State& state, const ExtractorSpec& spec) {
    std::unique_ptr<FeatureExtractor> ex;
    try {
        ex = makeExtractor(spec);
    } catch (const std::exception& e) {
        state.SkipWithError(e.what());
        return;
    }
    const std::vector<const SliceImage*> batch = {&queryPair()[0], &queryPair()[1]};
    ex->extract(batch);  // warm-up: first-pass allocations
    for (auto _ : state) benchmark::DoNotOptimize(ex->extract(batch));
    state.SetLabel(ex->info().id);
}

void BM_QueryPairDefaultCnn(benchmark::State& state) {
    ExtractorSpec spec = defaultExtractorSpec();
    spec.model = modelPath(spec.model);
    runQueryPair(state, spec);
}

void BM_QueryPairSmallestCnn(benchmark::State& state) {
    runQueryPair(state, presetSpec(modelPath("mobilenet_v1_0.25_128.onnx")));
}

void BM_QueryPairBuiltin(benchmark::State& state) { runQueryPair(state, builtinExtractorSpec()); }

// The preprocessing alone (window, square pixels, fit to 224), to tell it from the network.
void BM_QueryPairFitOnly(benchmark::State& state) {
    for (auto _ : state)
        for (const SliceImage& s : queryPair()) benchmark::DoNotOptimize(fitSlice(s, HuWindow{}, 224));
}

void asQueryBenchmark(benchmark::internal::Benchmark* b) {
    b->Unit(benchmark::kMillisecond)->Repetitions(7)->ReportAggregatesOnly(true)->UseRealTime();
}

}  // namespace

BENCHMARK(BM_QueryPairDefaultCnn)->Apply(asQueryBenchmark);
BENCHMARK(BM_QueryPairSmallestCnn)->Apply(asQueryBenchmark);
BENCHMARK(BM_QueryPairBuiltin)->Apply(asQueryBenchmark);
BENCHMARK(BM_QueryPairFitOnly)->Apply(asQueryBenchmark);

BENCHMARK_MAIN();
