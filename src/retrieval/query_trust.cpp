// Query trust figures as text and JSON.
#include "retrieval/query_trust.h"

#include <cstdio>

namespace cbr {

std::string soisWithConfidence(const QueryResult& r, const SoiVocabulary& vocab) {
    std::string out;
    for (const SoiConfidence& c : r.confidence) {
        char b[96];
        std::snprintf(b, sizeof b, "%s%s (%.2f)", out.empty() ? "" : ", ", vocab.names.at(c.soi).c_str(), c.confidence);
        out += b;
    }
    return out.empty() ? "none" : out;
}

nlohmann::json queryTrustJson(const QueryResult& r, const SoiVocabulary& vocab) {
    nlohmann::json confidence = nlohmann::json::object();
    for (const SoiConfidence& c : r.confidence) confidence[vocab.names.at(c.soi)] = c.confidence;
    const Familiarity& f = r.familiarity;
    return {{"soi_confidence", confidence},
            {"far_from_kb",
             {{"assessed", f.assessed},
              {"far", f.far},
              {"image_distance", f.distance},
              {"ratio", f.ratio},
              {"message", f.message}}}};
}

}  // namespace cbr
