// Evaluation runs and their report folders.
#include "design/evaluation_runs.h"

#include <fstream>
#include <optional>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/paths.h"
#include "design/query_context.h"
#include "kb/kb_store.h"
#include "report/bar_chart.h"
#include "retrieval/eval_report.h"
#include "retrieval/evaluation.h"
#include "retrieval/image_index.h"
#include "retrieval/line_evaluation.h"
#include "retrieval/retrieval_kb.h"
#include "volume/dataset.h"
#include "volume/structures.h"

namespace fs = std::filesystem;

namespace cbr {
namespace {

struct MethodPlan {
    std::vector<EvalMethod> methods;
    bool needsFeatures = false;
};

MethodPlan planMethods(const KbEvaluationOptions& o) {
    MethodPlan p;
    const std::string bandNote = o.band >= 0 ? " (DTW band " + std::to_string(o.band) + ")" : "";
    for (const auto& name : o.methods) {
        const RetrievalMethod m = parseMethod(name);
        const bool profile = m == RetrievalMethod::dtw || m == RetrievalMethod::twoStage || m == RetrievalMethod::fused;
        const std::string label = profile ? name + bandNote : name;
        p.needsFeatures |= !profile && usesImages(m);
        p.methods.push_back({label, m, 40, 1, {}, false});
        if (o.votes > 1) p.methods.push_back({label + " (vote " + std::to_string(o.votes) + ")", m, 40, o.votes, {}, false});
    }
    for (std::size_t n : o.topNs)
        p.methods.push_back({"two-stage (N=" + std::to_string(n) + ")", RetrievalMethod::twoStage, n, 1, {}, true});
    for (const std::string& f : o.fusions) {
        const auto colon = f.find(':');
        FusionWeights w;
        try {
            if (colon == std::string::npos) throw std::invalid_argument(f);
            w = {std::stod(f.substr(0, colon)), std::stod(f.substr(colon + 1))};
        } catch (const std::exception&) {
            throw Error("fusion weights must be image:location pairs of numbers, got '" + f + "'", "fusions");
        }
        p.methods.push_back({"fused (image " + f.substr(0, colon) + ", location " + f.substr(colon + 1) + ")",
                             RetrievalMethod::fused, 40, 1, w, true});
        p.needsFeatures = true;
    }
    p.needsFeatures |= !o.topNs.empty();
    if (p.methods.empty()) throw Error("no methods to evaluate", "methods");
    return p;
}

// The extractor ids to evaluate the image methods with; {""} when none is needed.
std::vector<std::string> extractorsToRun(const KbStore& kb, const KbEvaluationOptions& o, bool needsFeatures) {
    std::vector<std::string> ids = o.extractors;
    if (ids == std::vector<std::string>{"all"}) {
        ids.clear();
        for (const auto& e : kb.extractors()) ids.push_back(e.id);
        if (ids.empty()) throw Error("the KB has no image features", o.kb.string());
    } else if (ids.empty()) {
        for (const auto& e : kb.extractors()) ids.push_back(e.id);
        if (ids.empty() && needsFeatures)
            throw Error("the KB has no image features; run `cbrtf kb features` or evaluate only ed,dtw", o.kb.string());
        if (ids.size() > 1) ids.resize(1);
    }
    if (ids.empty()) ids.push_back("");
    return ids;
}

}  // namespace

std::string evaluateKb(const KbEvaluationOptions& o) {
    const MethodPlan plan = planMethods(o);
    StagedFolder folder(o.out, o.force);
    const KbStore kb = KbStore::open(o.kb, false);
    const std::string title = o.queries.empty() ? "Retrieval evaluation of " + o.kb.filename().string()
                                                : "Queries from " + o.queries.filename().string() + " against " + o.kb.filename().string();
    EvalSuite suite{title, {}, kb.vocab()};
    const std::vector<std::string> extractors = extractorsToRun(kb, o, plan.needsFeatures);
    for (std::size_t e = 0; e < extractors.size(); ++e) {
        // Profile-only methods do not depend on the extractor: evaluate them once.
        std::vector<EvalMethod> run;
        for (const auto& m : plan.methods)
            if (e == 0 || usesImages(m.method)) run.push_back(m);
        DtwOptions dtw;
        dtw.bandRadius = o.band;
        Retriever retriever(loadRetrievalKb(kb, extractors[e]), dtw);
        if (!o.exactImages) attachStoredImageIndex(retriever, kb);
        std::optional<RetrievalKb> queries;
        if (!o.queries.empty()) queries = loadRetrievalKb(KbStore::open(o.queries, false), extractors[e]);
        EvalOptions eo;
        eo.queries = queries ? &*queries : nullptr;
        eo.folds = o.folds;
        eo.seed = o.seed;
        eo.methods = run;
        suite.runs.push_back(evaluate(retriever, eo));
    }
    const std::string md = evalMarkdown(suite);
    std::ofstream(folder.path() / "evaluation.md") << md;
    std::ofstream(folder.path() / "evaluation.json") << evalJson(suite).dump(2) << "\n";
    writeBarChart(recallChart(suite), folder.path() / "recall.png");
    folder.commit();
    return md;
}

std::string evaluateLinesOf(const LineEvaluationOptions& o) {
    LineEvalOptions lo;
    lo.retrieval.method = parseMethod(o.method);
    lo.linesPerVolume = o.lines;
    lo.seed = o.seed;
    lo.progress = o.progress;
    std::vector<CaseSpec> cases;
    for (const auto& input : o.data)
        for (auto& c : discoverCases(input)) cases.push_back(std::move(c));
    StagedFolder folder(o.out, o.force);
    QueryContext c = openQueryContext(o.kb, {usesImages(lo.retrieval.method), o.extractor, {}, 0, o.exactImages});
    std::vector<LineEvalResult> results;
    for (const CaseSpec& spec : cases) {
        const LabelledVolume v = loadCase(spec, c.kb.vocab(), StructureTable::defaults());
        try {
            results.push_back(evaluateLines(*c.retriever, c.extractor.get(), v, lo));
        } catch (const Error& e) {
            throw Error(e.reason(), v.source);
        }
    }
    const std::string md = lineEvalMarkdown("User-style lines (" + o.method + (c.extractorInfo ? ", " + c.extractorId() : "") +
                                                ") against " + o.kb.filename().string(),
                                            results, c.kb.vocab());
    writeTextFileAtomically(folder.path() / "lines.md", md, true);
    folder.commit();
    return md;
}

}  // namespace cbr
