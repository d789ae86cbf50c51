// The paper's evaluation protocol (METHOD.md, section 4): k folds over the KB's volumes;
// in each, the fold's volumes are the queries (every one of their rays) and the rest the
// KB, so a query never retrieves from its own volume or its fold-mate. Per SOI recall and
// precision, "All" as occurrence-weighted (micro) recall, and time per query.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "retrieval/retrieval.h"

namespace cbr {

struct EvalMethod {
    std::string label;  // how the report names it, e.g. "two-stage (N=40)"
    RetrievalMethod method = RetrievalMethod::twoStage;
    std::size_t topN = 40;
    std::size_t votes = 1;  // > 1: top-k voting
    FusionWeights fusion;   // the fused method's
    bool sweep = false;     // one of the Table A2 N sweep's runs
};

struct SoiTally {
    std::uint64_t queries = 0;    // queries containing the SOI
    std::uint64_t hits = 0;       // ... whose retrieved ray contains it too
    std::uint64_t retrieved = 0;  // queries whose retrieved ray contains it
    // One query: the SOI is on it (`has`), and it was retrieved (`got`).
    void count(bool has, bool got) {
        queries += has;
        hits += has && got;
        retrieved += got;
    }
    double recall() const { return queries ? double(hits) / queries : 0; }
    double precision() const { return retrieved ? double(hits) / retrieved : 0; }
};

// Buckets of the longest run (in samples) an SOI has along a query: short runs are rays
// that graze a structure, where retrieving it is hardest. Bucket b holds runs of at least
// kRunBucketStarts[b] samples, and fewer than the next start.
inline constexpr std::array<int, 4> kRunBucketStarts{3, 6, 10, 20};  // 3: the default minRun

// Retrieved SOIs binned by their confidence (retrieval/confidence.h): bin b holds
// confidences in [b / kConfidenceBins, (b + 1) / kConfidenceBins), the last bin closed.
inline constexpr std::size_t kConfidenceBins = 5;
struct ConfidenceBin {
    std::uint64_t retrieved = 0, correct = 0;  // SOIs said to be there, and truly there
    double hitRate() const { return retrieved ? double(correct) / retrieved : 0; }
};

struct MethodResult {
    EvalMethod method;
    // Per-sample label agreement: query samples (background excluded) whose label from
    // the best match's warping path equals the query's own label.
    std::uint64_t labelledSamples = 0, agreeingSamples = 0;
    double sampleAgreement() const { return labelledSamples ? double(agreeingSamples) / labelledSamples : 0; }
    std::array<ConfidenceBin, kConfidenceBins> calibration{};
    // Image methods: queries flagged far from the KB, and recall over those and the rest.
    std::uint64_t farQueries = 0;
    SoiTally farAll, nearAll;
    std::vector<SoiTally> perSoi;  // by label value; only SOI values are filled
    std::vector<std::array<SoiTally, kRunBucketStarts.size()>> perSoiByRun;  // recall only (no `retrieved`)
    SoiTally all;                  // micro: sums over SOIs
    std::vector<double> queryMs;   // wall time of each query's retrieval
    double medianMs() const;
    double p95Ms() const;
};

struct EvalOptions {
    int folds = 10;
    std::uint64_t seed = 0;  // 0: folds take volumes in KB order; else a seeded shuffle
    std::vector<EvalMethod> methods;
    unsigned threads = 0;  // queries at once (core/parallel.h: 0 all cores)
    bool progress = true;
    // When set, every ray of this KB is a query against the whole retriever KB (no folds):
    // for querying one population (real CTs) against another (phantoms). Its features must
    // come from the retriever's extractor.
    const RetrievalKb* queries = nullptr;
};

struct EvalReport {
    std::string extractorId;
    std::size_t volumes = 0, queries = 0;
    std::vector<std::vector<std::int64_t>> folds;  // volume ids per fold; empty for external queries
    bool externalQueries = false;
    std::vector<std::uint64_t> occurrences;        // rays containing each label value
    std::vector<MethodResult> results;
};

// Throws Error when the KB has fewer volumes than folds, or external queries lack the
// retriever's features.
EvalReport evaluate(const Retriever& retriever, const EvalOptions& options);

}  // namespace cbr
