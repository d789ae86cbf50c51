// One KB size of bench/scale.sh, measured in one process: whole fused queries (the CNN
// forward pass of their two images and the ray bands included) through the KB's stored
// image index, median and 95th percentile over lines through an unseen volume; and the
// image stage's recall@40 against the exact scan, on every `stride`-th ray of a query KB
// (unseen phantoms' rays with their stored features: the queries are the same at every KB
// size). Prints "key value" lines, with the first line's end points.
// Usage: scale_probe KB QUERY_KB VOLUME [stride]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <string>
#include <vector>

#include "core/error.h"
#include "features/extractor.h"
#include "query_lines.h"
#include "retrieval/image_index.h"
#include "retrieval/query.h"
#include "volume/volume_io.h"

using namespace cbr;

namespace {

double percentile(std::vector<double> v, double p) {
    std::sort(v.begin(), v.end());
    const double at = p * double(v.size() - 1);
    const std::size_t i = std::size_t(at);
    return i + 1 < v.size() ? v[i] + (at - double(i)) * (v[i + 1] - v[i]) : v.back();
}

int run(int argc, char** argv) {
    if (argc < 4) throw Error("usage: scale_probe KB QUERY_KB VOLUME [stride]");
    const std::size_t stride = argc > 4 ? std::size_t(std::stoul(argv[4])) : 8;
    const KbStore store = KbStore::open(argv[1], false);
    const ExtractorInfo info = store.extractors().at(0);
    Retriever retriever(loadRetrievalKb(store, info.id), DtwOptions{}, 2);
    if (!attachStoredImageIndex(retriever, store)) throw Error("the KB has no image index (run cbrtf kb index)", argv[1]);
    const auto extractor = extractorForKb(info);

    // Image-stage recall@40 of the index against the exact scan, with the fused distance.
    const KbStore queryStore = KbStore::open(argv[2], false);
    const RetrievalKb queries = loadRetrievalKb(queryStore, info.id);
    double hits = 0, total = 0;
    for (std::size_t i = 0; i < queries.size(); i += stride) {
        const Tiq q = rayTiq(queries, i);
        const auto exact = retriever.imageStage(q, 40, {}, true, true);
        const auto indexed = retriever.imageStage(q, 40, {}, true, false);
        std::set<std::size_t> want;
        for (const auto& e : exact) want.insert(e.second);
        for (const auto& e : indexed) hits += double(want.count(e.second));
        total += double(exact.size());
    }

    // Whole fused queries, after two unmeasured ones.
    const CtVolume ct = readCtVolume(argv[3]);
    const BodyBox body = bodyBoxOfVolume(ct);
    const auto lines = bench::queryLines(ct.geom, 48);
    std::vector<double> ms;
    for (std::size_t i = 0; i < lines.size() + 2; ++i) {
        const auto& [a, b] = lines[i % lines.size()];
        const auto t0 = std::chrono::steady_clock::now();
        const QueryResult r = runQuery(retriever, extractor.get(), ct, a, b, {RetrievalMethod::fused, 40, 5, false, {}}, 1, {}, &body);
        const double t = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        if (r.matches.empty()) throw Error("a query found no match", argv[1]);
        if (i >= 2) ms.push_back(t);
    }
    const auto point = [](Vec3 p) { return std::to_string(p.x) + "," + std::to_string(p.y) + "," + std::to_string(p.z); };
    std::printf("line_from %s\nline_to %s\n", point(lines[0].first).c_str(), point(lines[0].second).c_str());
    std::printf("rays %zu\nrecall_queries %zu\nrecall_at_40_vs_exact %.4f\nqueries %zu\nquery_ms_median %.2f\nquery_ms_p95 %.2f\n",
                retriever.kb().size(), std::size_t(total / 40), total > 0 ? hits / total : 0.0, ms.size(),
                percentile(ms, 0.5), percentile(ms, 0.95));
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    try {
        return run(argc, argv);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "scale_probe: %s\n", e.what());
        return 1;
    }
}
