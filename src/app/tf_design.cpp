// The TF design pipeline.
#include "app/tf_design.h"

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

TfDesign designTransferFunction(const Retriever& retriever, FeatureExtractor* extractor,
                                const std::vector<SoiIntensityStats>& kbStats, const CtVolume& ct, Vec3 fromMm,
                                Vec3 toMm, const TfDesignOptions& o, const BodyBox* body) {
    TfDesign d;
    d.query = runQuery(retriever, extractor, ct, fromMm, toMm, o.retrieval, 1, o.ray, body);
    if (d.query.sois.empty()) throw Error("retrieval found no structure of interest along the line; draw it across one");
    d.tents = tentsFromLabelledSamples(d.query.ray.profile.intensity, d.query.sampleLabels, d.query.sois,
                                       retriever.kb().vocab, kbStats);
    d.initial = tentTransferFunction(d.tents);
    const std::vector<double> targets = parseTargets(o.targets, d.initial, "--target");
    if (!o.optimise) {
        d.optimised.tf = d.initial;
        d.optimised.targets = targets;
        return d;
    }
    const Camera view = makeCamera(ct.geom, o.view);
    d.optimised = optimiseVisibility(d.initial, targets, visibilitySharesFor(ct, d.initial, view, o.visibility), o.optimiser);
    return d;
}

}  // namespace cbr
