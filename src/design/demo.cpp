// The demo pipeline. The query line is chosen on the unseen phantom's own labels (the row
// of an axial slice crossing the most SOIs), so the demo shows a line a user would draw;
// retrieval never sees those labels, they only score the answer.
#include "design/demo.h"

#include <cstdio>
#include <fstream>
#include <iostream>
#include <set>

#include "core/error.h"
#include "core/paths.h"
#include "core/progress.h"
#include "design/design_json.h"
#include "design/kb_features.h"
#include "design/phantom_population.h"
#include "design/tf_design.h"
#include "design/tf_legend.h"
#include "design/view.h"
#include "kb/kb_build.h"
#include "kb/kb_info.h"
#include "rays/profile_sampling.h"
#include "render/mpr.h"
#include "render/quarter_view.h"
#include "render/raycaster.h"
#include "retrieval/query_trust.h"
#include "tf/tf_json.h"
#include "volume/dataset.h"

namespace fs = std::filesystem;

namespace cbr {
namespace {

struct DemoLine {
    int k = 0, j = 0;
    Vec3 from, to;
};

// The axial row crossing the most SOIs (runs of 3 voxels or more).
DemoLine pickLine(const LabelledVolume& v) {
    const SoiVocabulary vocab = SoiVocabulary::defaults();
    const Geometry& g = v.labels.geom;
    DemoLine best;
    std::size_t bestCount = 0;
    for (int k = 0; k < g.dims[2]; k += 2)
        for (int j = 0; j < g.dims[1]; j += 3) {
            std::vector<std::uint8_t> row(g.dims[0]);
            for (int i = 0; i < g.dims[0]; ++i) row[i] = v.labels.at(i, j, k);
            const std::size_t n = soisAlong(row, vocab, 3).size();
            if (n > bestCount) bestCount = n, best.k = k, best.j = j;
        }
    best.from = g.indexToPhysical({0, double(best.j), double(best.k)});
    best.to = g.indexToPhysical({double(g.dims[0] - 1), double(best.j), double(best.k)});
    return best;
}

std::string names(const std::vector<std::uint8_t>& sois, const SoiVocabulary& vocab) {
    std::string out;
    for (auto s : sois) out += (out.empty() ? "" : ", ") + vocab.names.at(s);
    return out.empty() ? "none" : out;
}

// The axial slice with the query line drawn twice: true labels above, transferred below.
void writeQueryPicture(const LabelledVolume& v, const DemoLine& line, const QueryResult& r,
                       const std::vector<std::uint8_t>& truth, const fs::path& path) {
    constexpr double kMm = 1.0;
    RgbImage img = mprSlice(v.ct, nullptr, 2, line.k, {40, 400}, kMm);
    const Vec3 dir = normalized(r.ray.profile.exitMm - r.ray.profile.entryMm);
    for (std::size_t s = 0; s < r.sampleLabels.size(); ++s) {
        const Vec3 p = r.ray.profile.entryMm + (double(s) * r.ray.profile.stepMm) * dir;
        const auto [x, y] = mprPixel(v.ct.geom, 2, kMm, p);
        for (int band = 0; band < 2; ++band) {
            const std::uint8_t l = band == 0 ? truth[s] : r.sampleLabels[s];
            const std::array<std::uint8_t, 3> c = l >= 2 ? soiColour(l) : std::array<std::uint8_t, 3>{90, 90, 90};
            for (int t = 0; t < 3; ++t) {
                const int px = int(std::lround(x)), py = int(std::lround(y)) + (band == 0 ? -4 + t : 2 + t);
                if (px >= 0 && py >= 0 && px < img.width && py < img.height) std::copy(c.begin(), c.end(), img.pixel(px, py));
            }
        }
    }
    writePng(img, path);
}

// The optimiser's verdict on every target, in one sentence.
std::string targetsSentence(const OptimiseResult& r) {
    if (r.missed() == 0) return "Every target was reached within 1 percentage point.";
    std::string s = std::to_string(r.missed()) + " of " + std::to_string(r.outcomes.size()) + " targets were not reached:";
    for (const TargetOutcome& t : r.outcomes)
        if (!t.met) s.append(" ").append(t.text()).append(";");
    s.back() = '.';
    return s;
}

}  // namespace

void runDemo(const DemoOptions& o) {
    StagedFolder folder(o.out, o.force);
    const fs::path phantoms = folder.path() / "phantoms";
    std::fprintf(stderr, "demo: generating %d phantom patients (seed %llu)\n", o.count, (unsigned long long)o.seed);
    writePhantomPopulation(phantoms, {o.count, o.seed, PhantomLayout::Nifti, false, true, {}});
    const fs::path kbPath = folder.path() / "kb.sqlite";
    std::fprintf(stderr, "demo: building the knowledge database\n");
    buildKb({phantoms}, kbPath, {});
    std::string featureNote;
    std::unique_ptr<FeatureExtractor> extractor;
    try {
        extractor = makeExtractor(defaultExtractorSpec());
    } catch (const Error& e) {
        featureNote = "The default CNN was not found (" + std::string(e.what()) + "), so the demo uses the model-free builtin-v1.";
        warn(featureNote);
        extractor = makeExtractor(builtinExtractorSpec());
    }
    {
        KbStore kb = KbStore::open(kbPath, true);
        computeKbFeatures(kb, *extractor, 16, true);
        computeKbBandFeatures(kb, true);
    }
    const std::uint64_t querySeed = o.seed + 1000;
    std::fprintf(stderr, "demo: querying an unseen phantom (seed %llu)\n", (unsigned long long)querySeed);
    writePhantomPopulation(folder.path() / "query", {1, querySeed, PhantomLayout::Nifti, false, false, {}});
    const LabelledVolume q = loadCase(discoverCases(folder.path() / "query").at(0), SoiVocabulary::defaults(),
                                      StructureTable::defaults());
    const DemoLine line = pickLine(q);
    QueryContext context = openQueryContext(kbPath, {true, extractor->info().id, {}, 0});
    const KbStore& kb = context.kb;
    std::fprintf(stderr, "demo: retrieval, tents and visibility optimisation\n");
    const TfDesign design = designTransferFunction(context, q.ct, line.from, line.to, TfDesignOptions{});
    const QueryResult& r = design.query;
    writeTransferFunctionJson(design.initial, folder.path() / "tf_initial.json", false);
    writeTransferFunctionJson(design.optimised.tf, folder.path() / "tf_optimised.json", false);
    writeTextFileAtomically(folder.path() / "design.json", designJson(context, design).dump(2) + "\n", false);
    std::fprintf(stderr, "demo: rendering the quarter views\n");
    const Camera camera = bodyCamera(q.ct, CameraSpec{}, true);
    const QueryLine drawn{r.ray.profile.entryMm, r.ray.profile.exitMm, r.ray.profile.stepMm, r.sampleLabels};
    for (const auto& [tf, name] : {std::pair{&design.initial, "quarter_initial.png"}, {&design.optimised.tf, "quarter_optimised.png"}}) {
        RenderOptions still;
        still.smoothNormals = true;  // a one-off frame: see runRender
        RgbImage dvr = renderDvr(q.ct, toLut(*tf), camera, still);
        drawTfLegend(dvr, *tf);
        writePng(quarterView(q.ct, drawn, dvr, {40, 400}, 384), folder.path() / name);
    }
    // The truth along the very samples the query used.
    RayProfile truthRay = sampleSegment(q.ct, &q.labels, r.ray.profile.entryMm, r.ray.profile.exitMm, r.ray.profile.stepMm);
    const auto truthSois = soisAlong(truthRay.labels, kb.vocab(), kb.params().minRun);
    writeQueryPicture(q, line, r, truthRay.labels, folder.path() / "query.png");

    const KbSummary s = kb.summary();
    std::ofstream md(folder.path() / "README.md");
    md << "# cbrtf demo\n\n"
       << "Phantom population (the KB's patients): `phantoms/` (see `phantoms/population.md`).\n\n"
       << "Knowledge database `kb.sqlite`:\n\n```\n" << formatKbInfo(s) << "```\n\n"
       << "## A query on an unseen patient\n\n"
       << "`query/phantom_000` (phantom seed " << querySeed << "), a line across axial slice " << line.k
       << " (row " << line.j << "), drawn from " << r.ray.profile.entryMm.x << " to " << r.ray.profile.exitMm.x
       << " mm in x after trimming the air; fused retrieval (the paper's two-stage method plus ray-band features, "
          "fused re-ranking and a location prior) with " << extractor->info().id << ".\n\n";
    if (!featureNote.empty()) md << featureNote << "\n\n";
    md << "- SOIs along the line (from the patient's own labels, which retrieval never sees): " << names(truthSois, kb.vocab())
       << "\n- SOIs retrieved, with their confidence (the share of the 10 best matches holding each): "
       << soisWithConfidence(r, kb.vocab()) << "\n- far from the knowledge base: "
       << (r.familiarity.far ? r.familiarity.message : "no") << " (best image distance " << r.familiarity.distance << ", "
       << r.familiarity.ratio << "x the KB's own median nearest distance)\n"
       << "- time: image features " << r.featureMs << " ms, retrieval " << r.retrieveMs << " ms\n\n"
       << "![query](query.png)\n\nThe line drawn twice on the slice: true labels above, labels transferred along the DTW "
          "warping paths of the 5 best matches, by majority, below (grey: other).\n\n"
       << "| rank | KB patient | ray | image distance | profile distance | SOIs of the ray |\n|---|---|---|---|---|---|\n";
    for (std::size_t i = 0; i < r.matches.size(); ++i) {
        const KbRay& k = context.retriever->kb().rays[r.matches[i].ray];
        md << "| " << i + 1 << " | " << context.volumeName(k.volumeId) << " | " << k.id << " | " << r.matches[i].imageDistance << " | "
           << r.matches[i].profileDistance << " | " << names(k.ray.sois, kb.vocab()) << " |\n";
    }
    const OptimiseResult& opt = design.optimised;
    md << "\n## The transfer function\n\n"
       << "One tent per retrieved SOI from the query's own samples as labelled by label transfer (2nd/98th percentile "
          "feet, mean apex; KB statistics where the query has fewer than 5 samples), apex opacity 0.3, then the apex "
          "opacities tuned by Nelder-Mead (NLopt) so each SOI gets an equal share of the visibility in the anterior view ("
       << kOptimisedView.width << " x " << kOptimisedView.height
       << ", framed on the body). Everything of the design, as the web API gives it: `design.json`.\n\n"
       << "| SOI | tent (HU) | from | apex opacity before -> after | visibility before -> after | target |\n"
          "|---|---|---|---|---|---|\n";
    for (std::size_t m = 0; m < design.tents.size(); ++m) {
        const Tent& t = design.tents[m];
        char row[256];
        std::snprintf(row, sizeof row, "| %s | %.0f / %.0f / %.0f | %s | %.3f -> %.3f | %.3f -> %.3f | %.3f |\n", t.name.c_str(),
                      t.low, t.mean, t.high, tentSourceName(t.source).c_str(), apexOpacities(design.initial)[m],
                      apexOpacities(opt.tf)[m], opt.initialShares[m], opt.shares[m], opt.targets[m]);
        md << row;
    }
    md << "\nResidual sum of squares " << opt.initialResidual << " -> " << opt.residual << " after " << opt.evaluations
       << " visibility passes (" << opt.stopReason << "). " << targetsSentence(opt) << " TFs: `tf_initial.json`, `tf_optimised.json` (render them with "
          "`cbrtf render`, export with `cbrtf tf export`).\n\n"
       << "Before optimisation (axial, coronal / sagittal, DVR; the line coloured by its transferred labels):\n\n"
          "![initial](quarter_initial.png)\n\nAfter:\n\n![optimised](quarter_optimised.png)\n";
    md.close();
    folder.commit();
    std::cout << formatKbInfo(s) << "query: true SOIs " << names(truthSois, kb.vocab()) << "; retrieved "
              << names(r.sois, kb.vocab()) << "\ndemo written to " << o.out.string() << "\n";
}

}  // namespace cbr
