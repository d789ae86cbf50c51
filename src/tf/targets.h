// Visibility targets V_T,m for the optimiser (METHOD.md, "Visibility-based optimisation"):
// one share per TF component, uniform by default or parsed from "bone=0.7,lung=0.3".
#pragma once

#include <string>
#include <vector>

#include "tf/transfer_function.h"

namespace cbr {

// How far from 1 the given targets may sum.
inline constexpr double kTargetSumTolerance = 1e-6;

// 1/M for each of the M components.
std::vector<double> uniformTargets(const TransferFunction& tf);

// Targets in component order from comma-separated name=value entries (blanks around
// names and values are ignored). Names must be component names of `tf`, each at most
// once; values finite and >= 0, summing to 1 within kTargetSumTolerance (kept as given,
// not renormalised); components not named get 0. A blank `spec` gives uniformTargets.
// Errors name the parameter "targets" as their place.
std::vector<double> parseTargets(const std::string& spec, const TransferFunction& tf);

}  // namespace cbr
