// Visibility-based TF optimisation (METHOD.md, "Visibility-based optimisation"): minimise
// E = sum_m (V_T,m - V_R,m)^2 over the apex opacities with NLopt's Nelder-Mead simplex
// (NLOPT_LN_NELDERMEAD). The visibility shares come from a caller-supplied function (the
// renderer's visibility pass for a camera), so this module knows nothing about volumes or
// cameras. It never reports success it did not reach: every target is checked afterwards
// and each one missed is given with its reached share and the reason, found by probing the
// shares at the bounds.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "tf/transfer_function.h"

namespace cbr {

// V_R per component, in component order, for a TF that differs from the one optimised
// only in its apex opacities.
using VisibilityShares = std::function<std::vector<double>(const TransferFunction&)>;

// A share within this of its target counts as reached (one percentage point).
inline constexpr double kTargetTolerance = 0.01;
// The faintest apex opacity an SOI with a positive target may be given: far below what a
// large structure needs to show, and far above the plateau where a tent owns no samples.
// An SOI with a zero target gets opacity 0 and is not optimised.
inline constexpr double kMinVisibleOpacity = 1e-3;

struct OptimiseOptions {
    double initialStep = 0.3;   // the simplex's first step per log10 opacity (0.3: a factor of 2)
    int maxEvaluations = 400;
    // Stop once E is below this: every share is then within about 0.3 percentage points of
    // its target, finer than anyone sees in a rendering.
    double goodEnough = 1e-5;
    double logTolerance = 1e-3;  // or once a step changes no opacity by more than 0.23%
    // When E is still above this after the first run (a simplex collapsed on a ridge), a
    // fresh simplex starts from the best point found, with the same evaluation budget.
    double restartAbove = 1e-3;
};

// One SOI's target after optimisation.
struct TargetOutcome {
    std::string name;
    double target = 0, reached = 0;
    bool met = true;     // |reached - target| <= kTargetTolerance
    std::string reason;  // why not, when !met
    // "liver: 0.02 of 0.25: its intensity range lies inside spleen's"
    std::string text() const;
};

struct OptimiseResult {
    TransferFunction tf;                  // the best TF found
    std::vector<double> targets;
    std::vector<double> initialShares, shares;  // initialShares: of the TF as given
    double initialResidual = 0, residual = 0;   // E of the TF as given, and of the result
    int evaluations = 0;
    std::string stopReason;               // NLopt's, in words (of the run that found the best TF)
    bool restarted = false;               // a second simplex was started from the best point
    std::vector<TargetOutcome> outcomes;  // one per component
    std::size_t missed() const;           // targets not met
};

// The simplex works on log10 apex opacities in [log10 kMinVisibleOpacity, 0] for the SOIs
// with a positive target, always starting from kInitialApexOpacity (not from the opacities
// `tf` carries, which may be a previous run's zeros); SOIs with a zero target get 0.
// Throws Error when the targets do not have one value per component.
OptimiseResult optimiseVisibility(const TransferFunction& tf, const std::vector<double>& targets,
                                  const VisibilityShares& shares, const OptimiseOptions& options = {});

}  // namespace cbr
