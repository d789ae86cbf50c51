// Google Benchmark for the visibility optimisation (issue 4: within 1 s on a 256^3 volume
// at a 256^2 view, 2 cores): the whole optimiseVisibility call, compiling the view once and
// running Nelder-Mead (NLopt) to uniform targets, with a single one-shot visibility pass in
// the same process as the baseline. Counters: visibility passes and the residual reached.
#include <benchmark/benchmark.h>

#include "design/tf_design.h"
#include "render_fixture.h"
#include "tf/targets.h"

using namespace cbr;

namespace {

const CtVolume& volume() {
    static const CtVolume v = bench::benchVolume({256, 256, 256});
    return v;
}

// The fixture's tents with every apex at the method's initial 0.3.
TransferFunction benchTf() {
    TransferFunction tf = bench::tentTf(bench::benchTents());
    setApexOpacities(tf, std::vector<double>(tf.components.size(), kInitialApexOpacity));
    return tf;
}

Camera view() { return makeCamera(volume().geom, bench::benchCameraSpec(256)); }

void BM_OptimiseUniformTargets(benchmark::State& state) {
    const TransferFunction tf = benchTf();
    OptimiseResult r;
    for (auto _ : state) {
        r = optimiseVisibility(tf, uniformTargets(tf), visibilitySharesFor(volume(), tf, view(), {}));
        benchmark::DoNotOptimize(r);
    }
    state.counters["passes"] = r.evaluations;
    state.counters["residual"] = r.residual;
}

void BM_OneVisibilityPassBaseline(benchmark::State& state) {
    const TransferLut lut = toLut(benchTf());
    for (auto _ : state) benchmark::DoNotOptimize(visibility(volume(), lut, view(), {}));
}

}  // namespace

BENCHMARK(BM_OptimiseUniformTargets)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK(BM_OneVisibilityPassBaseline)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK_MAIN();
