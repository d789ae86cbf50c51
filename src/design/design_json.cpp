// Designs as JSON.
#include "design/design_json.h"

#include "retrieval/query_trust.h"
#include "tf/tf_json.h"

namespace cbr {

namespace {

nlohmann::json vec(Vec3 v) { return {v.x, v.y, v.z}; }

std::vector<std::string> names(const std::vector<std::uint8_t>& labels, const SoiVocabulary& vocab) {
    std::vector<std::string> out;
    for (auto l : labels) out.push_back(vocab.names.at(l));
    return out;
}

}  // namespace

nlohmann::json queryJson(const QueryContext& c, const QueryResult& r) {
    const RetrievalKb& kb = c.retriever->kb();
    nlohmann::json matches = nlohmann::json::array();
    for (const Match& m : r.matches) {
        const KbRay& k = kb.rays.at(m.ray);
        matches.push_back({{"ray_id", k.id},
                           {"volume", c.volumeName(k.volumeId)},
                           {"axis", k.ray.axis},
                           {"image_distance", m.imageDistance},
                           {"profile_distance", m.profileDistance},
                           {"sois", names(k.ray.sois, kb.vocab)},
                           {"profile", std::vector<float>(kb.profiles[m.ray].begin(), kb.profiles[m.ray].end())},
                           {"labels", k.ray.profile.labels}});
    }
    const RayProfile& p = r.ray.profile;
    nlohmann::json out{{"sois", names(r.sois, kb.vocab)},
                       {"sample_labels", names(r.sampleLabels, kb.vocab)},
                       {"query",
                        {{"entry_mm", vec(p.entryMm)},
                         {"exit_mm", vec(p.exitMm)},
                         {"axis", r.ray.primaryAxis},
                         {"step_mm", p.stepMm},
                         {"samples", p.intensity.size()},
                         {"profile", p.intensity}}},
                       {"matches", matches},
                       {"feature_ms", r.featureMs},
                       {"retrieve_ms", r.retrieveMs}};
    out.update(queryTrustJson(r, kb.vocab));
    return out;
}

nlohmann::json optimisedJson(const OptimiseResult& r) {
    nlohmann::json outcomes = nlohmann::json::array();
    for (const TargetOutcome& t : r.outcomes)
        outcomes.push_back({{"name", t.name}, {"target", t.target}, {"reached", t.reached}, {"met", t.met},
                            {"reason", t.reason}, {"text", t.text()}});
    return {{"tf", transferFunctionToJson(r.tf)},
            {"targets", r.targets},
            {"shares_initial", r.initialShares},
            {"shares", r.shares},
            {"residual_initial", r.initialResidual},
            {"residual", r.residual},
            {"evaluations", r.evaluations},
            {"stop", r.stopReason},
            {"targets_missed", r.missed()},
            {"outcomes", outcomes}};
}

nlohmann::json designJson(const QueryContext& c, const TfDesign& d) {
    nlohmann::json out = queryJson(c, d.query);
    out.update(optimisedJson(d.optimised));
    out["tents"] = tentsToJson(d.tents);
    out["tf_initial"] = transferFunctionToJson(d.initial);
    return out;
}

}  // namespace cbr
