// Cross-validated retrieval scores.
#include "retrieval/evaluation.h"

#include <algorithm>
#include <mutex>
#include <chrono>
#include <set>

#include "core/error.h"
#include "core/parallel.h"
#include "retrieval/confidence.h"
#include "core/progress.h"

namespace cbr {
namespace {

double quantile(std::vector<double> v, double q) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    const double pos = q * (v.size() - 1);
    const std::size_t lo = std::size_t(pos);
    const std::size_t hi = std::min(lo + 1, v.size() - 1);
    return v[lo] + (pos - lo) * (v[hi] - v[lo]);
}

std::vector<std::vector<std::int64_t>> makeFolds(const RetrievalKb& kb, int folds, std::uint64_t seed) {
    std::vector<std::int64_t> order = kb.volumeIds;
    if (int(order.size()) < folds)
        throw Error("the KB has " + std::to_string(order.size()) + " volumes, fewer than the " + std::to_string(folds) +
                        " folds asked for",
                    "folds");
    if (folds < 2) throw Error("at least 2 folds are needed", "folds");
    if (seed) {  // Fisher-Yates with splitmix64: reproducible on every machine
        std::uint64_t x = seed;
        auto next = [&x] {
            std::uint64_t z = (x += 0x9E3779B97F4A7C15ULL);
            z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
            z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
            return z ^ (z >> 31);
        };
        for (std::size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[next() % i]);
    }
    std::vector<std::vector<std::int64_t>> out(folds);
    for (std::size_t p = 0; p < order.size(); ++p) out[p % folds].push_back(order[p]);
    return out;
}

int longestRun(const std::vector<std::uint8_t>& labels, std::uint8_t s) {
    int best = 0, run = 0;
    for (auto l : labels) best = std::max(best, run = l == s ? run + 1 : 0);
    return best;
}

std::size_t runBucket(int run) {
    std::size_t b = 0;
    while (b + 1 < kRunBucketStarts.size() && run >= kRunBucketStarts[b + 1]) ++b;
    return b;
}

}  // namespace

double MethodResult::medianMs() const { return quantile(queryMs, 0.5); }
double MethodResult::p95Ms() const { return quantile(queryMs, 0.95); }

EvalReport evaluate(const Retriever& retriever, const EvalOptions& o) {
    const RetrievalKb& kb = retriever.kb();
    const RetrievalKb& qk = o.queries ? *o.queries : kb;
    if (o.queries && qk.vocab != kb.vocab) throw Error("the query KB has another SOI vocabulary");
    if (o.queries && kb.hasFeatures() && qk.extractorId != kb.extractorId)
        throw Error("the query KB's features are not those of extractor '" + kb.extractorId + "'");
    EvalReport report;
    report.extractorId = kb.extractorId;
    report.volumes = kb.volumeIds.size();
    report.externalQueries = o.queries != nullptr;
    if (!o.queries) report.folds = makeFolds(kb, o.folds, o.seed);
    report.queries = qk.size();
    report.occurrences.assign(kb.vocab.size(), 0);
    for (const KbRay& r : qk.rays)
        for (auto s : r.ray.sois) ++report.occurrences[s];

    // Fold of each KB ray; with external queries every KB ray is allowed (fold -1).
    std::vector<int> foldOfRay(kb.size(), -1);
    for (std::size_t i = 0; i < kb.size(); ++i)
        for (std::size_t f = 0; f < report.folds.size(); ++f)
            if (std::count(report.folds[f].begin(), report.folds[f].end(), kb.rays[i].volumeId)) foldOfRay[i] = int(f);

    for (const EvalMethod& m : o.methods) {
        MethodResult result;
        result.method = m;
        result.perSoi.assign(kb.vocab.size(), {});
        result.queryMs.assign(qk.size(), 0);
        std::vector<std::vector<std::uint8_t>> retrieved(qk.size());
        std::vector<std::vector<SoiConfidence>> confidence(qk.size());
        std::vector<std::uint8_t> far(qk.size(), 0);
        std::vector<std::array<std::uint64_t, 2>> agreement(qk.size(), {0, 0});  // labelled, agreeing
        const bool image = usesImages(m.method) && kb.hasFeatures();
        const DistanceReference* reference =
            image ? &retriever.imageReference(m.method == RetrievalMethod::fused && kb.hasBandFeatures() && qk.hasBandFeatures())
                  : nullptr;
        Progress bar("evaluate " + m.label, qk.size(), o.progress);
        std::mutex barMutex;
        parallelFor(qk.size(), o.threads, [&](std::size_t q) {
            const int fold = o.queries ? -2 : foldOfRay[q];
            const Tiq tiq = rayTiq(qk, q);
            const RetrievalOptions ro{m.method, m.topN, std::max({std::size_t(1), m.votes, kConfidenceMatches}), false,
                                      m.fusion};
            const auto t0 = std::chrono::steady_clock::now();
            const auto matches = retriever.retrieve(tiq, ro, [&](std::size_t id) { return foldOfRay[id] != fold; });
            result.queryMs[q] = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
            retrieved[q] = retrievedSois(kb, matches, m.votes);
            confidence[q] = soiConfidences(kb, matches, retrieved[q]);
            if (reference) far[q] = assessFamiliarity(*reference, matches.front().imageDistance).far;
            const auto& truth = qk.rays[q].ray.profile.labels;
            const auto labels = transferLabelsVoted(qk.profiles[q], kb, matches, kLabelVotes, retriever.dtwOptions());
            for (std::size_t i = 0; i < truth.size() && i < labels.size(); ++i)
                if (truth[i] != SoiVocabulary::kBackground) {
                    ++agreement[q][0];
                    agreement[q][1] += labels[i] == truth[i];
                }
            const std::lock_guard lock(barMutex);
            bar.step();
        });
        bar.finish();
        result.perSoiByRun.assign(kb.vocab.size(), {});
        for (std::size_t q = 0; q < qk.size(); ++q) {
            const auto& truth = qk.rays[q].ray.sois;
            result.labelledSamples += agreement[q][0];
            result.agreeingSamples += agreement[q][1];
            result.farQueries += far[q];
            for (const SoiConfidence& c : confidence[q]) {
                ConfidenceBin& bin = result.calibration[std::min(kConfidenceBins - 1, std::size_t(c.confidence * kConfidenceBins))];
                ++bin.retrieved;
                bin.correct += std::count(truth.begin(), truth.end(), c.soi) > 0;
            }
            for (auto s : truth) {
                const bool got = std::count(retrieved[q].begin(), retrieved[q].end(), s) > 0;
                SoiTally& t = result.perSoiByRun[s][runBucket(longestRun(qk.rays[q].ray.profile.labels, s))];
                ++t.queries;
                t.hits += got;
            }
            for (std::uint8_t s = 2; s < kb.vocab.size(); ++s) {
                const bool has = std::count(truth.begin(), truth.end(), s) > 0;
                const bool got = std::count(retrieved[q].begin(), retrieved[q].end(), s) > 0;
                result.perSoi[s].count(has, got);
                (far[q] ? result.farAll : result.nearAll).count(has, got);
            }
        }
        for (std::uint8_t s = 2; s < kb.vocab.size(); ++s) {
            result.all.queries += result.perSoi[s].queries;
            result.all.hits += result.perSoi[s].hits;
            result.all.retrieved += result.perSoi[s].retrieved;
        }
        report.results.push_back(std::move(result));
    }
    return report;
}

}  // namespace cbr
