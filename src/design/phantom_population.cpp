// Phantom population output in the two layouts, and the population summary.
#include "design/phantom_population.h"

#include <cstdio>
#include <fstream>
#include <map>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/parallel.h"
#include "core/paths.h"
#include "core/progress.h"
#include "render/mpr.h"
#include "volume/dataset.h"
#include "volume/intensity_stats.h"
#include "volume/ircadb.h"
#include "volume/soi.h"
#include "volume/structures.h"
#include "volume/volume_io.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace cbr {
namespace {

// The mask folder for a structure: its own name when the structure table maps that name
// to the structure's label, else the label's name (so reading back gives the same label).
std::string maskFolder(const PhantomStructure& s, const SoiVocabulary& vocab, const StructureTable& table) {
    const std::string labelName = vocab.names.at(s.soiLabel);
    return table.lookup(s.name) == labelName ? s.name : labelName;
}

struct PopulationStats {
    std::map<std::uint8_t, std::vector<LabelIntensityStats>> perLabel;  // one entry per patient holding it
    std::vector<std::pair<std::string, std::string>> descriptions;  // (id, description)
    // Voxels pooled over the patients of each phase, per label; and patients per phase.
    std::map<ContrastPhase, std::vector<HuHistogram>> pooled;
    std::map<ContrastPhase, int> patients;
};

// A labelled real scan, reduced to its per-label histograms and its phase.
struct RealScan {
    std::string name;
    ContrastPhase phase = ContrastPhase::PortalVenous;
    double arteryMedian = 0;
    std::vector<HuHistogram> perLabel;
};

// Labels with fewer voxels than this are left out of the per-phase tables.
constexpr std::uint64_t kMinVoxels = 500;

std::vector<RealScan> readRealScans(const fs::path& input) {
    std::vector<RealScan> out;
    const SoiVocabulary vocab = SoiVocabulary::defaults();
    const std::uint8_t artery = *vocab.find("artery");
    for (const CaseSpec& spec : discoverCases(input)) {
        const LabelledVolume v = loadCase(spec, vocab, StructureTable::defaults());
        RealScan r{v.name, ContrastPhase::PortalVenous, 0, huHistogramsByLabel(v.ct, v.labels)};
        r.perLabel.resize(vocab.size());
        if (r.perLabel[artery].total < kMinVoxels)
            throw Error("a calibration scan needs labelled arteries to tell its contrast phase", v.source);
        r.arteryMedian = r.perLabel[artery].percentile(0.5);
        r.phase = phaseFromArteryHu(r.arteryMedian);
        out.push_back(std::move(r));
    }
    return out;
}

std::string percentiles(const HuHistogram& h) {
    char b[64];
    std::snprintf(b, sizeof b, "%.0f / %.0f / %.0f", h.percentile(0.05), h.percentile(0.5), h.percentile(0.95));
    return b;
}

void writePhaseTables(std::ostream& md, const PopulationStats& pop, const std::vector<RealScan>& real) {
    const SoiVocabulary vocab = SoiVocabulary::defaults();
    md << "## By contrast phase\n\nHU 5th / 50th / 95th percentile of all voxels of each SOI, pooled over the patients "
          "of each phase (patients in brackets).\n\n| SOI |";
    for (ContrastPhase ph : kContrastPhases) {
        const auto n = pop.patients.find(ph);
        md << " " << contrastPhaseName(ph) << " (" << (n == pop.patients.end() ? 0 : n->second) << ") |";
    }
    md << "\n|---|---|---|---|---|\n";
    for (std::size_t l = 0; l < vocab.size(); ++l) {
        if (!vocab.isSoi(std::uint8_t(l))) continue;
        md << "| " << vocab.names[l] << " |";
        for (ContrastPhase ph : kContrastPhases) {
            const auto it = pop.pooled.find(ph);
            const bool has = it != pop.pooled.end() && it->second[l].total >= kMinVoxels;
            md << " " << (has ? percentiles(it->second[l]) : "-") << " |";
        }
        md << "\n";
    }
    if (real.empty()) return;
    md << "\n## Calibration against real CT\n\nEach real scan's phase is read off its labelled arteries (median HU); "
          "its SOIs are compared with the population's voxels of that phase. *Inside*: the scan's median lies "
          "within the population's 5th-95th percentile range.\n\n"
          "| SOI | real scan | phase (artery median) | real p5 / p50 / p95 | population p5 / p50 / p95 | inside |\n"
          "|---|---|---|---|---|---|\n";
    for (const RealScan& r : real)
        for (std::size_t l = 0; l < vocab.size(); ++l) {
            if (!vocab.isSoi(std::uint8_t(l)) || r.perLabel[l].total < kMinVoxels) continue;
            const auto it = pop.pooled.find(r.phase);
            const bool has = it != pop.pooled.end() && it->second[l].total >= kMinVoxels;
            const double median = r.perLabel[l].percentile(0.5);
            const bool inside = has && median >= it->second[l].percentile(0.05) && median <= it->second[l].percentile(0.95);
            char phase[64];
            std::snprintf(phase, sizeof phase, "%s (%.0f HU)", contrastPhaseName(r.phase), r.arteryMedian);
            md << "| " << vocab.names[l] << " | " << r.name << " | " << phase << " | " << percentiles(r.perLabel[l]) << " | "
               << (has ? percentiles(it->second[l]) : "-") << " | " << (inside ? "yes" : "**no**") << " |\n";
        }
}

void writeSummary(const fs::path& path, const PopulationStats& pop, const std::vector<RealScan>& real,
                  const PhantomPopulationOptions& o) {
    const SoiVocabulary vocab = SoiVocabulary::defaults();
    std::ofstream md(path);
    md << "# Phantom population (seed " << o.seed << ", " << o.count << " patients)\n\n"
       << "Per label: patients holding it, and over those patients the range of the per-patient\n"
       << "2nd, 50th and 98th intensity percentiles (HU).\n\n"
       << "| label | patients | p02 range | p50 range | p98 range |\n|---|---|---|---|---|\n";
    for (const auto& [label, list] : pop.perLabel) {
        double lo[3] = {1e9, 1e9, 1e9}, hi[3] = {-1e9, -1e9, -1e9};
        for (const auto& s : list) {
            const double q[3] = {s.p02, s.p50, s.p98};
            for (int i = 0; i < 3; ++i) lo[i] = std::min(lo[i], q[i]), hi[i] = std::max(hi[i], q[i]);
        }
        char row[256];
        std::snprintf(row, sizeof row, "| %s | %zu | %.0f .. %.0f | %.0f .. %.0f | %.0f .. %.0f |\n",
                      vocab.names.at(label).c_str(), list.size(), lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]);
        md << row;
    }
    md << "\n";
    writePhaseTables(md, pop, real);
    md << "\n## Patients\n\nEach preview: the central axial, coronal and sagittal slices, SOIs in colour.\n\n";
    for (const auto& [id, d] : pop.descriptions) md << "### " << id << "\n\n" << d << "\n\n![" << id << "](previews/" << id << ".png)\n\n";
    if (!md) throw Error("cannot write population summary", path.string());
}

}  // namespace

