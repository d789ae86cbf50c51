// `cbrtf kb build|add|info|check|features|index`: the knowledge database's commands.
#include <cstdio>
#include <iostream>
#include <memory>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "app/commands.h"
#include "core/error.h"
#include "core/progress.h"
#include "design/kb_features.h"
#include "features/band_features.h"
#include "kb/kb_build.h"
#include "kb/kb_info.h"
#include "retrieval/image_index.h"

namespace fs = std::filesystem;

namespace cbr {
namespace {

struct KbCommandOptions {
    KbBuildOptions build;
    fs::path out, kb;
    std::vector<fs::path> inputs;
    std::string sois, model, extractor;
    bool quiet = false, json = false, volumes = false, builtin = false;
    std::size_t batch = 16;
    ImageIndexParams index;
};

// After `kb add` or `kb features`: an index kept from before no longer matches the KB.
void noteStaleIndex(const fs::path& kb) {
    if (!KbStore::open(kb, false).imageIndexExtractors().empty())
        warn("the KB's image index no longer matches its rays and features; rebuild it with `cbrtf kb index --kb " +
             kb.string() + "`");
}

void runFeatures(const KbCommandOptions& o) {
    const std::string model = o.builtin || !o.model.empty() ? o.model : defaultExtractorSpec().model;
    ExtractorSpec spec = o.builtin ? builtinExtractorSpec() : presetSpec(model);
    spec.batchSize = int(o.batch);
    auto extractor = makeExtractor(spec);
    KbStore store = KbStore::open(o.kb, true);
    const std::size_t n = computeKbFeatures(store, *extractor, o.batch, !o.quiet);
    std::cout << "stored " << n << " feature vectors for " << extractor->info().id << "\n";
    if (!bandFeaturesComplete(store)) {
        const std::size_t b = computeKbBandFeatures(store, !o.quiet);
        std::cout << "stored the ray-band features of " << b << " rays (" << BandExtractor().info().id << ")\n";
    }
}

}  // namespace

void addKbCommands(CLI::App& app) {
    auto o = std::make_shared<KbCommandOptions>();
    auto* kb = app.add_subcommand("kb", "build, extend or inspect a knowledge database");
    kb->require_subcommand(1);
    const std::string inputs = "label-map JSON, folder with labels.json, 3D-IRCADb patient(s)";

    auto* build = kb->add_subcommand("build", "build a KB from labelled volumes");
    build->add_option("--out", o->out, "KB file to write")->required();
    build->add_option("inputs", o->inputs, inputs)->required();
    build->add_option("--rays-per-axis", o->build.params.raysPerAxis)->capture_default_str()->check(CLI::Range(1, 4096));
    build->add_option("--step", o->build.params.stepMm, "profile step in mm")->capture_default_str()->check(CLI::Range(0.05, 50.0));
    build->add_option("--min-run", o->build.params.minRun, "samples for a ray to contain an SOI")->capture_default_str()->check(CLI::Range(1, 1000));
    build->add_option("--soi", o->sois, "comma-separated SOI vocabulary (default: artery,bone,kidney,liver,lung,spleen)");
    build->add_flag("--force", o->build.force, "replace an existing KB");
    build->add_flag("--quiet", o->quiet, "no progress output");
    build->callback([o] {
        KbBuildOptions b = o->build;
        if (!o->sois.empty()) b.vocab = SoiVocabulary::fromSoiList(o->sois);
        b.progress = !o->quiet;
        const auto r = buildKb(o->inputs, o->out, b);
        std::cout << formatKbInfo(KbStore::open(o->out, false).summary());
        if (r.skipped) std::cout << r.skipped << " volumes were already in the resumed build\n";
    });

    auto* add = kb->add_subcommand("add", "add labelled volumes to a KB");
    add->add_option("--kb", o->kb, "KB file")->required();
    add->add_option("inputs", o->inputs, inputs)->required();
    add->add_flag("--quiet", o->quiet, "no progress output");
    add->callback([o] {
        const auto r = addToKb(o->inputs, o->kb, !o->quiet);
        std::cout << "added " << r.added << " volumes, " << r.skipped << " already present\n";
        if (r.added) noteStaleIndex(o->kb);
    });

    auto* info = kb->add_subcommand("info", "summarise a KB");
    info->add_option("--kb", o->kb, "KB file")->required();
    info->add_flag("--json", o->json, "print JSON");
    info->add_flag("--volumes", o->volumes, "also list the volumes");
    info->callback([o] {
        const KbStore store = KbStore::open(o->kb, false);
        const KbSummary s = store.summary();
        std::cout << (o->json ? kbInfoJson(s).dump(2) + "\n" : formatKbInfo(s));
        if (o->volumes && !o->json) std::cout << formatVolumeList(store.volumes());
    });

    auto* check = kb->add_subcommand("check", "check a KB: SQLite's integrity check and every row validated as queries read it");
    check->add_option("--kb", o->kb, "KB file")->required();
    check->callback([o] {
        const KbStore store = KbStore::open(o->kb, false);
        std::vector<std::string> faults = store.check();
        for (std::string& f : imageIndexFaults(store)) faults.push_back(std::move(f));
        for (const std::string& f : faults) std::cout << "fault: " << f << "\n";
        if (!faults.empty())
            throw Error(std::to_string(faults.size()) + (faults.size() == 1 ? " fault" : " faults") + " found", o->kb.string());
        const KbSummary s = store.summary();
        std::cout << o->kb.string() << ": no faults (" << s.volumes << " volumes, " << s.images << " images, " << s.rays
                  << " rays, features of " << store.extractors().size() << " image and " << store.rayExtractors().size()
                  << " band extractors)\n";
    });

    auto* features = kb->add_subcommand(
        "features", "compute and store the KB's image features for one extractor (and, once, its ray-band features)");
    features->add_option("--kb", o->kb, "KB file")->required();
    auto* model = features->add_option("--model", o->model,
                                       "ONNX model file or name (searched in $CBRTF_MODEL_PATH, ../shared/models)");
    features->add_flag("--builtin", o->builtin, "the model-free builtin-v1 extractor")->excludes(model);
    features->add_option("--batch", o->batch, "images per forward pass")->capture_default_str()->check(CLI::Range(1, 256));
    features->add_flag("--quiet", o->quiet, "no progress output");
    features->callback([o] {
        runFeatures(*o);
        noteStaleIndex(o->kb);
    });

    auto* index = kb->add_subcommand(
        "index", "build the image stage's nearest-neighbour index (HNSW) over one extractor's features and store it in the KB");
    index->add_option("--kb", o->kb, "KB file")->required();
    index->add_option("--extractor", o->extractor, "the KB's extractor id (default: its first)");
    index->add_option("--links", o->index.links, "links per node (hnswlib's M)")->capture_default_str()->check(CLI::Range(2, 1000));
    index->add_option("--ef-construction", o->index.efConstruction, "candidates kept while inserting a node")
        ->capture_default_str()
        ->check(CLI::Range(1, 100000));
    index->add_flag("--quiet", o->quiet, "no progress output");
    index->callback([o] {
        KbStore store = KbStore::open(o->kb, true);
        ImageIndexParams p = o->index;
        p.progress = !o->quiet;
        const KbIndexReport r = indexKb(store, o->extractor, p);
        char line[256];
        std::snprintf(line, sizeof line, "stored the image index of %s: %zu rays, %.1f MB, built in %.1f s\n",
                      r.extractorId.c_str(), r.rays, r.bytes / 1e6, r.seconds);
        std::cout << line;
    });
}

}  // namespace cbr
