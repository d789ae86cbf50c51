// Phantom population output in the two layouts, and the population summary.
#include "phantom/phantom_writer.h"

#include <cstdio>
#include <fstream>
#include <map>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/parallel.h"
#include "core/paths.h"
#include "core/progress.h"
#include "render/mpr.h"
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
};

void writeSummary(const fs::path& path, const PopulationStats& pop, const PhantomPopulationOptions& o) {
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
    if (o.count < 1 || o.count > 1000) throw Error("phantom count must be 1..1000", "--count");
    StagedFolder folder(out, o.force);
    const SoiVocabulary vocab = SoiVocabulary::defaults();
    PopulationStats pop;
    json cases = json::object();
    fs::create_directories(folder.path() / "previews");
    Progress bar("phantom", std::size_t(o.count), o.progress);
    struct Written {
        std::string id, description;
        std::vector<LabelIntensityStats> stats;
        json files;
    };
    // Two patients at a time: generation is parallel inside, compression and DICOM writing are not.
    orderedParallel<Written>(
        std::size_t(o.count), 2,
        [&](std::size_t i) {
            const PhantomCase c = generatePhantom(o.seed, int(i));
            Written w{c.id, c.info.description, intensityStatsByLabel(c.ct, c.labels), json()};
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
    writeSummary(folder.path() / "population.md", pop, o);
    folder.commit();
}

}  // namespace cbr
