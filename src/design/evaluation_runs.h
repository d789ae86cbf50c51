// The evaluation runs behind `cbrtf evaluate` and `cbrtf evaluate-lines`: which methods and
// extractors to score, the runs themselves (retrieval/evaluation.h, line_evaluation.h) and
// the report folders they write (Markdown, JSON, the recall chart).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace cbr {

struct KbEvaluationOptions {
    std::filesystem::path kb, out;
    int folds = 10;
    std::uint64_t seed = 0;
    std::vector<std::string> methods{"ed", "dtw", "cnn", "two-stage", "fused"};
    std::vector<std::string> extractors;  // {"all"}: every one the KB has; empty: its first
    std::vector<std::size_t> topNs;       // also two-stage with these N
    std::size_t votes = 1;                // > 1: also top-k voting with k = votes
    std::filesystem::path queries;        // query with every ray of this KB instead of folds
    int band = -1;                        // Sakoe-Chiba band radius for DTW; -1: none
    std::vector<std::string> fusions;     // "image:location" weight pairs for the fused method
    bool exactImages = false;             // ignore the KB's image index: scan every ray
    bool force = false;
};

// Writes evaluation.md, evaluation.json and recall.png under `out`; returns the Markdown.
// Errors name the parameter ("methods", "fusions") or the KB.
std::string evaluateKb(const KbEvaluationOptions& options);

struct LineEvaluationOptions {
    std::filesystem::path kb, out;
    std::vector<std::filesystem::path> data;  // labelled volumes, as `kb build` takes them
    std::string method = "fused", extractor;
    int lines = 50;
    std::uint64_t seed = 1;
    bool exactImages = false;  // ignore the KB's image index: scan every ray
    bool force = false, progress = true;
};

// Writes lines.md under `out`; returns it.
std::string evaluateLinesOf(const LineEvaluationOptions& options);

}  // namespace cbr
