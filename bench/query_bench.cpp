// Google Benchmark for whole queries (issue 3's speed targets) on a real KB: the
// two-stage and fused queries including the CNN forward pass of their two images (and, for
// fused, the ray-band features; the volume's body box is computed once per volume, like
// loading it), DTW-only and ED-only
// queries, and in the same process the unpruned exhaustive DTW scan as the baseline the
// pruned search is measured against. The KB (with features) and an unseen query volume
// come from $CBRTF_BENCH_KB and $CBRTF_BENCH_VOLUME; bench/query_speed.sh makes both.
// Queries cycle over 24 lines through the volume's centre; read the medians. The image
// stage goes through the KB's image index when it has one (`cbrtf kb index`).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <memory>

#include "features/extractor.h"
#include "query_lines.h"
#include "retrieval/image_index.h"
#include "retrieval/query.h"
#include "volume/volume_io.h"

using namespace cbr;

namespace {

struct Fixture {
    std::unique_ptr<KbStore> store;
    std::unique_ptr<Retriever> retriever;
    std::unique_ptr<FeatureExtractor> extractor;
    CtVolume ct;
    BodyBox body;
    std::vector<std::pair<Vec3, Vec3>> lines;
};

Fixture* fixture() {
    static Fixture* f = [] {
        const char* kb = std::getenv("CBRTF_BENCH_KB");
        const char* volume = std::getenv("CBRTF_BENCH_VOLUME");
        if (!kb || !volume) return static_cast<Fixture*>(nullptr);
        auto* x = new Fixture;
        x->store = std::make_unique<KbStore>(KbStore::open(kb, false));
        const ExtractorInfo info = x->store->extractors().at(0);
        x->extractor = extractorForKb(info);
        x->retriever = std::make_unique<Retriever>(loadRetrievalKb(*x->store, info.id), DtwOptions{}, 2);
        attachStoredImageIndex(*x->retriever, *x->store);  // when the KB has one (kb index)
        x->ct = readCtVolume(volume);
        x->body = bodyBoxOfVolume(x->ct);
        x->lines = bench::queryLines(x->ct.geom, 24);
        return x;
    }();
    return f;
}

void runQueries(benchmark::State& state, RetrievalMethod method) {
    Fixture* f = fixture();
    if (!f) {
        state.SkipWithError("set CBRTF_BENCH_KB and CBRTF_BENCH_VOLUME (bench/query_speed.sh does)");
        return;
    }
    std::size_t i = 0;
    for (auto _ : state) {
        const auto& [a, b] = f->lines[i++ % f->lines.size()];
        benchmark::DoNotOptimize(runQuery(*f->retriever, f->extractor.get(), f->ct, a, b, {method, 40, 5, false, {}}, 1, {}, &f->body));
    }
    state.SetLabel(std::to_string(f->retriever->kb().size()) + " KB rays" +
                   (f->retriever->imageIndex() && usesImages(method) ? ", image index" : ""));
}

void BM_TwoStageQueryWithCnn(benchmark::State& s) { runQueries(s, RetrievalMethod::twoStage); }
void BM_FusedQueryWithCnn(benchmark::State& s) { runQueries(s, RetrievalMethod::fused); }
void BM_DtwQuery(benchmark::State& s) { runQueries(s, RetrievalMethod::dtw); }
void BM_EdQuery(benchmark::State& s) { runQueries(s, RetrievalMethod::ed); }

void BM_ExhaustiveDtwBaseline(benchmark::State& state) {
    Fixture* f = fixture();
    if (!f) {
        state.SkipWithError("set CBRTF_BENCH_KB and CBRTF_BENCH_VOLUME");
        return;
    }
    const ExhaustiveSearch exhaustive(f->retriever->kb().profiles, ProfileSpace{ProfileMetric::dtw, {}, 0}, 2);
    std::size_t i = 0;
    for (auto _ : state) {
        const auto& [a, b] = f->lines[i++ % f->lines.size()];
        const QueryRay q = obliqueQuery(f->ct, nullptr, a, b);
        benchmark::DoNotOptimize(exhaustive.searchKnn(q.profile.intensity, 5));
    }
}

// The pruned DTW search alone, on the query lines' profiles (sampled once), with where its
// candidates went per query: the part of a DTW-only query that the KB's size drives.
// Arguments: threads, and k (a query keeps kConfidenceMatches, 10).
void BM_PrunedDtwSearch(benchmark::State& state) {
    Fixture* f = fixture();
    if (!f) {
        state.SkipWithError("set CBRTF_BENCH_KB and CBRTF_BENCH_VOLUME");
        return;
    }
    const PrunedDtwSearch search(f->retriever->kb().profiles, {}, unsigned(state.range(0)));
    std::vector<std::vector<float>> profiles;
    for (const auto& [a, b] : f->lines) profiles.push_back(obliqueQuery(f->ct, nullptr, a, b).profile.intensity);
    PruneStats total;
    std::size_t i = 0;
    for (auto _ : state) {
        PruneStats s;
        benchmark::DoNotOptimize(search.search(profiles[i++ % profiles.size()], std::size_t(state.range(1)), {}, &s));
        total.abandoned += s.abandoned;
        total.computed += s.computed;
        total.valueBound += s.valueBound;
        total.staircases += s.staircases;
    }
    const double n = double(state.iterations());
    state.counters["computed"] = double(total.computed) / n;
    state.counters["abandoned"] = double(total.abandoned) / n;
    state.counters["bounded"] = double(total.valueBound) / n;
    state.counters["staircases"] = double(total.staircases) / n;
}

}  // namespace

BENCHMARK(BM_PrunedDtwSearch)->Args({1, 5})->Args({2, 5})->Args({1, 10})->Args({2, 10})->Unit(benchmark::kMillisecond)->Iterations(48)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK(BM_TwoStageQueryWithCnn)->Unit(benchmark::kMillisecond)->Iterations(48)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK(BM_FusedQueryWithCnn)->Unit(benchmark::kMillisecond)->Iterations(48)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK(BM_DtwQuery)->Unit(benchmark::kMillisecond)->Iterations(48)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK(BM_EdQuery)->Unit(benchmark::kMillisecond)->Iterations(48)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK(BM_ExhaustiveDtwBaseline)->Unit(benchmark::kMillisecond)->Iterations(4)->Repetitions(3)->ReportAggregatesOnly(true);
BENCHMARK_MAIN();
