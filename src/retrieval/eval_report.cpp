// Markdown and JSON for evaluation results.
#include "retrieval/eval_report.h"

#include <cstdio>
#include <sstream>

#include <nlohmann/json.hpp>

#include "retrieval/confidence.h"

namespace cbr {
namespace {

std::string fmt(const char* f, double v) {
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

void scoreTable(std::ostringstream& md, const EvalReport& run, const SoiVocabulary& vocab, bool recall) {
    md << "| method |";
    for (std::size_t s = 2; s < vocab.size(); ++s) md << " " << vocab.names[s] << " |";
    md << " All |\n|---|";
    for (std::size_t s = 2; s < vocab.size(); ++s) md << "---|";
    md << "---|\n";
    for (const MethodResult& r : run.results) {
        md << "| " << r.method.label << " |";
        for (std::size_t s = 2; s < vocab.size(); ++s)
            md << " " << fmt("%.3f", recall ? r.perSoi[s].recall() : r.perSoi[s].precision()) << " |";
        md << " " << fmt("%.3f", recall ? r.all.recall() : r.all.precision()) << " |\n";
    }
}

// Recall by the length of the SOI's longest run along the query, with the query counts.
void runLengthTable(std::ostringstream& md, const EvalReport& run, const MethodResult& r, const SoiVocabulary& vocab) {
    const auto& starts = kRunBucketStarts;
    md << "## Recall of " << r.method.label << " by the SOI's longest run along the query, image features: "
       << (run.extractorId.empty() ? "none" : run.extractorId) << "\n\nRuns in samples of the KB's step; each cell: "
          "recall (queries).\n\n| SOI |";
    for (std::size_t b = 0; b < starts.size(); ++b) {
        md << " " << starts[b];
        if (b + 1 < starts.size())
            md << "-" << starts[b + 1] - 1 << " |";
        else
            md << "+ |";
    }
    md << "\n|---|";
    for (std::size_t b = 0; b < starts.size(); ++b) md << "---|";
    md << "\n";
    for (std::size_t s = 2; s < vocab.size(); ++s) {
        md << "| " << vocab.names[s] << " |";
        for (const SoiTally& t : r.perSoiByRun[s])
            md << " " << (t.queries ? fmt("%.3f", t.recall()) : std::string("-")) << " (" << t.queries << ") |";
        md << "\n";
    }
    md << "\n";
}

// Per-sample label agreement, the far-from-KB flag and the calibration of SOI confidences.
void trustTables(std::ostringstream& md, const EvalReport& run, const std::string& ex) {
    md << "## Labels along the query and trust, image features: " << ex << "\n\n"
       << "*Per-sample agreement*: query samples (background excluded) whose label, transferred along the best "
          "match's DTW warping path, equals the query's own. *Far*: queries whose best image distance is above the "
          "99th percentile of the KB's own leave-one-volume-out nearest distances (image methods only), with the All "
          "recall of those and of the rest.\n\n"
          "| method | per-sample agreement | far queries | All recall, not far | All recall, far |\n|---|---|---|---|---|\n";
    for (const MethodResult& r : run.results) {
        const bool image = usesImages(r.method.method) && !run.extractorId.empty();
        md << "| " << r.method.label << " | " << fmt("%.3f", r.sampleAgreement()) << " | "
           << (image ? fmt("%.1f%%", run.queries ? 100.0 * double(r.farQueries) / double(run.queries) : 0) : "-") << " | "
           << (image && r.nearAll.queries ? fmt("%.3f", r.nearAll.recall()) : "-") << " | "
           << (image && r.farAll.queries ? fmt("%.3f", r.farAll.recall()) : "-") << " |\n";
    }
    md << "\nCalibration: each retrieved SOI's confidence (the share of the " << kConfidenceMatches
       << " best matches that contain it), binned; each cell: the share of those SOIs truly on the query (SOIs).\n\n"
          "| method |";
    for (std::size_t b = 0; b < kConfidenceBins; ++b)
        md << " " << fmt("%.1f", double(b) / kConfidenceBins) << "-" << fmt("%.1f", double(b + 1) / kConfidenceBins) << " |";
    md << "\n|---|";
    for (std::size_t b = 0; b < kConfidenceBins; ++b) md << "---|";
    md << "\n";
    for (const MethodResult& r : run.results) {
        md << "| " << r.method.label << " |";
        for (const ConfidenceBin& bin : r.calibration)
            md << " " << (bin.retrieved ? fmt("%.3f", bin.hitRate()) : std::string("-")) << " (" << bin.retrieved << ") |";
        md << "\n";
    }
    md << "\n";
}

}  // namespace

std::string evalMarkdown(const EvalSuite& suite) {
    std::ostringstream md;
    md << "# " << suite.title << "\n\n";
    if (suite.runs.empty()) return md.str();
    const EvalReport& first = suite.runs.front();
    if (first.externalQueries)
        md << first.queries << " queries (every ray of the query KB) against all rays of the " << first.volumes
           << " KB volumes.\n\n";
    else
        md << first.volumes << " volumes, " << first.folds.size() << " folds, " << first.queries
           << " queries (every ray of each fold's volumes; those volumes are never retrieved from).\n\n";
    md << "SOI occurrences over the queries:";
    for (std::size_t s = 2; s < suite.vocab.size(); ++s)
        md << (s == 2 ? " " : ", ") << suite.vocab.names[s] << " " << first.occurrences[s];
    md << ".\n\n";
    for (const EvalReport& run : suite.runs) {
        const std::string ex = run.extractorId.empty() ? "no image features" : run.extractorId;
        md << "## Recall (Table 1 form), image features: " << ex << "\n\n";
        scoreTable(md, run, suite.vocab, true);
        md << "\n## Precision, image features: " << ex << "\n\n";
        scoreTable(md, run, suite.vocab, false);
        md << "\n## Time per query (Table 4 form), image features: " << ex << "\n\n"
           << "Retrieval only: KB and query features are precomputed; the CNN forward pass of a live query's two images is "
              "measured by the benchmark.\n\n| method | median ms | p95 ms |\n|---|---|---|\n";
        for (const MethodResult& r : run.results)
            md << "| " << r.method.label << " | " << fmt("%.3f", r.medianMs()) << " | " << fmt("%.3f", r.p95Ms()) << " |\n";
        md << "\n";
        trustTables(md, run, ex);
    }
    for (const EvalReport& run : suite.runs)
        for (const MethodResult& r : run.results)
            if (r.method.label == methodName(r.method.method) &&
                (r.method.method == RetrievalMethod::twoStage || r.method.method == RetrievalMethod::fused))
                runLengthTable(md, run, r, suite.vocab);
    if (suite.runs.size() > 1) {
        md << "## Two-stage All recall per image feature extractor (Table 2 form)\n\n| extractor | method | All recall |\n|---|---|---|\n";
        for (const EvalReport& run : suite.runs)
            for (const MethodResult& r : run.results)
                if (r.method.method == RetrievalMethod::twoStage)
                    md << "| " << run.extractorId << " | " << r.method.label << " | " << fmt("%.3f", r.all.recall()) << " |\n";
        md << "\n";
    }
    return md.str();
}

BarChart recallChart(const EvalSuite& suite) {
    BarChart c{suite.title, "recall", {}, {}, {}};
    for (std::size_t s = 2; s < suite.vocab.size(); ++s) c.categories.push_back(suite.vocab.names[s]);
    c.categories.push_back("All");
    for (const EvalReport& run : suite.runs)
        for (const MethodResult& r : run.results) {
            // The Table 1 rows only: the N sweep and voting stay in the tables, or the
            // chart's colours would repeat.
            if (r.method.sweep || r.method.votes > 1) continue;
            const bool image = usesImages(r.method.method);
            c.series.push_back(r.method.label + (image && suite.runs.size() > 1 ? " / " + run.extractorId : ""));
            std::vector<double> v;
            for (std::size_t s = 2; s < suite.vocab.size(); ++s) v.push_back(r.perSoi[s].recall());
            v.push_back(r.all.recall());
            c.values.push_back(v);
        }
    return c;
}

nlohmann::json evalJson(const EvalSuite& suite) {
    nlohmann::json runs = nlohmann::json::array();
    for (const EvalReport& run : suite.runs) {
        nlohmann::json methods = nlohmann::json::array();
        for (const MethodResult& r : run.results) {
            nlohmann::json soi = nlohmann::json::object();
            for (std::size_t s = 2; s < suite.vocab.size(); ++s)
                soi[suite.vocab.names[s]] = {{"queries", r.perSoi[s].queries},
                                             {"hits", r.perSoi[s].hits},
                                             {"retrieved", r.perSoi[s].retrieved},
                                             {"recall", r.perSoi[s].recall()},
                                             {"precision", r.perSoi[s].precision()}};
            nlohmann::json byRun = nlohmann::json::object();
            for (std::size_t s = 2; s < suite.vocab.size(); ++s)
                for (std::size_t b = 0; b < kRunBucketStarts.size(); ++b)
                    byRun[suite.vocab.names[s]].push_back({{"min_run", kRunBucketStarts[b]},
                                                           {"queries", r.perSoiByRun[s][b].queries},
                                                           {"hits", r.perSoiByRun[s][b].hits}});
            nlohmann::json calibration = nlohmann::json::array();
            for (std::size_t b = 0; b < kConfidenceBins; ++b)
                calibration.push_back({{"from", double(b) / kConfidenceBins},
                                       {"to", double(b + 1) / kConfidenceBins},
                                       {"retrieved", r.calibration[b].retrieved},
                                       {"correct", r.calibration[b].correct}});
            methods.push_back({{"label", r.method.label},
                               {"recall_by_run", byRun},
                               {"method", methodName(r.method.method)},
                               {"top_n", r.method.topN},
                               {"votes", r.method.votes},
                               {"soi", soi},
                               {"all_recall", r.all.recall()},
                               {"all_precision", r.all.precision()},
                               {"median_ms", r.medianMs()},
                               {"p95_ms", r.p95Ms()},
                               {"sample_agreement", r.sampleAgreement()},
                               {"labelled_samples", r.labelledSamples},
                               {"far_queries", r.farQueries},
                               {"all_recall_far", r.farAll.recall()},
                               {"all_recall_not_far", r.nearAll.recall()},
                               {"calibration", calibration}});
        }
        runs.push_back({{"extractor", run.extractorId},
                        {"volumes", run.volumes},
                        {"queries", run.queries},
                        {"folds", run.folds},
                        {"methods", methods}});
    }
    return {{"title", suite.title}, {"vocabulary", suite.vocab.names}, {"runs", runs}};
}

}  // namespace cbr
