// `cbrtf retrieve` (the KB rays most similar to a drawn line) and `cbrtf query` (a line ->
// SOIs, labels, initial and optimised TF): arguments in, design/ called, results out.
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "app/cli_args.h"
#include "app/commands.h"
#include "core/error.h"
#include "core/paths.h"
#include "core/progress.h"
#include "design/design_json.h"
#include "design/tf_design.h"
#include "retrieval/query_trust.h"
#include "tf/tf_json.h"
#include "volume/volume_io.h"

namespace fs = std::filesystem;

namespace cbr {
namespace {

// What both commands take: the KB, the volume and the line.
struct LineOptions {
    fs::path kb, volume;
    std::string from, to, method = "fused", extractor;
    bool extend = false, exactImages = false;
};

void addLineOptions(CLI::App* cmd, LineOptions& o, const std::string& methodHelp) {
    cmd->add_option("--kb", o.kb, "KB file")->required();
    cmd->add_option("--volume", o.volume, "the CT (any readable format or a DICOM folder)")->required();
    cmd->add_option("--from", o.from, "first point x,y,z (mm, LPS)")->required();
    cmd->add_option("--to", o.to, "second point x,y,z (mm, LPS)")->required();
    cmd->add_option("--method", o.method, methodHelp)->capture_default_str();
    cmd->add_option("--extractor", o.extractor, "the KB's extractor id (default: its first)");
    cmd->add_flag("--extend", o.extend, "use the whole line through the volume, not just the segment");
    cmd->add_flag("--exact-images", o.exactImages, "scan every ray in the image stage, ignoring the KB's image index");
}

QueryContext openContext(const LineOptions& o, RetrievalMethod method) {
    return openQueryContext(o.kb, {usesImages(method), o.extractor, {}, 0, o.exactImages});
}

std::string formatVec(Vec3 v) {
    char b[96];
    std::snprintf(b, sizeof b, "(%.1f, %.1f, %.1f)", v.x, v.y, v.z);
    return b;
}

// " liver 0-12.5 mm; spleen 13-40 mm;": runs of equal labels, in mm from the entry point.
std::string labelRuns(const QueryResult& r, const SoiVocabulary& vocab) {
    std::ostringstream out;
    const double step = r.ray.profile.stepMm;
    for (std::size_t i = 0; i < r.sampleLabels.size();) {
        std::size_t j = i;
        while (j < r.sampleLabels.size() && r.sampleLabels[j] == r.sampleLabels[i]) ++j;
        out << " " << vocab.names.at(r.sampleLabels[i]) << " " << i * step << "-" << (j - 1) * step << " mm;";
        i = j;
    }
    return out.str();
}

struct RetrieveOptions : LineOptions {
    std::size_t topN = 40, keep = 5, votes = 1;
    bool json = false;
};

void runRetrieve(const RetrieveOptions& o) {
    const RetrievalMethod method = parseMethod(o.method);
    const Vec3 from = parsePoint(o.from, "--from"), to = parsePoint(o.to, "--to");
    const QueryContext c = openContext(o, method);
    const CtVolume ct = readCtVolume(o.volume);
    QueryOptions qo;
    qo.extendToVolume = o.extend;
    QueryResult r;
    try {
        r = runQuery(*c.retriever, c.extractor.get(), ct, from, to, {method, o.topN, o.keep, false, {}}, o.votes, qo);
    } catch (const Error& e) {
        throw forCli(e.where().empty() ? Error(e.reason(), "from/to") : e, o.volume.string());
    }
    const RetrievalKb& rk = c.retriever->kb();
    if (o.json) {
        nlohmann::json out = queryJson(c, r);
        out["method"] = methodName(method);
        out["extractor"] = c.extractorId();
        std::cout << out.dump(2) << "\n";
        return;
    }
    std::cout << "SOIs: " << soisWithConfidence(r, rk.vocab) << "\n";
    if (r.familiarity.far) warn(r.familiarity.message);
    std::cout << "query: " << r.ray.profile.intensity.size() << " samples every " << r.ray.profile.stepMm << " mm along axis "
              << "xyz"[r.ray.primaryAxis] << ", " << formatVec(r.ray.profile.entryMm) << " to " << formatVec(r.ray.profile.exitMm)
              << " mm\n";
    std::cout << "matches (" << methodName(method) << (c.extractorInfo ? ", " + c.extractorId() : "") << "):\n";
    for (std::size_t i = 0; i < r.matches.size(); ++i) {
        const Match& m = r.matches[i];
        const KbRay& k = rk.rays[m.ray];
        std::string sois;
        for (auto s : k.ray.sois) sois += (sois.empty() ? "" : ",") + rk.vocab.names[s];
        char line[256];
        std::snprintf(line, sizeof line, "  %zu. %s ray %lld (axis %c)  image %s  profile %s  [%s]\n", i + 1,
                      c.volumeName(k.volumeId).c_str(), (long long)k.id, "xyz"[k.ray.axis],
                      m.imageDistance < 0 ? "-" : std::to_string(m.imageDistance).c_str(),
                      m.profileDistance < 0 ? "-" : std::to_string(m.profileDistance).c_str(), sois.c_str());
        std::cout << line;
    }
    std::cout << "labels along the query:" << labelRuns(r, rk.vocab) << "\ntime: features " << r.featureMs
              << " ms, retrieval " << r.retrieveMs << " ms\n";
}

struct QueryCommandOptions : LineOptions {
    fs::path out, report;
    std::string targets, style = "readable";
    bool noOptimise = false, force = false, gradient = false;
};

void runQueryCommand(const QueryCommandOptions& o) {
    TfDesignOptions d;
    d.retrieval.method = parseMethod(o.method);
    d.targets = o.targets;
    d.optimise = !o.noOptimise;
    d.style = parseTentStyle(o.style);
    d.gradient = o.gradient;
    if (d.gradient && d.style == TentStyle::paper) throw Error("--tf-2d needs --style readable", "--tf-2d");
    d.ray.extendToVolume = o.extend;
    const Vec3 from = parsePoint(o.from, "--from"), to = parsePoint(o.to, "--to");
    requireNewOutput(o.out, o.force);
    if (!o.report.empty()) requireNewOutput(o.report, o.force);
    QueryContext c = openContext(o, d.retrieval.method);
    const CtVolume ct = readCtVolume(o.volume);
    TfDesign r;
    try {
        r = designTransferFunction(c, ct, from, to, d);
    } catch (const Error& e) {
        throw forCli(e, o.volume.string());
    }
    writeTransferFunctionJson(r.optimised.tf, o.out, o.force);
    if (!o.report.empty()) writeTextFileAtomically(o.report, designJson(c, r).dump(2) + "\n", o.force);

    const SoiVocabulary& vocab = c.kb.vocab();
    std::cout << "SOIs: " << soisWithConfidence(r.query, vocab) << "\n";
    if (r.query.familiarity.far) warn(r.query.familiarity.message);
    std::cout << "labels along the query:" << labelRuns(r.query, vocab) << "\n";
    for (std::size_t m = 0; m < r.tents.size(); ++m) {
        const Tent& t = r.tents[m];
        char line[256];
        std::snprintf(line, sizeof line,
                      "  %-8s tent %7.1f / %7.1f / %7.1f HU (%s, %zu samples)  opacity %.3f -> %.3f  visibility %s -> %s "
                      "(target %s)\n",
                      t.name.c_str(), t.low, t.mean, t.high, tentSourceName(t.source).c_str(), t.samples,
                      apexOpacities(r.initial)[m], apexOpacities(r.optimised.tf)[m],
                      d.optimise ? percent(r.optimised.initialShares[m]).c_str() : "-",
                      d.optimise ? percent(r.optimised.shares[m]).c_str() : "-", percent(r.optimised.targets[m]).c_str());
        std::cout << line;
    }
    if (d.optimise) {
        std::cout << "residual " << r.optimised.initialResidual << " -> " << r.optimised.residual << " after "
                  << r.optimised.evaluations << " visibility passes (" << r.optimised.stopReason << ")\n";
        printTargetOutcomes(std::cout, r.optimised);
    }
    std::cout << "TF written to " << o.out.string() << "\n";
}

}  // namespace

void addQueryCommands(CLI::App& app) {
    auto rt = std::make_shared<RetrieveOptions>();
    auto* retrieve = app.add_subcommand("retrieve", "retrieve the KB rays most similar to a line drawn through a volume");
    addLineOptions(retrieve, *rt, "ed, dtw, cnn, two-stage (the paper's) or fused (ours)");
    retrieve->add_option("--top-n", rt->topN, "image-stage candidates for two-stage and fused")->capture_default_str()->check(CLI::Range(1, 100000));
    retrieve->add_option("--keep", rt->keep, "matches to print")->capture_default_str()->check(CLI::Range(1, 1000));
    retrieve->add_option("--votes", rt->votes, "SOIs by majority over the best k matches")->capture_default_str()->check(CLI::Range(1, 1000));
    retrieve->add_flag("--json", rt->json, "print JSON");
    retrieve->callback([rt] { runRetrieve(*rt); });

    auto qc = std::make_shared<QueryCommandOptions>();
    auto* query = app.add_subcommand("query", "design a transfer function from a line drawn through a volume");
    addLineOptions(query, *qc, "retrieval method");
    query->add_option("--target", qc->targets, "visibility targets, e.g. bone=0.7,lung=0.3 (default: uniform)");
    query->add_option("--out", qc->out, "TF JSON to write (the optimised TF)")->required();
    query->add_option("--report", qc->report, "also write a JSON report: SOIs, labels, matches, tents, initial and optimised TF");
    query->add_flag("--no-optimise", qc->noOptimise, "keep the initial apex opacities (0.3)");
    query->add_option("--style", qc->style,
                      "readable (tents widened where samples are few, coloured feet, overlaps resolved by intensity) or "
                      "paper (the paper's tents)")
        ->capture_default_str();
    query->add_flag("--tf-2d", qc->gradient,
                    "a 2D TF: overlapping tents resolved by intensity and gradient magnitude, from the gradients at "
                    "each SOI's samples on the line");
    query->add_flag("--force", qc->force, "replace existing outputs");
    query->callback([qc] { runQueryCommand(*qc); });
}

}  // namespace cbr
