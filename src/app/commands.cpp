// CLI commands: phantom, kb build|add|info, demo. Errors become one line on stderr
// (`cbrtf: error: <reason> (<file>)`) and a non-zero exit.
#include "app/commands.h"

#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/paths.h"
#include "kb/kb_build.h"
#include "kb/kb_info.h"
#include "phantom/phantom_writer.h"
#include "report/bar_chart.h"
#include "retrieval/eval_report.h"
#include "retrieval/evaluation.h"

namespace fs = std::filesystem;

namespace cbr {
namespace {

struct DemoOptions {
    fs::path out = "cbrtf-demo";
    int count = 20;
    std::uint64_t seed = 1;
    bool force = false;
};

void runDemo(const DemoOptions& o) {
    StagedFolder folder(o.out, o.force);
    const fs::path phantoms = folder.path() / "phantoms";
    std::fprintf(stderr, "demo: generating %d phantom patients (seed %llu)\n", o.count, (unsigned long long)o.seed);
    writePhantomPopulation(phantoms, {o.count, o.seed, PhantomLayout::Nifti, false, true});
    const fs::path kbPath = folder.path() / "kb.sqlite";
    std::fprintf(stderr, "demo: building the knowledge database\n");
    buildKb({phantoms}, kbPath, {});
    const KbSummary s = KbStore::open(kbPath, false).summary();
    std::ofstream md(folder.path() / "README.md");
    md << "# cbrtf demo\n\nPhantom population: `phantoms/` (see `phantoms/population.md`).\n\n"
       << "Knowledge database `kb.sqlite`:\n\n```\n" << formatKbInfo(s) << "```\n";
    folder.commit();
    std::cout << formatKbInfo(s) << "demo written to " << o.out.string() << "\n";
}

struct EvaluateOptions {
    fs::path kb, out;
    int folds = 10;
    std::uint64_t seed = 0;
    std::string methods = "ed,dtw,cnn,two-stage";
    std::vector<std::string> extractors;
    std::vector<std::size_t> topNs;
    std::size_t votes = 1;
    bool force = false;
};

std::vector<std::string> splitList(const std::string& csv) {
    std::vector<std::string> out;
    std::stringstream ss(csv);
    for (std::string item; std::getline(ss, item, ',');)
        if (!item.empty()) out.push_back(item);
    return out;
}

void runEvaluate(const EvaluateOptions& o) {
    std::vector<EvalMethod> methods;
    bool needsFeatures = false;
    for (const auto& name : splitList(o.methods)) {
        const RetrievalMethod m = parseMethod(name);
        needsFeatures |= m == RetrievalMethod::cnn || m == RetrievalMethod::twoStage;
        methods.push_back({name, m, 40, 1});
        if (o.votes > 1) methods.push_back({name + " (vote " + std::to_string(o.votes) + ")", m, 40, o.votes});
    }
    for (std::size_t n : o.topNs) methods.push_back({"two-stage (N=" + std::to_string(n) + ")", RetrievalMethod::twoStage, n, 1});
    needsFeatures |= !o.topNs.empty();
    if (methods.empty()) throw Error("no methods to evaluate", "--methods");
    StagedFolder folder(o.out, o.force);
    const KbStore kb = KbStore::open(o.kb, false);
    EvalSuite suite{"Retrieval evaluation of " + o.kb.filename().string(), {}, kb.vocab()};
    std::vector<std::string> extractors = o.extractors;
    if (extractors == std::vector<std::string>{"all"}) {
        extractors.clear();
        for (const auto& e : kb.extractors()) extractors.push_back(e.id);
        if (extractors.empty()) throw Error("the KB has no image features", o.kb.string());
    } else if (extractors.empty()) {
        for (const auto& e : kb.extractors()) extractors.push_back(e.id);
        if (extractors.empty() && needsFeatures)
            throw Error("the KB has no image features; run `cbrtf kb features` or evaluate only ed,dtw", o.kb.string());
        if (extractors.size() > 1) extractors.resize(1);
    }
    if (extractors.empty()) extractors.push_back("");
    for (std::size_t e = 0; e < extractors.size(); ++e) {
        // Profile-only methods do not depend on the extractor: evaluate them once.
        std::vector<EvalMethod> run;
        for (const auto& m : methods)
            if (e == 0 || m.method == RetrievalMethod::cnn || m.method == RetrievalMethod::twoStage) run.push_back(m);
        const Retriever retriever(loadRetrievalKb(kb, extractors[e]));
        EvalOptions eo;
        eo.folds = o.folds;
        eo.seed = o.seed;
        eo.methods = run;
        suite.runs.push_back(evaluate(retriever, eo));
    }
    std::ofstream(folder.path() / "evaluation.md") << evalMarkdown(suite);
    std::ofstream(folder.path() / "evaluation.json") << evalJson(suite).dump(2) << "\n";
    writeBarChart(recallChart(suite), folder.path() / "recall.png");
    folder.commit();
    std::cout << evalMarkdown(suite);
}

}  // namespace

int runCli(int argc, char** argv) {
    CLI::App app{"cbrtf: transfer functions for direct volume rendering by content-based retrieval"};
    app.require_subcommand(1);
    app.set_version_flag("--version", "cbrtf 0.1.0");

    PhantomPopulationOptions ph;
    std::string layout = "nifti";
    fs::path phOut;
    bool quiet = false;
    auto* phantom = app.add_subcommand("phantom", "write a population of labelled phantom CTs");
    phantom->add_option("--count", ph.count, "number of patients")->capture_default_str();
    phantom->add_option("--seed", ph.seed, "population seed")->capture_default_str();
    phantom->add_option("--out", phOut, "output folder (must not exist)")->required();
    phantom->add_option("--layout", layout, "nifti or ircadb")->check(CLI::IsMember({"nifti", "ircadb"}))->capture_default_str();
    phantom->add_flag("--force", ph.force, "replace an existing output folder");
    phantom->add_flag("--quiet", quiet, "no progress output");

    auto* kb = app.add_subcommand("kb", "build, extend or inspect a knowledge database");
    kb->require_subcommand(1);
    KbBuildOptions build;
    fs::path kbOut, kbPath;
    std::vector<fs::path> inputs;
    std::string soiList;
    bool json = false;
    auto* kbBuild = kb->add_subcommand("build", "build a KB from labelled volumes");
    kbBuild->add_option("--out", kbOut, "KB file to write")->required();
    kbBuild->add_option("inputs", inputs, "label-map JSON, folder with labels.json, 3D-IRCADb patient(s)")->required();
    kbBuild->add_option("--rays-per-axis", build.params.raysPerAxis)->capture_default_str()->check(CLI::Range(1, 4096));
    kbBuild->add_option("--step", build.params.stepMm, "profile step in mm")->capture_default_str()->check(CLI::Range(0.05, 50.0));
    kbBuild->add_option("--min-run", build.params.minRun, "samples for a ray to contain an SOI")->capture_default_str()->check(CLI::Range(1, 1000));
    kbBuild->add_option("--soi", soiList, "comma-separated SOI vocabulary (default: artery,bone,kidney,liver,lung,spleen)");
    kbBuild->add_flag("--force", build.force, "replace an existing KB");
    kbBuild->add_flag("--quiet", quiet, "no progress output");
    auto* kbAdd = kb->add_subcommand("add", "add labelled volumes to a KB");
    kbAdd->add_option("--kb", kbPath, "KB file")->required();
    kbAdd->add_option("inputs", inputs, "label-map JSON, folder with labels.json, 3D-IRCADb patient(s)")->required();
    kbAdd->add_flag("--quiet", quiet, "no progress output");
    auto* kbInfo = kb->add_subcommand("info", "summarise a KB");
    kbInfo->add_option("--kb", kbPath, "KB file")->required();
    kbInfo->add_flag("--json", json, "print JSON");
    bool listVolumes = false;
    kbInfo->add_flag("--volumes", listVolumes, "also list the volumes");

    DemoOptions demo;
    auto* demoCmd = app.add_subcommand("demo", "generate phantoms, build the KB and report");
    demoCmd->add_option("--out", demo.out, "output folder")->capture_default_str();
    demoCmd->add_option("--count", demo.count, "number of phantom patients")->capture_default_str()->check(CLI::Range(2, 200));
    demoCmd->add_option("--seed", demo.seed, "population seed")->capture_default_str();
    demoCmd->add_flag("--force", demo.force, "replace an existing output folder");

    EvaluateOptions ev;
    std::string extractorList;
    auto* evalCmd = app.add_subcommand("evaluate", "cross-validated retrieval recall, precision and time (the paper's protocol)");
    evalCmd->add_option("--kb", ev.kb, "KB file")->required();
    evalCmd->add_option("--out", ev.out, "report folder (must not exist)")->required();
    evalCmd->add_option("--folds", ev.folds, "number of folds")->capture_default_str();
    evalCmd->add_option("--seed", ev.seed, "0: folds in KB order; else a seeded shuffle")->capture_default_str();
    evalCmd->add_option("--methods", ev.methods, "comma-separated: ed, dtw, cnn, two-stage")->capture_default_str();
    evalCmd->add_option("--extractors", extractorList, "comma-separated extractor ids, or all (default: the KB's first)");
    evalCmd->add_option("--top-n", ev.topNs, "also two-stage with these N (Table A2), e.g. 5,10,20,40,80,160")->delimiter(',');
    evalCmd->add_option("--votes", ev.votes, "also top-k voting with k = this")->capture_default_str();
    evalCmd->add_flag("--force", ev.force, "replace an existing report folder");

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    }
    try {
        if (*phantom) {
            ph.layout = layout == "ircadb" ? PhantomLayout::Ircadb : PhantomLayout::Nifti;
            ph.progress = !quiet;
            writePhantomPopulation(phOut, ph);
        } else if (*kbBuild) {
            if (!soiList.empty()) build.vocab = SoiVocabulary::fromSoiList(soiList);
            build.progress = !quiet;
            const auto r = buildKb(inputs, kbOut, build);
            std::cout << formatKbInfo(KbStore::open(kbOut, false).summary());
            if (r.skipped) std::cout << r.skipped << " volumes were already in the resumed build\n";
        } else if (*kbAdd) {
            const auto r = addToKb(inputs, kbPath, !quiet);
            std::cout << "added " << r.added << " volumes, " << r.skipped << " already present\n";
        } else if (*kbInfo) {
            const KbStore store = KbStore::open(kbPath, false);
            const KbSummary s = store.summary();
            std::cout << (json ? kbInfoJson(s).dump(2) + "\n" : formatKbInfo(s));
            if (listVolumes && !json) std::cout << formatVolumeList(store.volumes());
        } else if (*evalCmd) {
            ev.extractors = splitList(extractorList);
            runEvaluate(ev);
        } else if (*demoCmd) {
            runDemo(demo);
        }
    } catch (const Error& e) {
        std::fprintf(stderr, "cbrtf: error: %s\n", e.what());
        return 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "cbrtf: error: %s\n", e.what());
        return 1;
    }
    return 0;
}

}  // namespace cbr
