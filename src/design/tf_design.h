// From a drawn line to a tuned transfer function, the whole of METHOD.md after the KB:
// retrieval (SOIs and per-sample labels), one tent per SOI from the query's own labelled
// samples (KB statistics as fallback), and the visibility optimisation of the apex
// opacities for a view. Shared by `cbrtf query`, `cbrtf tf optimise`, the demo and the
// web app.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "design/query_context.h"
#include "render/camera.h"
#include "render/visibility.h"
#include "retrieval/query.h"
#include "tf/optimise.h"
#include "tf/ownership.h"
#include "tf/tents.h"

namespace cbr {

// The view the apex opacities are tuned for by default: orthographic, 256 x 256, framed on
// the body from its default direction (design/view.h: anterior, or face-on for a slab).
inline const CameraSpec kOptimisedView{Projection::orthographic, 0, 0, 0, 1, 30, 256, 256};

// How tents are made. `readable` (the default): tents from few or narrowly spread samples
// widened towards the KB (TentOptions), feet in the apex colour, overlaps resolved by
// intensity against each other and the body's other tissue (tf/ownership.h). `paper`: the
// paper's tents: the query's percentiles, black feet, the union by the largest opacity.
enum class TentStyle { readable, paper };
std::string tentStyleName(TentStyle s);             // "readable", "paper"
TentStyle parseTentStyle(const std::string& name);  // throws Error(..., "style")

struct TfDesignOptions {
    RetrievalOptions retrieval{RetrievalMethod::fused, 40, 5, false, {}};
    QueryOptions ray;
    std::string targets;  // "bone=0.7,lung=0.3"; empty: uniform (tf/targets.h)
    std::optional<CameraSpec> view;  // nothing: kOptimisedView from the body's default direction
    VisibilityOptions visibility;
    OptimiseOptions optimiser;
    bool optimise = true;
    TentStyle style = TentStyle::readable;
    // A 2D TF (issue 16): overlaps resolved over intensity and gradient magnitude, each SOI
    // weighed by the gradients at its own samples on the line. Needs the readable style.
    bool gradient = false;
};

struct TfDesign {
    QueryResult query;
    std::vector<Tent> tents;
    std::optional<Tent> tissue;  // readable style: the body's other tissue, the tents' rival
    // 2D: per tent (then the tissue, when there is one) the fit of its gradients
    // (tf/ownership.h), from the query's samples of its label.
    std::vector<GradientFit> gradientFits;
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

// The initial TF of `tents` (apex opacity 0.3) in `style`; `tissue` is the readable
// style's rival for overlap resolution (may be absent). Priors are equal: weighting the SOIs
// by their KB voxel counts was tried and drew fewer own voxels and no purer colours on the
// phantoms (bench/tf_readability.sh). With `gradientFits` (one per tent, then one for the
// tissue when present) the TF is 2D: overlaps resolved over intensity and gradient
// (resolveOwnership2D). A gradient opacity cutting each SOI off above its own gradients
// (partial-volume borders) was tried: on the phantoms it lost lung (whose vessels are lung)
// 0.26 of own colour for no gain in purity (bench/tf_readability.sh). The paper's style
// takes none.
TransferFunction styledTentTf(const std::vector<Tent>& tents, const std::optional<Tent>& tissue, TentStyle style,
                              const std::vector<GradientFit>& gradientFits = {});

// Per tent (then the tissue), the fit of the gradients at the query's samples of its label.
std::vector<GradientFit> queryGradientFits(const CtVolume& ct, const RayProfile& profile,
                                           const std::vector<std::uint8_t>& sampleLabels, const std::vector<Tent>& tents,
                                           const std::optional<Tent>& tissue);

// Any TF's apex opacities tuned to `targets` (one per component, tf/targets.h) for `view`
// of `ct`, framed on the body (nothing: kOptimisedView from the body's default direction);
// `body`: the volume's body box where the caller has it.
OptimiseResult optimiseForView(const CtVolume& ct, const TransferFunction& tf, const std::vector<double>& targets,
                               const std::optional<CameraSpec>& view = {}, const VisibilityOptions& visibility = {},
                               const OptimiseOptions& optimiser = {}, const BodyBox* body = nullptr);

}  // namespace cbr
