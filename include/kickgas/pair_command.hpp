#pragma once
// `kickgas pair ...`: the two-particle scene (docs/pair-scene.md). Returns the exit status
// (0 done, 2 bad input naming the option, 4 I/O error).
#include <string>
#include <vector>

#include "kickgas/results.hpp"

namespace kickgas {

int pair_command(int argc, const char* const* argv);

// The scene's table (R0, collisions per trial, alpha_eff, ...): what `kickgas pair` and
// `kickgas summary` of a pair result file print.
std::string pair_summary_table(const std::vector<PointResult>& points);

}  // namespace kickgas
