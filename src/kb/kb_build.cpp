// Volumes -> rays -> KB rows, with resumable, all-or-nothing builds.
#include "kb/kb_build.h"

#include <set>

#include "core/error.h"
#include "core/parallel.h"
#include "core/paths.h"
#include "core/progress.h"
#include "rays/ray_grid.h"
#include "volume/dataset.h"
#include "volume/intensity_stats.h"

namespace fs = std::filesystem;

namespace cbr {
namespace {

std::vector<CaseSpec> allCases(const std::vector<fs::path>& inputs) {
    if (inputs.empty()) throw Error("no inputs given", "INPUT");
    std::vector<CaseSpec> cases;
    std::set<std::string> names;
    for (const auto& in : inputs)
        for (auto& c : discoverCases(in)) {
            if (!names.insert(c.name).second) throw Error("two inputs hold a volume named '" + c.name + "'", in.string());
            cases.push_back(std::move(c));
        }
    return cases;
}

KbBuildReport addCases(KbStore& kb, const std::vector<CaseSpec>& cases, bool progress) {
    KbBuildReport report;
    Progress bar("kb", cases.size(), progress);
    std::vector<const CaseSpec*> todo;
    for (const CaseSpec& c : cases) {
        if (auto existing = kb.findVolume(c.name)) {
            if (existing->source != c.image.string())
                throw Error("the KB already holds a volume named '" + c.name + "' from " + existing->source, c.image.string());
            ++report.skipped;
            bar.step(c.name + " (already in the KB)");
        } else {
            todo.push_back(&c);
        }
    }
    struct Extracted {
        LabelledVolume volume;
        std::vector<LabelIntensityStats> stats;
        VolumeRays rays;
    };
    const StructureTable table = StructureTable::defaults();
    // Reading and ray extraction run two volumes at a time; SQLite writes stay on this thread.
    orderedParallel<Extracted>(
        todo.size(), 2,
        [&](std::size_t i) {
            Extracted e;
            e.volume = loadCase(*todo[i], kb.vocab(), table);
            e.stats = intensityStatsByLabel(e.volume.ct, e.volume.labels);
            e.rays = extractRays(e.volume.ct, e.volume.labels, kb.vocab(), kb.params());
            return e;
        },
        [&](std::size_t, Extracted e) {
            for (const auto& w : e.volume.warnings) warn(w);
            kb.addVolume(e.volume.name, e.volume.source, e.volume.ct.geom, e.stats, e.rays);
            ++report.added;
            bar.step(e.volume.name);
        });
    bar.finish();
    return report;
}

}  // namespace

fs::path partialPath(const fs::path& out) { return fs::path(out.string() + ".partial"); }

namespace {

// An interrupted build is resumed only when it was a build of the same vocabulary and ray
// parameters over a subset of these inputs; anything else is started afresh, so a resume
// never mixes in the volumes of another input set.
bool resumable(const KbStore& kb, const KbBuildOptions& o, const std::vector<CaseSpec>& cases) {
    if (kb.vocab() != o.vocab || kb.params().raysPerAxis != o.params.raysPerAxis || kb.params().stepMm != o.params.stepMm ||
        kb.params().minRun != o.params.minRun)
        return false;
    std::set<std::pair<std::string, std::string>> inputs;
    for (const CaseSpec& c : cases) inputs.insert({c.name, c.image.string()});
    for (const KbVolumeRecord& v : kb.volumes())
        if (!inputs.count({v.name, v.source})) return false;
    return true;
}

}  // namespace

KbBuildReport buildKb(const std::vector<fs::path>& inputs, const fs::path& out, const KbBuildOptions& options) {
    requireNewOutput(out, options.force);
    const std::vector<CaseSpec> cases = allCases(inputs);
    const fs::path partial = partialPath(out);
    std::error_code ec;
    KbBuildReport report;
    {
        std::optional<KbStore> kb;
        if (fs::exists(partial, ec)) {
            try {
                kb = KbStore::open(partial, true);
                if (!resumable(*kb, options, cases)) kb.reset();
            } catch (const Error&) {
                kb.reset();
            }
            if (kb) {
                if (options.progress)
                    std::fprintf(stderr, "resuming the interrupted build in %s\n", partial.string().c_str());
            } else {
                fs::remove(partial, ec);
            }
        }
        if (!kb) kb = KbStore::create(partial, options.vocab, options.params);
        try {
            report = addCases(*kb, cases, options.progress);
        } catch (...) {
            // Bad input ends the build cleanly: no partial KB is left (a killed build keeps it to resume).
            kb.reset();
            fs::remove(partial, ec);
            throw;
        }
    }
    commitTemporary(partial, out);
    return report;
}

KbBuildReport addToKb(const std::vector<fs::path>& inputs, const fs::path& kbPath, bool progress) {
    KbStore kb = KbStore::open(kbPath, true);
    return addCases(kb, allCases(inputs), progress);
}

}  // namespace cbr
