// The TF design pipeline.
#include "design/tf_design.h"

#include <memory>

#include "core/error.h"
#include "design/view.h"
#include "render/normal_map.h"
#include "tf/ownership.h"
#include "tf/targets.h"

namespace cbr {

std::string tentStyleName(TentStyle s) { return s == TentStyle::paper ? "paper" : "readable"; }

TentStyle parseTentStyle(const std::string& name) {
    if (name == "readable") return TentStyle::readable;
    if (name == "paper") return TentStyle::paper;
    throw Error("unknown tent style '" + name + "' (readable, paper)", "style");
}

TransferFunction styledTentTf(const std::vector<Tent>& tents, const std::optional<Tent>& tissue, TentStyle style,
                              const std::vector<GradientFit>& gradientFits) {
    if (style == TentStyle::paper) {
        if (!gradientFits.empty()) throw Error("a 2D TF needs the readable style", "style");
        return tentTransferFunction(tents, kInitialApexOpacity, TentFeet::black);
    }
    TransferFunction tf = tentTransferFunction(tents, kInitialApexOpacity, TentFeet::coloured);
    std::vector<Tent> rivals;
    if (tissue) rivals.push_back(*tissue);
    if (gradientFits.empty()) {
        applyOwnership(tf, resolveOwnership(tents, rivals));
        return tf;
    }
    if (gradientFits.size() != tents.size() + rivals.size()) throw Error("one gradient fit per tent and rival is needed");
    std::vector<std::vector<double>> sois, rivalProfiles;
    for (std::size_t i = 0; i < gradientFits.size(); ++i)
        (i < tents.size() ? sois : rivalProfiles).push_back(gradientProfile(gradientFits[i]));
    applyOwnership(tf, resolveOwnership2D(tents, sois, rivals, rivalProfiles));
    return tf;
}

std::vector<GradientFit> queryGradientFits(const CtVolume& ct, const RayProfile& profile,
                                           const std::vector<std::uint8_t>& sampleLabels, const std::vector<Tent>& tents,
                                           const std::optional<Tent>& tissue) {
    const std::vector<double> g = gradientsAlong(ct, profile.entryVoxel, profile.exitVoxel, profile.intensity.size());
    auto of = [&](std::uint8_t label) {
        std::vector<double> mine;
        for (std::size_t k = 0; k < g.size() && k < sampleLabels.size(); ++k)
            if (sampleLabels[k] == label) mine.push_back(g[k]);
        return fitGradients(mine, g);
    };
    std::vector<GradientFit> out;
    for (const Tent& t : tents) out.push_back(of(t.label));
    if (tissue) out.push_back(of(tissue->label));
    return out;
}

VisibilityShares visibilitySharesFor(const CtVolume& ct, const TransferFunction& tf, const Camera& view,
                                     const VisibilityOptions& options) {
    auto compiled = std::make_shared<const CompiledView>(compileView(ct, toLut(tf), view, options));
    const std::size_t n = tf.components.size();
    const unsigned threads = options.threads;
    return [compiled, n, threads](const TransferFunction& t) {
        std::vector<double> shares = evaluate(*compiled, toLut(t), threads).shares;
        shares.resize(n, 0.0);
        return shares;
    };
}

OptimiseResult optimiseForView(const CtVolume& ct, const TransferFunction& tf, const std::vector<double>& targets,
                               const std::optional<CameraSpec>& view, const VisibilityOptions& visibility,
                               const OptimiseOptions& optimiser, const BodyBox* body) {
    const Camera camera = bodyCamera(ct, view.value_or(kOptimisedView), !view, body);
    return optimiseVisibility(tf, targets, visibilitySharesFor(ct, tf, camera, visibility), optimiser);
}

TfDesign designTransferFunction(QueryContext& c, const CtVolume& ct, Vec3 fromMm, Vec3 toMm, const TfDesignOptions& o,
                                const BodyBox* body) {
    TfDesign d;
    // The body box once, for the location prior and the optimiser's view.
    std::optional<BodyBox> own;
    if (!body) {
        try {
            own = bodyBoxOfVolume(ct);
            body = &*own;
        } catch (const Error&) {  // air only: retrieval and the view each handle that as before
        }
    }
    try {  // what goes wrong here without a place of its own is the line's doing
        d.query = runQuery(*c.retriever, c.extractor.get(), ct, fromMm, toMm, o.retrieval, 1, o.ray, body);
        if (d.query.sois.empty()) throw Error("retrieval found no structure of interest along the line; draw it across one");
        TentOptions tentOptions;
        if (o.style == TentStyle::paper) tentOptions.widenSamples = 0;
        const auto& intensity = d.query.ray.profile.intensity;
        const SoiVocabulary& vocab = c.retriever->kb().vocab;
        d.tents = tentsFromLabelledSamples(intensity, d.query.sampleLabels, d.query.sois, vocab, c.kbStats, tentOptions);
        if (o.style == TentStyle::readable)
            d.tissue = tissueTent(intensity, d.query.sampleLabels, SoiVocabulary::kOther,
                                  vocab.names[SoiVocabulary::kOther], c.kbStats, tentOptions);
    } catch (const Error& e) {
        if (!e.where().empty()) throw;
        throw Error(e.reason(), "from/to");
    }
    if (o.gradient) {
        if (o.style == TentStyle::paper) throw Error("a 2D TF needs the readable style", "style");
        d.gradientFits = queryGradientFits(ct, d.query.ray.profile, d.query.sampleLabels, d.tents, d.tissue);
    }
    d.initial = styledTentTf(d.tents, d.tissue, o.style, d.gradientFits);
    const std::vector<double> targets = parseTargets(o.targets, d.initial);
    if (!o.optimise) {
        d.optimised.tf = d.initial;
        d.optimised.targets = targets;
        return d;
    }
    d.optimised = optimiseForView(ct, d.initial, targets, o.view, o.visibility, o.optimiser, body);
    return d;
}

}  // namespace cbr
