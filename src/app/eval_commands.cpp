// `cbrtf evaluate` (cross-validated retrieval recall, precision and time) and `cbrtf
// evaluate-lines` (retrieval on user-style lines): options in, design/evaluation_runs.h.
#include <iostream>
#include <memory>

#include <CLI/CLI.hpp>

#include "app/cli_args.h"
#include "app/commands.h"
#include "design/evaluation_runs.h"

namespace cbr {

void addEvalCommands(CLI::App& app) {
    auto ev = std::make_shared<KbEvaluationOptions>();
    auto methods = std::make_shared<std::string>("ed,dtw,cnn,two-stage,fused");
    auto extractors = std::make_shared<std::string>();
    auto* evaluate = app.add_subcommand("evaluate", "cross-validated retrieval recall, precision and time (the paper's protocol)");
    evaluate->add_option("--kb", ev->kb, "KB file")->required();
    evaluate->add_option("--out", ev->out, "report folder (must not exist)")->required();
    evaluate->add_option("--folds", ev->folds, "number of folds")->capture_default_str();
    evaluate->add_option("--seed", ev->seed, "0: folds in KB order; else a seeded shuffle")->capture_default_str();
    evaluate->add_option("--methods", *methods, "comma-separated: ed, dtw, cnn, two-stage, fused")->capture_default_str();
    evaluate->add_option("--extractors", *extractors, "comma-separated extractor ids, or all (default: the KB's first)");
    evaluate->add_option("--top-n", ev->topNs, "also two-stage with these N (Table A2), e.g. 5,10,20,40,80,160")->delimiter(',');
    evaluate->add_option("--votes", ev->votes, "also top-k voting with k = this")->capture_default_str();
    evaluate->add_option("--band", ev->band, "Sakoe-Chiba band radius for DTW (an approximation; default: none)")->check(CLI::Range(0, 100000));
    evaluate->add_option("--queries", ev->queries, "query with every ray of this KB instead of folds (e.g. real CTs against phantoms)");
    evaluate->add_option("--fusion", ev->fusions, "also fused with these image:location weights, e.g. 1:2.5,2:5")->delimiter(',');
    evaluate->add_flag("--exact-images", ev->exactImages, "scan every ray in the image stage, ignoring the KB's image index");
    evaluate->add_flag("--force", ev->force, "replace an existing report folder");
    evaluate->callback([ev, methods, extractors] {
        KbEvaluationOptions o = *ev;
        o.methods = splitList(*methods);
        o.extractors = splitList(*extractors);
        std::cout << evaluateKb(o);
    });

    auto le = std::make_shared<LineEvaluationOptions>();
    auto quiet = std::make_shared<bool>(false);
    auto* lines = app.add_subcommand("evaluate-lines", "retrieval on seeded random lines through labelled volumes, as users draw them");
    lines->add_option("--kb", le->kb, "KB file")->required();
    lines->add_option("--out", le->out, "report folder (must not exist)")->required();
    lines->add_option("data", le->data, "labelled volumes: folders or label-map JSON files")->required();
    lines->add_option("--lines", le->lines, "lines per volume")->capture_default_str()->check(CLI::Range(1, 100000));
    lines->add_option("--seed", le->seed, "line seed")->capture_default_str();
    lines->add_option("--method", le->method, "ed, dtw, cnn, two-stage or fused")->capture_default_str();
    lines->add_option("--extractor", le->extractor, "image feature extractor id (default: the KB's first)");
    lines->add_flag("--exact-images", le->exactImages, "scan every ray in the image stage, ignoring the KB's image index");
    lines->add_flag("--force", le->force, "replace an existing report folder");
    lines->add_flag("--quiet", *quiet, "no progress output");
    lines->callback([le, quiet] {
        LineEvaluationOptions o = *le;
        o.progress = !*quiet;
        std::cout << evaluateLinesOf(o);
    });
}

}  // namespace cbr
