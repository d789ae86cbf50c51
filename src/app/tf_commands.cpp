// TF command implementations: argument checks, the pipeline call, and the output files.
#include "app/tf_commands.h"

#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "app/cli_args.h"
#include "app/tf_design.h"
#include "core/error.h"
#include "core/paths.h"
#include "core/progress.h"
#include "retrieval/query_trust.h"
#include "tf/targets.h"
#include "features/extractor.h"
#include "tf/tf_exchange.h"
#include "tf/tf_json.h"
#include "volume/volume_io.h"

namespace fs = std::filesystem;

namespace cbr {

namespace {

std::string percent(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.1f%%", 100 * v);
    return b;
}

nlohmann::json designJson(const TfDesign& d, const SoiVocabulary& vocab) {
    std::vector<std::string> sois, labels;
    for (auto s : d.query.sois) sois.push_back(vocab.names.at(s));
    for (auto l : d.query.sampleLabels) labels.push_back(vocab.names.at(l));
    const auto& p = d.query.ray.profile;
    nlohmann::json out = {{"sois", sois},
            {"query", {{"entry_mm", {p.entryMm.x, p.entryMm.y, p.entryMm.z}},
                       {"exit_mm", {p.exitMm.x, p.exitMm.y, p.exitMm.z}},
                       {"step_mm", p.stepMm},
                       {"samples", p.intensity.size()}}},
            {"sample_labels", labels},
            {"tents", tentsToJson(d.tents)},
            {"tf_initial", transferFunctionToJson(d.initial)},
            {"tf_optimised", transferFunctionToJson(d.optimised.tf)},
            {"targets", d.optimised.targets},
            {"shares_initial", d.optimised.initialShares},
            {"shares_optimised", d.optimised.shares},
            {"residual_initial", d.optimised.initialResidual},
            {"residual", d.optimised.residual},
            {"evaluations", d.optimised.evaluations},
            {"stop", d.optimised.stopReason}};
    out.update(queryTrustJson(d.query, vocab));
    return out;
}

}  // namespace

void runQueryCommand(const QueryCommandOptions& o) {
    TfDesignOptions d;
    d.retrieval.method = parseMethod(o.method);
    d.targets = o.targets;
    d.optimise = o.optimise;
    d.ray.extendToVolume = o.extend;
    const Vec3 from = parsePoint(o.from, "--from"), to = parsePoint(o.to, "--to");
    requireNewOutput(o.out, o.force);
    if (!o.report.empty()) requireNewOutput(o.report, o.force);
    const KbStore kb = KbStore::open(o.kb, false);
    std::optional<ExtractorInfo> info;
    std::unique_ptr<FeatureExtractor> extractor;
    if (usesImages(d.retrieval.method)) {
        info = kbExtractor(kb, o.extractor);
        extractor = extractorForKb(*info);
    }
    const Retriever retriever(loadRetrievalKb(kb, info ? info->id : ""), {}, 2);
    const CtVolume ct = readCtVolume(o.volume);
    TfDesign r;
    try {
        r = designTransferFunction(retriever, extractor.get(), aggregateKbStats(kb.volumes()), ct, from, to, d);
    } catch (const Error& e) {
        if (!e.where().empty()) throw;
        throw Error(e.reason(), "--from/--to in " + o.volume.string());
    }
    writeTransferFunctionJson(r.optimised.tf, o.out, o.force);
    if (!o.report.empty()) writeTextFileAtomically(o.report, designJson(r, kb.vocab()).dump(2) + "\n", o.force);

    const SoiVocabulary& vocab = kb.vocab();
    std::cout << "SOIs: " << soisWithConfidence(r.query, vocab) << "\n";
    if (r.query.familiarity.far) warn(r.query.familiarity.message);
    std::cout << "labels along the query:";
    const double step = r.query.ray.profile.stepMm;
    for (std::size_t i = 0; i < r.query.sampleLabels.size();) {
        std::size_t j = i;
        while (j < r.query.sampleLabels.size() && r.query.sampleLabels[j] == r.query.sampleLabels[i]) ++j;
        std::cout << " " << vocab.names[r.query.sampleLabels[i]] << " " << i * step << "-" << (j - 1) * step << " mm;";
        i = j;
    }
    std::cout << "\n";
    for (std::size_t m = 0; m < r.tents.size(); ++m) {
        const Tent& t = r.tents[m];
        char line[256];
        std::snprintf(line, sizeof line,
                      "  %-8s tent %7.1f / %7.1f / %7.1f HU (%s, %zu samples)  opacity %.3f -> %.3f  visibility %s -> %s "
                      "(target %s)\n",
                      t.name.c_str(), t.low, t.mean, t.high, tentSourceName(t.source).c_str(), t.samples,
                      apexOpacities(r.initial)[m], apexOpacities(r.optimised.tf)[m],
                      o.optimise ? percent(r.optimised.initialShares[m]).c_str() : "-",
                      o.optimise ? percent(r.optimised.shares[m]).c_str() : "-", percent(r.optimised.targets[m]).c_str());
        std::cout << line;
    }
    if (o.optimise)
        std::cout << "residual " << r.optimised.initialResidual << " -> " << r.optimised.residual << " after "
                  << r.optimised.evaluations << " visibility passes (" << r.optimised.stopReason << ")\n";
    std::cout << "TF written to " << o.out.string() << "\n";
}

void runRenderCommand(const RenderCommandOptions& o) {
    requireNewOutput(o.out, o.force);
    const TransferFunction tf =
        importTransferFunction(o.tf, o.tfFormat ? std::optional<TfFormat>(parseTfFormat(*o.tfFormat)) : std::nullopt);
    const CtVolume ct = readCtVolume(o.volume);
    Camera camera;
    try {
        camera = makeCamera(ct.geom, o.camera);
    } catch (const Error& e) {  // name the CLI option, not the CameraSpec field
        const std::string& w = e.where();
        throw Error(e.reason(), w == "volume" ? o.volume.string() : w == "width" || w == "height" ? "--size" : "--" + w);
    }
    writePng(renderDvr(ct, toLut(tf), camera, o.render), o.out);
}

void runTfOptimise(const TfOptimiseOptions& o) {
    requireNewOutput(o.out, o.force);
    const TransferFunction tf = importTransferFunction(o.tf);
    const std::vector<double> targets = parseTargets(o.targets, tf, "--target");
    const CtVolume ct = readCtVolume(o.volume);
    const Camera view = makeCamera(ct.geom, o.view);
    const OptimiseResult r = optimiseVisibility(tf, targets, visibilitySharesFor(ct, tf, view, {}));
    writeTransferFunctionJson(r.tf, o.out, o.force);
    for (std::size_t m = 0; m < tf.components.size(); ++m)
        std::cout << "  " << tf.components[m].name << ": opacity " << apexOpacities(tf)[m] << " -> " << apexOpacities(r.tf)[m]
                  << ", visibility " << percent(r.initialShares[m]) << " -> " << percent(r.shares[m]) << " (target "
                  << percent(r.targets[m]) << ")\n";
    std::cout << "residual " << r.initialResidual << " -> " << r.residual << " after " << r.evaluations
              << " visibility passes (" << r.stopReason << ")\nTF written to " << o.out.string() << "\n";
}

void runTfExport(const TfExportOptions& o) {
    const TransferFunction tf = importTransferFunction(o.tf);
    exportTransferFunction(tf, o.out, o.format.empty() ? tfFormatForPath(o.out) : parseTfFormat(o.format), o.force);
}

}  // namespace cbr
