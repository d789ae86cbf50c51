// The demo pipeline. The query line is chosen on the unseen phantom's own labels (the row
// of an axial slice crossing the most SOIs), so the demo shows a line a user would draw;
// retrieval never sees those labels, they only score the answer.
#include "app/demo.h"

#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <set>

#include "core/error.h"
#include "core/paths.h"
#include "core/progress.h"
#include "features/kb_features.h"
#include "kb/kb_build.h"
#include "kb/kb_info.h"
#include "phantom/phantom_writer.h"
#include "rays/profile_sampling.h"
#include "render/mpr.h"
#include "retrieval/query.h"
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

}  // namespace

void runDemo(const DemoOptions& o) {
    StagedFolder folder(o.out, o.force);
    const fs::path phantoms = folder.path() / "phantoms";
    std::fprintf(stderr, "demo: generating %d phantom patients (seed %llu)\n", o.count, (unsigned long long)o.seed);
    writePhantomPopulation(phantoms, {o.count, o.seed, PhantomLayout::Nifti, false, true});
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
    }
    const std::uint64_t querySeed = o.seed + 1000;
    std::fprintf(stderr, "demo: querying an unseen phantom (seed %llu)\n", (unsigned long long)querySeed);
    writePhantomPopulation(folder.path() / "query", {1, querySeed, PhantomLayout::Nifti, false, false});
    const LabelledVolume q = loadCase(discoverCases(folder.path() / "query").at(0), SoiVocabulary::defaults(),
                                      StructureTable::defaults());
    const DemoLine line = pickLine(q);
    const KbStore kb = KbStore::open(kbPath, false);
    const Retriever retriever(loadRetrievalKb(kb, extractor->info().id), {}, 2);
    const QueryResult r = runQuery(retriever, extractor.get(), q.ct, line.from, line.to, {RetrievalMethod::twoStage, 40, 5, false});
    // The truth along the very samples the query used.
    RayProfile truthRay = sampleSegment(q.ct, &q.labels, r.ray.profile.entryMm, r.ray.profile.exitMm, r.ray.profile.stepMm);
    const auto truthSois = soisAlong(truthRay.labels, kb.vocab(), kb.params().minRun);
    writeQueryPicture(q, line, r, truthRay.labels, folder.path() / "query.png");

    std::map<std::int64_t, std::string> volumeName;
    for (const auto& v : kb.volumes()) volumeName[v.id] = v.name;
    const KbSummary s = kb.summary();
    std::ofstream md(folder.path() / "README.md");
    md << "# cbrtf demo\n\n"
       << "Phantom population (the KB's patients): `phantoms/` (see `phantoms/population.md`).\n\n"
       << "Knowledge database `kb.sqlite`:\n\n```\n" << formatKbInfo(s) << "```\n\n"
       << "## A query on an unseen patient\n\n"
       << "`query/phantom_000` (phantom seed " << querySeed << "), a line across axial slice " << line.k
       << " (row " << line.j << "), drawn from " << r.ray.profile.entryMm.x << " to " << r.ray.profile.exitMm.x
       << " mm in x after trimming the air; two-stage retrieval with " << extractor->info().id << ".\n\n";
    if (!featureNote.empty()) md << featureNote << "\n\n";
    md << "- SOIs along the line (from the patient's own labels, which retrieval never sees): " << names(truthSois, kb.vocab())
       << "\n- SOIs retrieved: " << names(r.sois, kb.vocab()) << "\n"
       << "- time: image features " << r.featureMs << " ms, retrieval " << r.retrieveMs << " ms\n\n"
       << "![query](query.png)\n\nThe line drawn twice on the slice: true labels above, labels transferred from the "
          "best match along the DTW warping path below (grey: other).\n\n"
       << "| rank | KB patient | ray | image distance | profile distance | SOIs of the ray |\n|---|---|---|---|---|---|\n";
    for (std::size_t i = 0; i < r.matches.size(); ++i) {
        const KbRay& k = retriever.kb().rays[r.matches[i].ray];
        md << "| " << i + 1 << " | " << volumeName[k.volumeId] << " | " << k.id << " | " << r.matches[i].imageDistance << " | "
           << r.matches[i].profileDistance << " | " << names(k.ray.sois, kb.vocab()) << " |\n";
    }
    md.close();
    folder.commit();
    std::cout << formatKbInfo(s) << "query: true SOIs " << names(truthSois, kb.vocab()) << "; retrieved "
              << names(r.sois, kb.vocab()) << "\ndemo written to " << o.out.string() << "\n";
}

}  // namespace cbr
