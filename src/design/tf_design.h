// From a drawn line to a tuned transfer function, the whole of METHOD.md after the KB:
// retrieval (SOIs and per-sample labels), one tent per SOI from the query's own labelled
// samples (KB statistics as fallback), and the visibility optimisation of the apex
// opacities for a view. Shared by `cbrtf query`, `cbrtf tf optimise`, the demo and the
// web app.
#pragma once

#include <string>
#include <vector>

#include "design/query_context.h"
#include "render/camera.h"
#include "render/visibility.h"
#include "retrieval/query.h"
#include "tf/optimise.h"
#include "tf/tents.h"

namespace cbr {

// The view the apex opacities are tuned for: anterior, orthographic, 256 x 256.
inline const CameraSpec kOptimisedView{Projection::orthographic, 0, 0, 0, 1, 30, 256, 256};

struct TfDesignOptions {
    RetrievalOptions retrieval{RetrievalMethod::fused, 40, 5, false, {}};
    QueryOptions ray;
    std::string targets;  // "bone=0.7,lung=0.3"; empty: uniform (tf/targets.h)
    CameraSpec view = kOptimisedView;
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

// Throws Error when retrieval finds no SOI on the line (where "from/to"), or the targets
// are bad (where "targets"). `body`: the volume's body box, computed from `ct` when null.
TfDesign designTransferFunction(QueryContext& context, const CtVolume& ct, Vec3 fromMm, Vec3 toMm,
                                const TfDesignOptions& options, const BodyBox* body = nullptr);

// V_R per TF component for `view`, by the renderer's visibility pass compiled once for
// `tf`'s component ranges (valid for any TF differing only in apex opacities).
VisibilityShares visibilitySharesFor(const CtVolume& ct, const TransferFunction& tf, const Camera& view,
                                     const VisibilityOptions& options);

// Any TF's apex opacities tuned to `targets` (one per component, tf/targets.h) for `view`
// of `ct`.
OptimiseResult optimiseForView(const CtVolume& ct, const TransferFunction& tf, const std::vector<double>& targets,
                               const CameraSpec& view = kOptimisedView, const VisibilityOptions& visibility = {},
                               const OptimiseOptions& optimiser = {});

}  // namespace cbr
