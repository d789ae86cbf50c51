// Evaluation reports in the paper's form: Markdown tables (Table 1 recall, precision,
// Table 2 backbones, Table 4 time per query, Table A2 two-stage recall over N) and JSON.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "report/bar_chart.h"
#include "retrieval/evaluation.h"

namespace cbr {

// One evaluation run per extractor (the same KB and folds); methods as evaluated.
struct EvalSuite {
    std::string title;
    std::vector<EvalReport> runs;
    SoiVocabulary vocab;
};

std::string evalMarkdown(const EvalSuite& suite);
nlohmann::json evalJson(const EvalSuite& suite);
// Per-SOI and All recall, one series per (extractor, method) of the Table 1 rows (no N
// sweep, no voting).
BarChart recallChart(const EvalSuite& suite);

}  // namespace cbr
