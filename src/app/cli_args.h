// Argument parsing and output shared by the CLI commands, and the CLI's names for the
// places library errors give; errors name the option.
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/vec3.h"
#include "tf/optimise.h"

namespace cbr {

std::vector<std::string> splitList(const std::string& csv);  // "a,b,,c" -> a, b, c

// "x,y,z" in mm; throws Error naming `option` otherwise.
Vec3 parsePoint(const std::string& text, const std::string& option);

// `e` with its place as the CLI spells it: the library names parameters ("targets",
// "method", "width"), the CLI its options ("--target", "--method", "--size"). A file name
// or an unknown place is kept; `volume` names the file a line was drawn through.
Error forCli(const Error& e, const std::string& volume = {});

std::string percent(double share);  // 0.253 -> "25.3%"

// After an optimisation: "all N visibility targets reached", or how many were missed and,
// per SOI missed, its reached share and the reason (TargetOutcome::text).
void printTargetOutcomes(std::ostream& out, const OptimiseResult& r);

}  // namespace cbr
