// The TF design pipeline.
#include "design/tf_design.h"

#include <memory>

#include "core/error.h"
#include "tf/targets.h"

namespace cbr {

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
                               const CameraSpec& view, const VisibilityOptions& visibility,
                               const OptimiseOptions& optimiser) {
    return optimiseVisibility(tf, targets, visibilitySharesFor(ct, tf, makeCamera(ct.geom, view), visibility), optimiser);
}

TfDesign designTransferFunction(QueryContext& c, const CtVolume& ct, Vec3 fromMm, Vec3 toMm, const TfDesignOptions& o,
                                const BodyBox* body) {
    TfDesign d;
    try {  // what goes wrong here without a place of its own is the line's doing
        d.query = runQuery(*c.retriever, c.extractor.get(), ct, fromMm, toMm, o.retrieval, 1, o.ray, body);
        if (d.query.sois.empty()) throw Error("retrieval found no structure of interest along the line; draw it across one");
        d.tents = tentsFromLabelledSamples(d.query.ray.profile.intensity, d.query.sampleLabels, d.query.sois,
                                           c.retriever->kb().vocab, c.kbStats);
    } catch (const Error& e) {
        if (!e.where().empty()) throw;
        throw Error(e.reason(), "from/to");
    }
    d.initial = tentTransferFunction(d.tents);
    const std::vector<double> targets = parseTargets(o.targets, d.initial);
    if (!o.optimise) {
        d.optimised.tf = d.initial;
        d.optimised.targets = targets;
        return d;
    }
    d.optimised = optimiseForView(ct, d.initial, targets, o.view, o.visibility, o.optimiser);
    return d;
}

}  // namespace cbr
