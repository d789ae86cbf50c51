// From a drawn line to a tuned transfer function, the whole of METHOD.md after the KB:
// retrieval (SOIs and per-sample labels), one tent per SOI from the query's own labelled
// samples (KB statistics as fallback), and the visibility optimisation of the apex
// opacities for a view. Shared by `cbrtf query`, the demo and the web app.
#pragma once

#include <string>
#include <vector>

#include "render/camera.h"
#include "render/visibility.h"
#include "retrieval/query.h"
#include "tf/optimise.h"
#include "tf/tents.h"

namespace cbr {

struct TfDesignOptions {
    RetrievalOptions retrieval{RetrievalMethod::fused, 40, 5, false, {}};
    QueryOptions ray;
    std::string targets;         // "bone=0.7,lung=0.3"; empty: uniform
    CameraSpec view{Projection::orthographic, 0, 0, 0, 1, 30, 256, 256};  // the optimised view
    VisibilityOptions visibility;
    OptimiseOptions optimiser;
    bool optimise = true;
};

struct TfDesign {
    QueryResult query;
    std::vector<Tent> tents;
    TransferFunction initial;
    OptimiseResult optimised;  // optimised.tf == initial when options.optimise is false
};

// Throws Error when retrieval finds no SOI on the line, or the targets are bad.
TfDesign designTransferFunction(const Retriever& retriever, FeatureExtractor* extractor,
                                const std::vector<SoiIntensityStats>& kbStats, const CtVolume& ct, Vec3 fromMm,
                                Vec3 toMm, const TfDesignOptions& options, const BodyBox* body = nullptr);

// V_R per TF component for `view`, by the renderer's visibility pass compiled once for
// `tf`'s component ranges (valid for any TF differing only in apex opacities).
VisibilityShares visibilitySharesFor(const CtVolume& ct, const TransferFunction& tf, const Camera& view,
                                     const VisibilityOptions& options);

}  // namespace cbr
