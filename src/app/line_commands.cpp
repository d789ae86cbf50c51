// The evaluate-lines command.
#include "app/line_commands.h"

#include <iostream>

#include "app/cli_args.h"
#include "core/error.h"
#include "core/paths.h"
#include "features/extractor.h"
#include "kb/kb_store.h"
#include "retrieval/line_evaluation.h"
#include "tf/tf_json.h"
#include "volume/structures.h"

namespace cbr {

void runLineEvaluation(const LineEvalCommandOptions& o) {
    LineEvalOptions lo;
    lo.retrieval.method = parseMethod(o.method);
    lo.linesPerVolume = o.lines;
    lo.seed = o.seed;
    lo.progress = o.progress;
    std::vector<CaseSpec> cases;
    for (const auto& input : o.data)
        for (auto& c : discoverCases(input)) cases.push_back(std::move(c));
    StagedFolder folder(o.out, o.force);
    const KbStore kb = KbStore::open(o.kb, false);
    std::unique_ptr<FeatureExtractor> extractor;
    std::string extractorId;
    if (usesImages(lo.retrieval.method)) {
        const ExtractorInfo info = kbExtractor(kb, o.extractor);
        extractor = extractorForKb(info);
        extractorId = info.id;
    }
    const Retriever retriever(loadRetrievalKb(kb, extractorId), {}, 2);
    std::vector<LineEvalResult> results;
    for (const CaseSpec& c : cases) {
        const LabelledVolume v = loadCase(c, kb.vocab(), StructureTable::defaults());
        try {
            results.push_back(evaluateLines(retriever, extractor.get(), v, lo));
        } catch (const Error& e) {
            throw Error(e.reason(), v.source);
        }
    }
    const std::string md = lineEvalMarkdown("User-style lines (" + o.method + (extractorId.empty() ? "" : ", " + extractorId) +
                                                ") against " + o.kb.filename().string(),
                                            results, kb.vocab());
    writeTextFileAtomically(folder.path() / "lines.md", md, true);
    folder.commit();
    std::cout << md;
}

}  // namespace cbr
