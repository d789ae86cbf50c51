// Google Benchmark for src/profile/: one query's top-1 among a KB-sized collection of
// CT-like profiles (3840, 100-400 samples), exhaustive against pruned exact DTW, ED, and
// classic DTW; per-pair costs; and how often classic DTW disagrees with the exact objective.
// Each repetition runs every query once; the aggregates are over 5 repetitions.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstddef>
#include <vector>

#include "profile/search.h"
#include "support/synthetic_profiles.h"

using namespace cbr;

namespace {

constexpr std::size_t kKbSize = 3840;
constexpr int kQueries = 8;   // timed
constexpr int kProbes = 40;   // for the disagreement counts

struct Collection {
    ProfileStore kb;
    // From the same anatomies, not in the KB.
    std::vector<std::vector<float>> queries, probes;
};

const Collection& collection() {
    static const Collection c = [] {
        const std::vector<std::vector<float>> all = syntheticCtProfiles(kKbSize + kQueries + kProbes, 2024);
        Collection made;
        for (std::size_t k = 0; k < kKbSize; ++k) made.kb.add(all[k]);
        made.queries.assign(all.begin() + kKbSize, all.begin() + kKbSize + kQueries);
        made.probes.assign(all.begin() + kKbSize + kQueries, all.end());
        return made;
    }();
    return c;
}

void runQueries(benchmark::State& state, const ProfileSearch& search) {
    const Collection& c = collection();
    int q = 0;
    for (auto _ : state) benchmark::DoNotOptimize(search.searchKnn(c.queries[q++ % kQueries], 1));
}

void BM_DtwExhaustive(benchmark::State& state) {
    runQueries(state, ExhaustiveSearch(collection().kb, {}, int(state.range(0))));
}

void BM_DtwPruned(benchmark::State& state) {
    const Collection& c = collection();
    const PrunedDtwSearch search(c.kb, {}, int(state.range(0)));
    PruneStats sum;
    int q = 0;
    for (auto _ : state) {
        PruneStats s;
        benchmark::DoNotOptimize(search.search(c.queries[q++ % kQueries], 1, {}, &s));
        sum.valueBound += s.valueBound;
        sum.abandoned += s.abandoned;
        sum.computed += s.computed;
        sum.staircases += s.staircases;
    }
    state.counters["valueBound"] = benchmark::Counter(double(sum.valueBound), benchmark::Counter::kAvgIterations);
    state.counters["abandoned"] = benchmark::Counter(double(sum.abandoned), benchmark::Counter::kAvgIterations);
    state.counters["computed"] = benchmark::Counter(double(sum.computed), benchmark::Counter::kAvgIterations);
    state.counters["staircases"] = benchmark::Counter(double(sum.staircases), benchmark::Counter::kAvgIterations);
}

void BM_Ed(benchmark::State& state) {
    runQueries(state, ExhaustiveSearch(collection().kb, {ProfileMetric::ed, {}, 0}, int(state.range(0))));
}

void BM_ClassicDtwExhaustive(benchmark::State& state) {
    const ProfileSpace classic{ProfileMetric::dtw, {DtwObjective::classic, -1}, 0};
    runQueries(state, ExhaustiveSearch(collection().kb, classic, int(state.range(0))));
}

// One distance between a query and KB profiles in turn.
void BM_DtwPair(benchmark::State& state) {
    const Collection& c = collection();
    const DtwOptions options{state.range(0) ? DtwObjective::classic : DtwObjective::exact, -1};
    std::size_t k = 0;
    for (auto _ : state) {
        benchmark::DoNotOptimize(dtwDistance(c.queries[k % kQueries], c.kb[k % kKbSize], options));
        ++k;
    }
    state.SetLabel(state.range(0) ? "classic" : "exact");
}

// Pairs whose classic distance differs from the exact one (and by how much), pairs whose
// exact optimum is a staircase path (no diagonal step), and probes whose top-1 differs.
void BM_ClassicDisagreement(benchmark::State& state) {
    const Collection& c = collection();
    const ProfileSpace classic{ProfileMetric::dtw, {DtwObjective::classic, -1}, 0};
    const PrunedDtwSearch exact(c.kb, {}, 2);
    const ExhaustiveSearch classicSearch(c.kb, classic, 2);
    for (auto _ : state) {
        int pairs = 0, differ = 0, staircase = 0, top1Differs = 0;
        double excess = 0;
        for (int p = 0; p < kProbes; ++p) {
            const std::vector<float>& probe = c.probes[p];
            for (std::size_t k = std::size_t(p); k < kKbSize; k += 64) {
                const DtwResult e = dtw(probe, c.kb[k], {}, true);
                const double cl = classic.distance(probe, c.kb[k]);
                ++pairs;
                differ += cl > e.distance * (1 + 1e-9);
                excess += cl / e.distance - 1;
                staircase += e.path.size() == probe.size() + c.kb[k].size() - 1;
            }
            top1Differs += exact.searchKnn(probe, 1)[0].id != classicSearch.searchKnn(probe, 1)[0].id;
        }
        state.counters["pairsDiffering"] = double(differ) / pairs;
        state.counters["meanExcess"] = excess / pairs;
        state.counters["exactStaircase"] = double(staircase) / pairs;
        state.counters["top1Differing"] = double(top1Differs) / kProbes;
    }
}

}  // namespace

BENCHMARK(BM_DtwExhaustive)->Arg(2)->Iterations(kQueries)->Repetitions(5)->ReportAggregatesOnly(true)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DtwPruned)->Arg(1)->Arg(2)->Iterations(kQueries * 8)->Repetitions(5)->ReportAggregatesOnly(true)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Ed)->Arg(1)->Arg(2)->Iterations(kQueries * 32)->Repetitions(5)->ReportAggregatesOnly(true)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ClassicDtwExhaustive)->Arg(2)->Iterations(kQueries)->Repetitions(5)->ReportAggregatesOnly(true)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DtwPair)->Arg(0)->Arg(1)->Repetitions(5)->ReportAggregatesOnly(true)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ClassicDisagreement)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

BENCHMARK_MAIN();
