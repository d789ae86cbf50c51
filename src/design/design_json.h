// A query and a TF design as JSON, with one set of keys for every reader: the CLI's
// `retrieve --json` and `query --report`, the demo's design.json and the web API.
#pragma once

#include <nlohmann/json.hpp>

#include "design/query_context.h"
#include "design/tf_design.h"

namespace cbr {

// {"sois", "sample_labels", "query": {"entry_mm", "exit_mm", "axis", "step_mm", "samples",
//  "profile"}, "matches": [{"ray_id", "volume", "axis", "image_distance", "profile_distance",
//  "sois", "profile", "labels"}], "feature_ms", "retrieve_ms", "soi_confidence", "far_from_kb"}
nlohmann::json queryJson(const QueryContext& context, const QueryResult& r);

// {"tf", "targets", "shares_initial", "shares", "residual_initial", "residual",
//  "evaluations", "stop", "targets_missed", "outcomes": [{"name", "target", "reached",
//  "met", "reason", "text"}]}
nlohmann::json optimisedJson(const OptimiseResult& r);

// queryJson + optimisedJson + {"tents", "tf_initial"}.
nlohmann::json designJson(const QueryContext& context, const TfDesign& d);

}  // namespace cbr
