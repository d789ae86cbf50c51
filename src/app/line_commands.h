// `cbrtf evaluate-lines`: retrieval scored on user-style oblique lines through labelled
// volumes (retrieval/line_evaluation.h), written as a Markdown report.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace cbr {

struct LineEvalCommandOptions {
    std::filesystem::path kb, out;
    std::vector<std::filesystem::path> data;  // labelled volumes, as `kb build` takes them
    std::string method = "fused", extractor;
    int lines = 50;
    std::uint64_t seed = 1;
    bool force = false, progress = true;
};
void runLineEvaluation(const LineEvalCommandOptions& o);

}  // namespace cbr
