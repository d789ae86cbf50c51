// CLI commands: phantom, kb build|add|info, demo. Errors become one line on stderr
// (`cbrtf: error: <reason> (<file>)`) and a non-zero exit.
#include "app/commands.h"

#include <cstdio>
#include <fstream>
#include <iostream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/paths.h"
#include "kb/kb_build.h"
#include "kb/kb_info.h"
#include "phantom/phantom_writer.h"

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
