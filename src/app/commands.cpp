// CLI commands: phantom, kb build|add|info, demo. Errors become one line on stderr
// (`cbrtf: error: <reason> (<file>)`) and a non-zero exit.
#include "app/commands.h"

#include <cstdio>
#include <fstream>
#include <cmath>
#include <iostream>
#include <map>
#include <sstream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "app/cli_args.h"
#include "app/demo.h"
#include "app/line_commands.h"
#include "app/server.h"
#include "app/tf_commands.h"
#include "app/volume_commands.h"
#include "core/error.h"
#include "core/paths.h"
#include "kb/kb_build.h"
#include "kb/kb_info.h"
#include "phantom/phantom_writer.h"
#include "features/extractor.h"
#include "features/band_features.h"
#include "features/kb_features.h"
#include "report/bar_chart.h"
#include "retrieval/query.h"
#include "core/progress.h"
#include "retrieval/query_trust.h"
#include "volume/volume_io.h"
#include "retrieval/eval_report.h"
#include "retrieval/evaluation.h"

namespace fs = std::filesystem;

namespace cbr {
namespace {

struct EvaluateOptions {
    fs::path kb, out;
    int folds = 10;
    std::uint64_t seed = 0;
    std::string methods = "ed,dtw,cnn,two-stage,fused";
    std::vector<std::string> extractors;
    std::vector<std::size_t> topNs;
    std::size_t votes = 1;
    fs::path queries;
    int band = -1;
    std::vector<std::string> fusions;  // "image:location" weight pairs, for choosing the fused method's weights
    bool force = false;
};


void runEvaluate(const EvaluateOptions& o) {
    std::vector<EvalMethod> methods;
    bool needsFeatures = false;
    const std::string bandNote = o.band >= 0 ? " (DTW band " + std::to_string(o.band) + ")" : "";
    for (const auto& name : splitList(o.methods)) {
        const RetrievalMethod m = parseMethod(name);
        if (m == RetrievalMethod::dtw || m == RetrievalMethod::twoStage || m == RetrievalMethod::fused) {
            methods.push_back({name + bandNote, m, 40, 1, {}, false});
            if (o.votes > 1) methods.push_back({name + bandNote + " (vote " + std::to_string(o.votes) + ")", m, 40, o.votes, {}, false});
            continue;
        }
        needsFeatures |= usesImages(m);
        methods.push_back({name, m, 40, 1, {}, false});
        if (o.votes > 1) methods.push_back({name + " (vote " + std::to_string(o.votes) + ")", m, 40, o.votes, {}, false});
    }
    for (std::size_t n : o.topNs) methods.push_back({"two-stage (N=" + std::to_string(n) + ")", RetrievalMethod::twoStage, n, 1, {}, true});
    for (const std::string& f : o.fusions) {
        const auto colon = f.find(':');
        FusionWeights w;
        try {
            if (colon == std::string::npos) throw std::invalid_argument(f);
            w = {std::stod(f.substr(0, colon)), std::stod(f.substr(colon + 1))};
        } catch (const std::exception&) {
            throw Error("fusion weights must be image:location pairs of numbers, got '" + f + "'", "--fusion");
        }
        methods.push_back({"fused (image " + f.substr(0, colon) + ", location " + f.substr(colon + 1) + ")",
                           RetrievalMethod::fused, 40, 1, w, true});
        needsFeatures = true;
    }
    needsFeatures |= !o.topNs.empty();
    if (methods.empty()) throw Error("no methods to evaluate", "--methods");
    StagedFolder folder(o.out, o.force);
    const KbStore kb = KbStore::open(o.kb, false);
    const std::string title = o.queries.empty() ? "Retrieval evaluation of " + o.kb.filename().string()
                                                : "Queries from " + o.queries.filename().string() + " against " + o.kb.filename().string();
    EvalSuite suite{title, {}, kb.vocab()};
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
            if (e == 0 || usesImages(m.method)) run.push_back(m);
        DtwOptions dtw;
        dtw.bandRadius = o.band;
        const Retriever retriever(loadRetrievalKb(kb, extractors[e]), dtw);
        std::optional<RetrievalKb> queries;
        if (!o.queries.empty()) queries = loadRetrievalKb(KbStore::open(o.queries, false), extractors[e]);
        EvalOptions eo;
        eo.queries = queries ? &*queries : nullptr;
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


struct RetrieveOptions {
    fs::path kb, volume;
    std::string from, to, method = "fused", extractor;
    std::size_t topN = 40, keep = 5, votes = 1;
    bool extend = false, json = false;
};


std::string formatVec(Vec3 v) {
    char b[96];
    std::snprintf(b, sizeof b, "(%.1f, %.1f, %.1f)", v.x, v.y, v.z);
    return b;
}

void runRetrieve(const RetrieveOptions& o) {
    const RetrievalMethod method = parseMethod(o.method);
    const Vec3 from = parsePoint(o.from, "--from"), to = parsePoint(o.to, "--to");
    const KbStore kb = KbStore::open(o.kb, false);
    const bool image = usesImages(method);
    std::optional<ExtractorInfo> info;
    std::unique_ptr<FeatureExtractor> extractor;
    if (image) {
        info = kbExtractor(kb, o.extractor);
        extractor = extractorForKb(*info);
    }
    const Retriever retriever(loadRetrievalKb(kb, info ? info->id : ""), {}, 2);
    const CtVolume ct = readCtVolume(o.volume);
    QueryOptions qo;
    qo.extendToVolume = o.extend;
    QueryResult r;
    try {
        r = runQuery(retriever, extractor.get(), ct, from, to, {method, o.topN, o.keep, false, {}}, o.votes, qo);
    } catch (const Error& e) {
        if (!e.where().empty()) throw;
        throw Error(e.reason(), "--from/--to in " + o.volume.string());
    }
    const RetrievalKb& rk = retriever.kb();
    std::map<std::int64_t, std::string> volumeName;
    for (const auto& v : kb.volumes()) volumeName[v.id] = v.name;
    // Runs of equal labels along the query, in mm from its entry point.
    struct Run {
        std::string label;
        double fromMm, toMm;
    };
    std::vector<Run> runs;
    const double step = r.ray.profile.stepMm;
    for (std::size_t i = 0; i < r.sampleLabels.size(); ++i) {
        const std::string name = rk.vocab.names.at(r.sampleLabels[i]);
        if (runs.empty() || runs.back().label != name) runs.push_back({name, i * step, i * step});
        runs.back().toMm = i * step;
    }
    if (o.json) {
        nlohmann::json matches = nlohmann::json::array();
        for (const Match& m : r.matches) {
            const KbRay& k = rk.rays[m.ray];
            std::vector<std::string> sois;
            for (auto s : k.ray.sois) sois.push_back(rk.vocab.names[s]);
            matches.push_back({{"ray_id", k.id}, {"volume", volumeName[k.volumeId]}, {"axis", k.ray.axis},
                               {"image_distance", m.imageDistance}, {"profile_distance", m.profileDistance}, {"sois", sois}});
        }
        std::vector<std::string> sois, labels;
        for (auto s : r.sois) sois.push_back(rk.vocab.names[s]);
        for (auto l : r.sampleLabels) labels.push_back(rk.vocab.names[l]);
        nlohmann::json out = {{"method", methodName(method)},
                                    {"extractor", info ? info->id : ""},
                                    {"sois", sois},
                                    {"query", {{"entry_mm", {r.ray.profile.entryMm.x, r.ray.profile.entryMm.y, r.ray.profile.entryMm.z}},
                                               {"exit_mm", {r.ray.profile.exitMm.x, r.ray.profile.exitMm.y, r.ray.profile.exitMm.z}},
                                               {"axis", r.ray.primaryAxis},
                                               {"step_mm", step},
                                               {"samples", r.ray.profile.intensity.size()}}},
                                    {"matches", matches},
                                    {"sample_labels", labels},
                                    {"feature_ms", r.featureMs},
                                    {"retrieve_ms", r.retrieveMs}};
        out.update(queryTrustJson(r, rk.vocab));
        std::cout << out.dump(2) << "\n";
        return;
    }
    std::cout << "SOIs: " << soisWithConfidence(r, rk.vocab) << "\n";
    if (r.familiarity.far) warn(r.familiarity.message);
    std::cout << "query: " << r.ray.profile.intensity.size() << " samples every " << step << " mm along axis "
              << "xyz"[r.ray.primaryAxis] << ", " << formatVec(r.ray.profile.entryMm) << " to " << formatVec(r.ray.profile.exitMm)
              << " mm\n";
    std::cout << "matches (" << methodName(method) << (info ? ", " + info->id : "") << "):\n";
    for (std::size_t i = 0; i < r.matches.size(); ++i) {
        const Match& m = r.matches[i];
        const KbRay& k = rk.rays[m.ray];
        std::string sois;
        for (auto s : k.ray.sois) sois += (sois.empty() ? "" : ",") + rk.vocab.names[s];
        char line[256];
        std::snprintf(line, sizeof line, "  %zu. %s ray %lld (axis %c)  image %s  profile %s  [%s]\n", i + 1,
                      volumeName[k.volumeId].c_str(), (long long)k.id, "xyz"[k.ray.axis],
                      m.imageDistance < 0 ? "-" : std::to_string(m.imageDistance).c_str(),
                      m.profileDistance < 0 ? "-" : std::to_string(m.profileDistance).c_str(), sois.c_str());
        std::cout << line;
    }
    std::cout << "labels along the query:";
    for (const Run& run : runs) std::cout << " " << run.label << " " << run.fromMm << "-" << run.toMm << " mm;";
    std::cout << "\ntime: features " << r.featureMs << " ms, retrieval " << r.retrieveMs << " ms\n";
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
    phantom->add_option("--calibrate-with", ph.calibrateWith,
                        "labelled real CTs (folder or label-map JSON): compare their HU with the population's, per phase, "
                        "in population.md");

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

    std::string featureModel;
    bool featureBuiltin = false;
    std::size_t featureBatch = 16;
    auto* kbFeatures = kb->add_subcommand("features", "compute and store the KB's image features for one extractor (and, once, its ray-band features)");
    kbFeatures->add_option("--kb", kbPath, "KB file")->required();
    auto* modelOpt = kbFeatures->add_option("--model", featureModel, "ONNX model file or name (searched in $CBRTF_MODEL_PATH, ../shared/models)");
    kbFeatures->add_flag("--builtin", featureBuiltin, "the model-free builtin-v1 extractor")->excludes(modelOpt);
    kbFeatures->add_option("--batch", featureBatch, "images per forward pass")->capture_default_str()->check(CLI::Range(1, 256));
    kbFeatures->add_flag("--quiet", quiet, "no progress output");

    RetrieveOptions rt;
    auto* retrieveCmd = app.add_subcommand("retrieve", "retrieve the KB rays most similar to a line drawn through a volume");
    retrieveCmd->add_option("--kb", rt.kb, "KB file")->required();
    retrieveCmd->add_option("--volume", rt.volume, "the CT (any readable format or a DICOM folder)")->required();
    retrieveCmd->add_option("--from", rt.from, "first point x,y,z (mm, LPS)")->required();
    retrieveCmd->add_option("--to", rt.to, "second point x,y,z (mm, LPS)")->required();
    retrieveCmd->add_option("--method", rt.method, "ed, dtw, cnn, two-stage (the paper's) or fused (ours)")->capture_default_str();
    retrieveCmd->add_option("--extractor", rt.extractor, "the KB's extractor id (default: its first)");
    retrieveCmd->add_option("--top-n", rt.topN, "image-stage candidates for two-stage and fused")->capture_default_str()->check(CLI::Range(1, 100000));
    retrieveCmd->add_option("--keep", rt.keep, "matches to print")->capture_default_str()->check(CLI::Range(1, 1000));
    retrieveCmd->add_option("--votes", rt.votes, "SOIs by majority over the best k matches")->capture_default_str()->check(CLI::Range(1, 1000));
    retrieveCmd->add_flag("--extend", rt.extend, "use the whole line through the volume, not just the segment");
    retrieveCmd->add_flag("--json", rt.json, "print JSON");

    QueryCommandOptions qc;
    bool noOptimise = false;
    auto* queryCmd = app.add_subcommand("query", "design a transfer function from a line drawn through a volume");
    queryCmd->add_option("--kb", qc.kb, "KB file")->required();
    queryCmd->add_option("--volume", qc.volume, "the CT (any readable format or a DICOM folder)")->required();
    queryCmd->add_option("--from", qc.from, "first point x,y,z (mm, LPS)")->required();
    queryCmd->add_option("--to", qc.to, "second point x,y,z (mm, LPS)")->required();
    queryCmd->add_option("--target", qc.targets, "visibility targets, e.g. bone=0.7,lung=0.3 (default: uniform)");
    queryCmd->add_option("--method", qc.method, "retrieval method")->capture_default_str();
    queryCmd->add_option("--extractor", qc.extractor, "the KB's extractor id (default: its first)");
    queryCmd->add_option("--out", qc.out, "TF JSON to write (the optimised TF)")->required();
    queryCmd->add_option("--report", qc.report, "also write a JSON report: SOIs, labels, tents, initial and optimised TF");
    queryCmd->add_flag("--no-optimise", noOptimise, "keep the initial apex opacities (0.3)");
    queryCmd->add_flag("--extend", qc.extend, "use the whole line through the volume, not just the segment");
    queryCmd->add_flag("--force", qc.force, "replace existing outputs");

    RenderCommandOptions rc;
    std::string tfFormat;
    bool perspective = false, noShading = false;
    auto* renderCmd = app.add_subcommand("render", "render a volume with a transfer function (DVR) to PNG");
    renderCmd->add_option("--volume", rc.volume, "the CT")->required();
    renderCmd->add_option("--tf", rc.tf, "TF file: cbrtf JSON, Slicer .vp / .vp.json or ParaView JSON")->required();
    renderCmd->add_option("--tf-format", tfFormat, "cbrtf, slicer-vp, slicer-vp-json or paraview (default: detected)");
    renderCmd->add_option("--azimuth", rc.camera.azimuthDeg, "degrees about the superior axis (90: from the patient's left)")->capture_default_str();
    renderCmd->add_option("--elevation", rc.camera.elevationDeg, "degrees, -90..90 (90: from above the head)")->capture_default_str();
    renderCmd->add_option("--roll", rc.camera.rollDeg, "degrees about the viewing direction")->capture_default_str();
    renderCmd->add_option("--zoom", rc.camera.zoom, "1: the volume just fits")->capture_default_str();
    int size = 512;
    renderCmd->add_option("--size", size, "image width and height in pixels (16..4096)")->capture_default_str();
    renderCmd->add_option("--step", rc.render.stepMm, "sample step in mm (0: half the smallest spacing)")->capture_default_str();
    renderCmd->add_flag("--perspective", perspective, "perspective instead of orthographic projection");
    renderCmd->add_flag("--no-shading", noShading, "no gradient (Phong) shading");
    renderCmd->add_option("--out", rc.out, "PNG to write")->required();
    renderCmd->add_flag("--force", rc.force, "replace an existing PNG");

    TfExportOptions te;
    auto* tfCmd = app.add_subcommand("tf", "transfer-function files");
    tfCmd->require_subcommand(1);
    auto* tfExport = tfCmd->add_subcommand("export", "convert a TF to 3D Slicer (.vp, .vp.json) or ParaView JSON");
    tfExport->add_option("--tf", te.tf, "TF file (any supported format)")->required();
    tfExport->add_option("--out", te.out, "file to write")->required();
    tfExport->add_option("--format", te.format, "slicer-vp, slicer-vp-json, paraview or cbrtf (default: from --out's name)");
    tfExport->add_flag("--force", te.force, "replace an existing file");
    TfOptimiseOptions to;
    auto* tfOptimise = tfCmd->add_subcommand("optimise", "tune a TF's apex opacities to visibility targets (anterior view)");
    tfOptimise->add_option("--volume", to.volume, "the CT")->required();
    tfOptimise->add_option("--tf", to.tf, "starting TF (any supported format)")->required();
    tfOptimise->add_option("--target", to.targets, "e.g. bone=0.7,lung=0.3 (default: uniform)");
    tfOptimise->add_option("--out", to.out, "TF JSON to write")->required();
    tfOptimise->add_flag("--force", to.force, "replace an existing file");

    ServeOptions serve;
    auto* serveCmd = app.add_subcommand(
        "serve", "serve the web app over a KB and folders of CTs (neither given: the demo's, made first if missing)");
    serveCmd->add_option("--kb", serve.kb, "KB file (with image features)");
    serveCmd->add_option("--data", serve.data, "folder(s) of CT volumes (.nii.gz, .nii, .nrrd, .mha, .mhd)");
    serveCmd->add_option("--port", serve.port, "TCP port (0: any free one)")->capture_default_str()->check(CLI::Range(0, 65535));
    serveCmd->add_option("--host", serve.host, "address to bind")->capture_default_str();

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
    evalCmd->add_option("--methods", ev.methods, "comma-separated: ed, dtw, cnn, two-stage, fused")->capture_default_str();
    evalCmd->add_option("--extractors", extractorList, "comma-separated extractor ids, or all (default: the KB's first)");
    evalCmd->add_option("--top-n", ev.topNs, "also two-stage with these N (Table A2), e.g. 5,10,20,40,80,160")->delimiter(',');
    evalCmd->add_option("--votes", ev.votes, "also top-k voting with k = this")->capture_default_str();
    evalCmd->add_option("--band", ev.band, "Sakoe-Chiba band radius for DTW (an approximation; default: none)")->check(CLI::Range(0, 100000));
    evalCmd->add_option("--queries", ev.queries, "query with every ray of this KB instead of folds (e.g. real CTs against phantoms)");
    evalCmd->add_option("--fusion", ev.fusions, "also fused with these image:location weights, e.g. 1:2.5,2:5")->delimiter(',');
    evalCmd->add_flag("--force", ev.force, "replace an existing report folder");

    ConvertOptions cv;
    auto* convertCmd = app.add_subcommand("convert", "write a volume (any format, or a DICOM folder) as NIfTI, NRRD or MetaImage");
    convertCmd->add_option("--in", cv.in, "input volume file or DICOM series folder")->required();
    convertCmd->add_option("--out", cv.out, "output file (.nii.gz, .nrrd, .mha)")->required();
    convertCmd->add_option("--order", cv.order, "storage order of the output, e.g. LPS (the patient frame), RAS, PIL")->capture_default_str();
    convertCmd->add_flag("--labels", cv.labels, "the input is a label map (integer values 0..255)");
    convertCmd->add_flag("--force", cv.force, "replace an existing output file");

    LineEvalCommandOptions le;
    auto* linesCmd = app.add_subcommand("evaluate-lines", "retrieval on seeded random lines through labelled volumes, as users draw them");
    linesCmd->add_option("--kb", le.kb, "KB file")->required();
    linesCmd->add_option("--out", le.out, "report folder (must not exist)")->required();
    linesCmd->add_option("data", le.data, "labelled volumes: folders or label-map JSON files")->required();
    linesCmd->add_option("--lines", le.lines, "lines per volume")->capture_default_str()->check(CLI::Range(1, 100000));
    linesCmd->add_option("--seed", le.seed, "line seed")->capture_default_str();
    linesCmd->add_option("--method", le.method, "ed, dtw, cnn, two-stage or fused")->capture_default_str();
    linesCmd->add_option("--extractor", le.extractor, "image feature extractor id (default: the KB's first)");
    linesCmd->add_flag("--force", le.force, "replace an existing report folder");
    bool linesQuiet = false;
    linesCmd->add_flag("--quiet", linesQuiet, "no progress output");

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
        } else if (*kbFeatures) {
            if (!featureBuiltin && featureModel.empty()) featureModel = defaultExtractorSpec().model;
            ExtractorSpec spec = featureBuiltin ? builtinExtractorSpec() : presetSpec(featureModel);
            spec.batchSize = int(featureBatch);
            auto extractor = makeExtractor(spec);
            KbStore store = KbStore::open(kbPath, true);
            const std::size_t n = computeKbFeatures(store, *extractor, featureBatch, !quiet);
            std::cout << "stored " << n << " feature vectors for " << extractor->info().id << "\n";
            if (storedBandExtractor(store).empty()) {
                const std::size_t b = computeKbBandFeatures(store, !quiet);
                std::cout << "stored the ray-band features of " << b << " rays (" << BandExtractor().info().id << ")\n";
            }
        } else if (*queryCmd) {
            qc.optimise = !noOptimise;
            runQueryCommand(qc);
        } else if (*renderCmd) {
            if (!tfFormat.empty()) rc.tfFormat = tfFormat;
            rc.camera.width = rc.camera.height = size;
            rc.camera.projection = perspective ? Projection::perspective : Projection::orthographic;
            rc.render.shading = !noShading;
            runRenderCommand(rc);
        } else if (*tfOptimise) {
            runTfOptimise(to);
        } else if (*tfExport) {
            runTfExport(te);
        } else if (*retrieveCmd) {
            runRetrieve(rt);
        } else if (*evalCmd) {
            ev.extractors = splitList(extractorList);
            runEvaluate(ev);
        } else if (*convertCmd) {
            runConvert(cv);
        } else if (*linesCmd) {
            le.progress = !linesQuiet;
            runLineEvaluation(le);
        } else if (*serveCmd) {
            runServe(serve);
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
