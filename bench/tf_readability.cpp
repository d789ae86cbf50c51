// How readable the designed TFs are, the paper's tents against cbrtf's 1D and 2D TFs
// (issue 13, item 5; issue 16, item 4), for the same user-style lines (retrieval/line_evaluation.h: through one SOI and another)
// on labelled volumes, each TF optimised to uniform targets in the default view:
//   own colour: the share of an SOI's labelled voxels whose intensity its component draws
//               (owns, with opacity > 0): its own voxels in its own colour;
//   purity:     of all voxels its component draws, the share labelled as that SOI;
//   missed:     targets the optimiser reports as not reached (within 0.01);
//   focused:    the initial TF optimised with one SOI at a target of 0.8 (each in turn):
//               the share it reaches, and the 1D misses for intensity overlap 2D lifts to
//               at least half the target.
// Writes DIR/README.md and, for each volume's first line, DIR/<volume>_<style>.png and the
// whole design as DIR/<volume>_<style>.json (design_json.h, as `query --report` writes it).
//   tf_readability KB OUT_DIR LINES_PER_VOLUME DATA...
#include <algorithm>
#include <array>
#include <cmath>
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
#include "render/normal_map.h"
#include "render/raycaster.h"
#include "rays/profile_sampling.h"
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

// One way of designing: the paper's tents, cbrtf's readable 1D TF, or its 2D TF.
struct Variant {
    std::string name;
    TentStyle style;
    bool gradient;
};
const std::vector<Variant> kVariants{{"paper", TentStyle::paper, false},
                                     {"readable", TentStyle::readable, false},
                                     {"2D", TentStyle::readable, true}};
const char* const kMeasures[] = {"own colour", "purity", "focused share"};
// Own colour and purity of two references beside the variants (their tallies follow the
// variants'): the readable TF from the line's true labels, and the volume's histograms.
const char* const kReferences[] = {"true labels", "volume's histograms"};

struct VariantTally {
    std::map<std::string, Tally> perSoi;
    std::size_t designs = 0, failed = 0, targets = 0, missed = 0;
    std::map<std::string, std::size_t> reasons;  // first words of each miss's reason
    // Focused targets (one SOI at 0.8, the rest sharing 0.2): per SOI, the sum of the
    // focused SOI's reached share, and how many such runs.
    std::map<std::string, std::pair<double, std::size_t>> focused;
};

