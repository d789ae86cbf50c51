// A query's trust figures as people and programs read them: the SOI list with each SOI's
// confidence ("liver 0.9, spleen 0.4") and the JSON the CLI reports and the web API share.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "retrieval/query.h"

namespace cbr {

// "liver (0.90), spleen (0.40)", or "none".
std::string soisWithConfidence(const QueryResult& r, const SoiVocabulary& vocab);

// {"soi_confidence": {"liver": 0.9, ...}, "far_from_kb": {"assessed", "far", "image_distance",
//  "ratio", "message"}}
nlohmann::json queryTrustJson(const QueryResult& r, const SoiVocabulary& vocab);

}  // namespace cbr
