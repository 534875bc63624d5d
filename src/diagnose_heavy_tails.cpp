#include "kickgas/results.hpp"
#include "kickgas/verdicts.hpp"

namespace kickgas {

void diagnose_heavy_tails(const PointResult&, Verdicts&) {}

}  // namespace kickgas
