// How readable the designed TFs are, the paper's tents against cbrtf's (issue 13, item 5),
// for the same user-style lines (retrieval/line_evaluation.h: through one SOI and another)
// on labelled volumes, each TF optimised to uniform targets in the default view:
//   own colour: the share of an SOI's labelled voxels whose intensity its component draws
//               (owns, with opacity > 0): its own voxels in its own colour;
//   purity:     of all voxels its component draws, the share labelled as that SOI;
//   missed:     targets the optimiser reports as not reached (within 0.01).
// Writes DIR/README.md and, for each volume's first line, DIR/<volume>_<style>.png and the
// whole design as DIR/<volume>_<style>.json (design_json.h, as `query --report` writes it).
//   tf_readability KB OUT_DIR LINES_PER_VOLUME DATA...
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "core/error.h"
#include "design/design_json.h"
#include "design/query_context.h"
#include "design/tf_design.h"
#include "design/tf_legend.h"
#include "design/view.h"
#include "render/raycaster.h"
#include "retrieval/line_evaluation.h"
#include "volume/dataset.h"
#include "volume/structures.h"

using namespace cbr;
namespace fs = std::filesystem;

namespace {

struct Tally {
    double ownColour = 0, purity = 0;
    std::size_t tfs = 0;  // TFs that had this SOI and voxels of it
};

struct StyleTally {
    std::map<std::string, Tally> perSoi;
    std::size_t designs = 0, failed = 0, targets = 0, missed = 0;
    std::map<std::string, std::size_t> reasons;  // first words of each miss's reason
};

// Per component of `tf` (by SOI name), its own-colour share and purity over the labelled volume.
void score(const TransferFunction& tf, const LabelledVolume& v, const SoiVocabulary& vocab, StyleTally& tally) {
    const TransferLut lut = toLut(tf);
    const std::size_t n = tf.components.size();
    std::vector<int> labelOf(n, -1);
    for (std::size_t m = 0; m < n; ++m)
        if (const auto l = vocab.find(tf.components[m].name)) labelOf[m] = *l;
    std::vector<std::uint64_t> labelled(n, 0), ownDrawn(n, 0), drawn(n, 0);
    for (std::size_t i = 0; i < v.ct.voxels.size(); ++i) {
        const std::size_t bin = lut.bin(v.ct.voxels[i]);
        const int owner = lut.rgba[bin][3] > 0 ? lut.component[bin] : -1;
        const int label = v.labels.voxels[i];
        if (owner >= 0) ++drawn[std::size_t(owner)];
        for (std::size_t m = 0; m < n; ++m)
            if (labelOf[m] == label) {
                ++labelled[m];
                if (owner == int(m)) ++ownDrawn[m];
            }
    }
    for (std::size_t m = 0; m < n; ++m) {
        if (labelled[m] == 0) continue;
        Tally& t = tally.perSoi[tf.components[m].name];
        t.ownColour += double(ownDrawn[m]) / double(labelled[m]);
        t.purity += drawn[m] ? double(ownDrawn[m]) / double(drawn[m]) : 0;
        ++t.tfs;
    }
}

std::string reasonKind(const std::string& reason) {
    for (const char* k : {"inside", "drawn as", "no voxel", "at most", "fills", "compete", "evaluation"})
        if (reason.find(k) != std::string::npos) return k;
    return reason;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 5) {
        std::fprintf(stderr, "usage: tf_readability KB OUT_DIR LINES_PER_VOLUME DATA...\n");
        return 2;
    }
    try {
        const fs::path kbPath = argv[1], out = argv[2];
        const int lines = std::stoi(argv[3]);
        fs::create_directories(out);
        QueryContext context = openQueryContext(kbPath, {});
        const SoiVocabulary& vocab = context.kb.vocab();
        const std::vector<TentStyle> styles{TentStyle::paper, TentStyle::readable};
        std::map<std::string, std::map<TentStyle, StyleTally>> byData;  // data folder -> style -> tally
        std::string pictures;
        for (int a = 4; a < argc; ++a) {
            const fs::path data = argv[a];
            for (const CaseSpec& spec : discoverCases(data)) {
                const LabelledVolume v = loadCase(spec, vocab, StructureTable::defaults());
                const std::vector<UserLine> drawn = userLines(v.labels, vocab, lines, 1);
                std::fprintf(stderr, "tf_readability: %s, %zu lines\n", v.name.c_str(), drawn.size());
                pictures += "| " + v.name;
                for (std::size_t l = 0; l < drawn.size(); ++l)
                    for (const TentStyle style : styles) {
                        StyleTally& tally = byData[data.filename().string()][style];
                        ++tally.designs;
                        TfDesignOptions o;
                        o.style = style;
                        TfDesign d;
                        try {
                            d = designTransferFunction(context, v.ct, drawn[l].fromMm, drawn[l].toMm, o);
                        } catch (const Error&) {
                            ++tally.failed;  // a line retrieval finds no SOI on
                            continue;
                        }
                        score(d.optimised.tf, v, vocab, tally);
                        tally.targets += d.optimised.outcomes.size();
                        for (const TargetOutcome& t : d.optimised.outcomes)
                            if (!t.met) ++tally.missed, ++tally.reasons[reasonKind(t.reason)];
                        if (l == 0) {
                            RgbImage im = renderDvr(v.ct, toLut(d.optimised.tf), bodyCamera(v.ct, {}, true), {});
                            drawTfLegend(im, d.optimised.tf);
                            const std::string file = v.name + "_" + tentStyleName(style) + ".png";
                            writePng(im, out / file);
                            std::ofstream(out / (v.name + "_" + tentStyleName(style) + ".json")) << designJson(context, d).dump(1);
                            pictures += " | ![" + tentStyleName(style) + "](" + file + ")";
                        }
                    }
                pictures += " |\n";
            }
        }
        std::ofstream md(out / "README.md");
        md << "# TF readability: the paper's tents against cbrtf's\n\n"
              "Written by `bench/tf_readability.sh` (`bench/tf_readability.cpp`). For each labelled volume, "
           << lines
           << " user-style lines (through one SOI and another, seed 1); for each line the TF is designed "
              "(fused retrieval, tents, optimisation to uniform targets in the default view, 256 x 256) in both "
              "styles. *Own colour*: share of an SOI's labelled voxels drawn in its colour (its component owns "
              "their intensity, with opacity > 0), averaged over the TFs holding that SOI. *Purity*: of the voxels "
              "its component draws, the share labelled as that SOI. *paper*: the query's percentiles, black feet, "
              "the union by the largest opacity. *readable*: tents widened towards the KB where samples are few or "
              "narrow, coloured feet, overlaps resolved by intensity.\n\n";
        for (const auto& [data, perStyle] : byData) {
            md << "## " << data << "\n\n| SOI | TFs | own colour, paper | own colour, readable | purity, paper | purity, readable |\n|---|---|---|---|---|---|\n";
            std::map<std::string, int> names;
            for (const auto& [style, t] : perStyle)
                for (const auto& [name, s] : t.perSoi) names[name] = 1;
            double sums[4] = {0, 0, 0, 0};
            int counted = 0;
            for (const auto& [name, unused] : names) {
                const auto get = [&](TentStyle st) {
                    const auto it = perStyle.find(st);
                    if (it == perStyle.end()) return Tally{};
                    const auto s = it->second.perSoi.find(name);
                    return s == it->second.perSoi.end() ? Tally{} : s->second;
                };
                const Tally p = get(TentStyle::paper), r = get(TentStyle::readable);
                const auto mean = [](double v, std::size_t n) { return n ? v / double(n) : 0.0; };
                char row[256];
                std::snprintf(row, sizeof row, "| %s | %zu / %zu | %.3f | %.3f | %.3f | %.3f |\n", name.c_str(), p.tfs, r.tfs,
                              mean(p.ownColour, p.tfs), mean(r.ownColour, r.tfs), mean(p.purity, p.tfs), mean(r.purity, r.tfs));
                md << row;
                sums[0] += mean(p.ownColour, p.tfs), sums[1] += mean(r.ownColour, r.tfs);
                sums[2] += mean(p.purity, p.tfs), sums[3] += mean(r.purity, r.tfs);
                ++counted;
            }
            if (counted) {
                char row[256];
                std::snprintf(row, sizeof row, "| **mean over SOIs** | | **%.3f** | **%.3f** | **%.3f** | **%.3f** |\n",
                              sums[0] / counted, sums[1] / counted, sums[2] / counted, sums[3] / counted);
                md << row;
            }
            md << "\n| style | designs | failed | targets | not reached | reasons |\n|---|---|---|---|---|---|\n";
            for (const auto& [style, t] : perStyle) {
                std::string reasons;
                for (const auto& [k, c] : t.reasons) reasons += (reasons.empty() ? "" : ", ") + k + " " + std::to_string(c);
                md << "| " << tentStyleName(style) << " | " << t.designs << " | " << t.failed << " | " << t.targets << " | "
                   << t.missed << " | " << reasons << " |\n";
            }
            md << "\n";
        }
        md << "## Renderings (each volume's first line, optimised, default view, shaded)\n\n| volume | paper | readable |\n|---|---|---|\n"
           << pictures;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "tf_readability: %s\n", e.what());
        return 1;
    }
}