// Per component of `tf` (by SOI name), its own-colour share and purity over the labelled
// volume; each voxel is classified as the renderer classifies a sample at it (`levels`: the
// volume's gradient levels, for a 2D TF's rows).
void score(const TransferFunction& tf, const LabelledVolume& v, const std::uint8_t* levels, const SoiVocabulary& vocab,
           VariantTally& tally) {
    const TransferLut lut = toLut(tf);
    const std::size_t n = tf.components.size();
    std::vector<int> labelOf(n, -1);
    for (std::size_t m = 0; m < n; ++m)
        if (const auto l = vocab.find(tf.components[m].name)) labelOf[m] = *l;
    std::vector<std::uint64_t> labelled(n, 0), ownDrawn(n, 0), drawn(n, 0);
    for (std::size_t i = 0; i < v.ct.voxels.size(); ++i) {
        const std::size_t bin = lut.bin(v.ct.voxels[i]) + lut.rowStart(levels[i]);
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

// Each label's voxel counts per 1 HU bin of one volume, for the reference ownership below.
struct LabelHistograms {
    static constexpr int kLo = -1100, kBins = 4200;
    std::vector<std::vector<std::uint64_t>> counts;  // [label][bin]
    std::vector<std::uint64_t> totals;               // [label]
};

LabelHistograms labelHistograms(const LabelledVolume& v, std::size_t labels) {
    LabelHistograms h{std::vector<std::vector<std::uint64_t>>(labels, std::vector<std::uint64_t>(LabelHistograms::kBins)),
                      std::vector<std::uint64_t>(labels)};
    for (std::size_t i = 0; i < v.ct.voxels.size(); ++i) {
        const std::size_t label = v.labels.voxels[i];
        if (label >= labels) continue;
        const int bin = std::clamp(int(std::floor(v.ct.voxels[i])) - LabelHistograms::kLo, 0, LabelHistograms::kBins - 1);
        ++h.counts[label][std::size_t(bin)];
        ++h.totals[label];
    }
    return h;
}

// The ownership rule of the readable style with this volume's own label histograms in place
// of the tents: each intensity goes to the SOI of `tf` (or the rival `other`) whose
// normalised histogram is highest there, and is drawn when an SOI owns it. What the rule
// reaches with perfect knowledge of the volume's intensities: the ceiling that overlap
// leaves to any 1D TF drawn this way.
void scoreReference(const TransferFunction& tf, const LabelHistograms& h, const SoiVocabulary& vocab, VariantTally& tally) {
    std::vector<std::size_t> rivals;  // the TF's SOIs, then `other`
    for (const TfComponent& c : tf.components)
        if (const auto l = vocab.find(c.name); l && h.totals[*l] > 0) rivals.push_back(*l);
    const std::size_t sois = rivals.size();
    if (h.totals[SoiVocabulary::kOther] > 0) rivals.push_back(SoiVocabulary::kOther);
    std::vector<std::uint64_t> own(sois, 0), drawn(sois, 0);
    for (int bin = 0; bin < LabelHistograms::kBins; ++bin) {
        std::size_t best = rivals.size();
        double density = 0;
        for (std::size_t r = 0; r < rivals.size(); ++r) {
            const double d = double(h.counts[rivals[r]][std::size_t(bin)]) / double(h.totals[rivals[r]]);
            if (d > density) density = d, best = r;
        }
        if (best >= sois) continue;
        own[best] += h.counts[rivals[best]][std::size_t(bin)];
        for (const auto& label : h.counts) drawn[best] += label[std::size_t(bin)];
    }
    for (std::size_t r = 0; r < sois; ++r) {
        Tally& t = tally.perSoi[vocab.names[rivals[r]]];
        t.ownColour += double(own[r]) / double(h.totals[rivals[r]]);
        t.purity += drawn[r] ? double(own[r]) / double(drawn[r]) : 0;
        ++t.tfs;
    }
}

// The readable style's initial TF for the same SOIs from the line's own labels (the
// volume's, at each sample's nearest voxel) instead of those label transfer gave it: what
// the tents would be with a perfect label transfer. Its opacities are all positive where
// its tents are, as the optimised TF's are (the optimiser keeps targets visible).
TransferFunction trueLabelTf(const QueryContext& c, const LabelledVolume& v, const TfDesign& d) {
    const RayProfile& ray = d.query.ray.profile;
    const std::size_t n = ray.intensity.size();
    std::vector<std::uint8_t> labels(n);
    for (std::size_t k = 0; k < n; ++k) {
        const double t = n > 1 ? double(k) / double(n - 1) : 0;
        labels[k] = sampleNearest(v.labels, ray.entryVoxel + (ray.exitVoxel - ray.entryVoxel) * t);
    }
    const SoiVocabulary& vocab = c.retriever->kb().vocab;
    const std::vector<Tent> tents = tentsFromLabelledSamples(ray.intensity, labels, d.query.sois, vocab, c.kbStats);
    const std::optional<Tent> tissue =
        tissueTent(ray.intensity, labels, SoiVocabulary::kOther, vocab.names[SoiVocabulary::kOther], c.kbStats, {});
    return styledTentTf(tents, tissue, TentStyle::readable);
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
        // data folder -> variant -> tally; the focused runs' 1D misses for overlap that 2D lifts
        std::map<std::string, std::vector<VariantTally>> byData;
        std::map<std::string, std::array<std::size_t, 2>> overlapMisses;  // data -> {1D below half by overlap, 2D at half}
        std::string pictures;
        for (int a = 4; a < argc; ++a) {
            const fs::path data = argv[a];
            std::vector<VariantTally>& tallies = byData[data.filename().string()];
            tallies.resize(kVariants.size() + 2);  // and the two references
            for (const CaseSpec& spec : discoverCases(data)) {
                const LabelledVolume v = loadCase(spec, vocab, StructureTable::defaults());
                const NormalMap gradients = buildNormalMap(v.ct);
                const LabelHistograms histograms = labelHistograms(v, vocab.size());
                const std::vector<UserLine> drawn = userLines(v.labels, vocab, lines, 1);
                std::fprintf(stderr, "tf_readability: %s, %zu lines\n", v.name.c_str(), drawn.size());
                pictures += "| " + v.name;
                for (std::size_t l = 0; l < drawn.size(); ++l) {
                    // per variant, per SOI name: the focused run's reached share and miss reason
                    std::vector<std::map<std::string, std::pair<double, std::string>>> focus(kVariants.size());
                    for (std::size_t k = 0; k < kVariants.size(); ++k) {
                        const Variant& variant = kVariants[k];
                        VariantTally& tally = tallies[k];
                        ++tally.designs;
                        TfDesignOptions o;
                        o.style = variant.style;
                        o.gradient = variant.gradient;
                        TfDesign d;
                        try {
                            d = designTransferFunction(context, v.ct, drawn[l].fromMm, drawn[l].toMm, o);
                        } catch (const Error&) {
                            ++tally.failed;  // a line retrieval finds no SOI on
                            continue;
                        }
                        score(d.optimised.tf, v, gradients.level.get(), vocab, tally);
                        if (variant.style == TentStyle::readable && !variant.gradient) {
                            score(trueLabelTf(context, v, d), v, gradients.level.get(), vocab,
                                  tallies[kVariants.size()]);
                            scoreReference(d.optimised.tf, histograms, vocab, tallies[kVariants.size() + 1]);
                        }
                        tally.targets += d.optimised.outcomes.size();
                        for (const TargetOutcome& t : d.optimised.outcomes)
                            if (!t.met) ++tally.missed, ++tally.reasons[reasonKind(t.reason)];
                        const std::size_t n = d.initial.components.size();
                        for (std::size_t m = 0; n > 1 && m < n; ++m) {
                            std::vector<double> targets(n, 0.2 / double(n - 1));
                            targets[m] = 0.8;
                            const OptimiseResult r = optimiseForView(v.ct, d.initial, targets);
                            const std::string& name = d.initial.components[m].name;
                            auto& f = tally.focused[name];
                            f.first += r.shares[m];
                            ++f.second;
                            focus[k][name] = {r.shares[m], r.outcomes[m].met ? "" : reasonKind(r.outcomes[m].reason)};
                        }
                        if (l == 0) {
                            RgbImage im = renderDvr(v.ct, toLut(d.optimised.tf), bodyCamera(v.ct, {}, true), {});
                            drawTfLegend(im, d.optimised.tf);
                            const std::string file = v.name + "_" + variant.name + ".png";
                            writePng(im, out / file);
                            std::ofstream(out / (v.name + "_" + variant.name + ".json")) << designJson(context, d).dump(1);
                            pictures += " | ![" + variant.name + "](" + file + ")";
                        }
                    }
                    for (const auto& [name, oneD] : focus[1]) {
                        const bool byOverlap = oneD.second == "inside" || oneD.second == "drawn as";
                        if (oneD.first >= 0.4 || !byOverlap) continue;
                        auto& counts = overlapMisses[data.filename().string()];
                        ++counts[0];
                        const auto twoD = focus[2].find(name);
                        if (twoD != focus[2].end() && twoD->second.first >= 0.4) ++counts[1];
                    }
                }
                pictures += " |\n";
            }
        }
        std::ofstream md(out / "README.md");
        md << "# TF readability: the paper's tents, cbrtf's 1D TF and its 2D TF\n\n"
              "Written by `bench/tf_readability.sh` (`bench/tf_readability.cpp`). For each labelled volume, "
           << lines
           << " user-style lines (through one SOI and another, seed 1); for each line the TF is designed "
              "(fused retrieval, tents, optimisation to uniform targets in the default view, 256 x 256) in three "
              "ways. *Own colour*: share of an SOI's labelled voxels drawn in its colour (its component owns "
              "their intensity, at their gradient for 2D, with opacity > 0), averaged over the TFs holding that "
              "SOI. *Purity*: of the voxels its component draws, the share labelled as that SOI. *paper*: the "
              "query's percentiles, black feet, the union by the largest opacity. *readable*: tents widened "
              "towards the KB where samples are few or narrow, coloured feet, overlaps resolved by intensity. "
              "*2D*: the readable tents with overlaps resolved by intensity and gradient magnitude (`query "
              "--tf-2d`). *Focused*: the same initial TF optimised again with each of its SOIs in turn at a "
              "target of 0.8 (the others sharing 0.2); the mean share that SOI reaches. Two references for "
              "the readable TF, each over the same SOIs: *true labels*, its tents from the line's own labels "
              "(the volume's, at each sample) instead of label transfer's, so what a perfect label transfer "
              "would give; *volume's histograms*, its ownership rule with the volume's own label histograms "
              "(1 HU bins) in place of the tents, so each intensity goes to the SOI (or `other`) whose voxels "
              "are likeliest there: what overlap leaves to a 1D TF drawn by that rule.\n\n";
        auto mean = [](double v, std::size_t n) { return n ? v / double(n) : 0.0; };
        for (const auto& [data, perVariant] : byData) {
            md << "## " << data << "\n\n| SOI | TFs |";
            // own colour and purity also for the references; focused shares per variant only
            auto columns = [&](std::size_t what) { return kVariants.size() + (what < 2 ? 2 : 0); };
            for (std::size_t what = 0; what < 3; ++what)
                for (std::size_t k = 0; k < columns(what); ++k)
                    md << " " << kMeasures[what] << ", "
                       << (k < kVariants.size() ? kVariants[k].name.c_str() : kReferences[k - kVariants.size()]) << " |";
            md << "\n|---|---|";
            for (std::size_t what = 0; what < 3; ++what)
                for (std::size_t k = 0; k < columns(what); ++k) md << "---|";
            md << "\n";
            std::map<std::string, int> names;
            for (const VariantTally& t : perVariant)
                for (const auto& [name, unused] : t.perSoi) names[name] = 1;
            std::vector<double> sums(3 * kVariants.size() + 4, 0);  // per column
            int counted = 0;
            char cell[64];
            for (const auto& [name, unused] : names) {
                md << "| " << name << " | ";
                for (std::size_t k = 0; k < kVariants.size(); ++k) {
                    const auto it = perVariant[k].perSoi.find(name);
                    md << (k ? " / " : "") << (it == perVariant[k].perSoi.end() ? 0 : it->second.tfs);
                }
                md << " |";
                std::size_t column = 0;
                for (std::size_t what = 0; what < 3; ++what)
                    for (std::size_t k = 0; k < columns(what); ++k) {
                        double v = 0;
                        if (what < 2) {
                            const auto it = perVariant[k].perSoi.find(name);
                            if (it != perVariant[k].perSoi.end())
                                v = mean(what == 0 ? it->second.ownColour : it->second.purity, it->second.tfs);
                        } else {
                            const auto it = perVariant[k].focused.find(name);
                            if (it != perVariant[k].focused.end()) v = mean(it->second.first, it->second.second);
                        }
                        sums[column++] += v;
                        std::snprintf(cell, sizeof cell, " %.3f |", v);
                        md << cell;
                    }
                md << "\n";
                ++counted;
            }
            if (counted) {
                md << "| **mean over SOIs** | |";
                for (const double v : sums) {
                    std::snprintf(cell, sizeof cell, " **%.3f** |", v / counted);
                    md << cell;
                }
                md << "\n";
            }
            md << "\n| variant | designs | failed | targets | not reached | reasons |\n|---|---|---|---|---|---|\n";
            for (std::size_t k = 0; k < kVariants.size(); ++k) {
                const VariantTally& t = perVariant[k];
                std::string reasons;
                for (const auto& [r, c] : t.reasons) reasons += (reasons.empty() ? "" : ", ") + r + " " + std::to_string(c);
                md << "| " << kVariants[k].name << " | " << t.designs << " | " << t.failed << " | " << t.targets << " | "
                   << t.missed << " | " << reasons << " |\n";
            }
            const auto counts = overlapMisses[data];
            md << "\nFocused runs where the 1D TF leaves the focused SOI below half its target (0.4) because of "
                  "intensity overlap (reason: its range lies inside another's, or is mostly drawn as another): "
               << counts[0] << "; of those, the 2D TF reaches half its target in " << counts[1] << ".\n\n";
        }
        md << "## Renderings (each volume's first line, optimised, default view, shaded)\n\n| volume |";
        for (const Variant& var : kVariants) md << " " << var.name << " |";
        md << "\n|---|";
        for (std::size_t k = 0; k < kVariants.size(); ++k) md << "---|";
        md << "\n" << pictures;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "tf_readability: %s\n", e.what());
        return 1;
    }
}
