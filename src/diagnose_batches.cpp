#include "kickgas/results.hpp"
#include "kickgas/verdicts.hpp"

namespace kickgas {

void diagnose_batches(const PointResult&, Verdicts&) {}

}  // namespace kickgas
