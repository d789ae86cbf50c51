// Visibility-based TF optimisation (METHOD.md, "Visibility-based optimisation"): minimise
// E = sum_m (V_T,m - V_R,m)^2 over the apex opacities with NLopt's Nelder-Mead simplex
// (NLOPT_LN_NELDERMEAD), opacities bounded to [1e-4, 1]. The visibility shares come from a
// caller-supplied function (the renderer's visibility pass for a camera), so this module
// knows nothing about volumes or cameras.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "tf/transfer_function.h"

namespace cbr {

// V_R per component, in component order, for a TF that differs from the one optimised
// only in its apex opacities.
using VisibilityShares = std::function<std::vector<double>(const TransferFunction&)>;

struct OptimiseOptions {
    // The simplex works on log10 of the apex opacities, bounded to [1e-4, 1].
    double initialStep = 0.3;   // its first step per opacity (0.3: a factor of 2)
    int maxEvaluations = 400;
    // Stop once E is below this: every share is then within about 0.3 percentage points of
    // its target, finer than anyone sees in a rendering.
    double goodEnough = 1e-5;
    double logTolerance = 1e-3;  // or once a step changes no opacity by more than 0.23%
    // A simplex started where an SOI's opacity is tiny can sit on a plateau: overlapping
    // tents give each sample to the tent with the larger opacity, so that SOI owns no
    // samples and no small step changes its share. When E is still above this after the
    // first run, the simplex starts again from every apex at the tents' initial 0.3, with
    // the same evaluation budget, and the better of the two runs is kept.
    double restartAbove = 1e-3;
};

struct OptimiseResult {
    TransferFunction tf;                  // the best TF found
    std::vector<double> targets;
    std::vector<double> initialShares, shares;
    double initialResidual = 0, residual = 0;  // E before and after
    int evaluations = 0;
    std::string stopReason;               // NLopt's, in words (of the run that found the best TF)
    bool restarted = false;               // a second run from the initial opacities was needed
};

// Throws Error when the targets do not have one value per component.
OptimiseResult optimiseVisibility(const TransferFunction& tf, const std::vector<double>& targets,
                                  const VisibilityShares& shares, const OptimiseOptions& options = {});

}  // namespace cbr