void writePhantomIrcadb(const PhantomCase& c, const fs::path& patientDir) {
    const SoiVocabulary vocab = SoiVocabulary::defaults();
    const StructureTable table = StructureTable::defaults();
    std::map<std::string, Volume<std::uint8_t>> masks;
    std::vector<Volume<std::uint8_t>*> maskOf(c.structureTable.size(), nullptr);
    for (std::size_t s = 1; s < c.structureTable.size(); ++s)
        maskOf[s] = &masks.try_emplace(maskFolder(c.structureTable[s], vocab, table), c.structures.geom).first->second;
    for (std::size_t i = 0; i < c.structures.voxels.size(); ++i)
        if (auto* m = maskOf.at(c.structures.voxels[i])) m->voxels[i] = 1;
    Volume<std::uint8_t> skin(c.structures.geom);
    for (std::size_t i = 0; i < skin.voxels.size(); ++i) skin.voxels[i] = c.structures.voxels[i] != 0;
    std::vector<NamedMask> named{{"skin", std::move(skin)}};
    for (auto& [name, mask] : masks) named.push_back({name, std::move(mask)});
    writeIrcadbPatient(patientDir, c.ct, named, {c.id, c.id, c.info.seed, "phantom CT"});
}

void writePhantomPopulation(const fs::path& out, const PhantomPopulationOptions& o) {
    if (o.count < 1 || o.count > 1000) throw Error("phantom count must be 1..1000", "count");
    StagedFolder folder(out, o.force);
    const SoiVocabulary vocab = SoiVocabulary::defaults();
    PopulationStats pop;
    json cases = json::object();
    fs::create_directories(folder.path() / "previews");
    Progress bar("phantom", std::size_t(o.count), o.progress);
    // Read first, so a bad calibration input fails before any patient is generated.
    const std::vector<RealScan> real = o.calibrateWith.empty() ? std::vector<RealScan>{} : readRealScans(o.calibrateWith);
    struct Written {
        std::string id, description;
        ContrastPhase phase;
        std::vector<LabelIntensityStats> stats;
        std::vector<HuHistogram> histograms;
        json files;
    };
    // Two patients at a time: generation is parallel inside, compression and DICOM writing are not.
    orderedParallel<Written>(
        std::size_t(o.count), 2,
        [&](std::size_t i) {
            const PhantomCase c = generatePhantom(o.seed, int(i));
            Written w{c.id, c.info.description, c.info.phase, intensityStatsByLabel(c.ct, c.labels),
                      huHistogramsByLabel(c.ct, c.labels), json()};
            writePng(mprStrip(c.ct, &c.labels, {40, 400}), folder.path() / "previews" / (c.id + ".png"));
            if (o.layout == PhantomLayout::Nifti) {
                const std::string ct = c.id + "_ct.nii.gz", labels = c.id + "_labels.nii.gz";
                writeVolume(c.ct, folder.path() / ct);
                writeVolume(c.labels, folder.path() / labels);
                w.files = {{"ct", ct}, {"soi", labels}};
            } else {
                writePhantomIrcadb(c, folder.path() / c.id);
            }
            return w;
        },
        [&](std::size_t, Written w) {
            for (const auto& s : w.stats) pop.perLabel[s.label].push_back(s);
            auto& pooled = pop.pooled[w.phase];
            pooled.resize(std::max(pooled.size(), vocab.size()));
            for (std::size_t l = 0; l < w.histograms.size() && l < pooled.size(); ++l) pooled[l].merge(w.histograms[l]);
            ++pop.patients[w.phase];
            pop.descriptions.push_back({w.id, w.description});
            if (o.layout == PhantomLayout::Nifti) cases[w.id] = {{"files", w.files}, {"description", w.description}};
            bar.step(w.id);
        });
    bar.finish();
    if (o.layout == PhantomLayout::Nifti) {
        json soi = json::object();
        for (std::size_t v = 0; v < vocab.size(); ++v) soi[std::to_string(v)] = vocab.names[v];
        const json map = {{"soi", soi}, {"source", {{"generator", "cbrtf phantom"}, {"seed", o.seed}}}, {"cases", cases}};
        std::ofstream(folder.path() / "labels.json") << map.dump(1) << "\n";
    }
    writeSummary(folder.path() / "population.md", pop, real, o);
    folder.commit();
}

}  // namespace cbr
