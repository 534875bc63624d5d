#include "kickgas/results.hpp"
#include "kickgas/verdicts.hpp"

namespace kickgas {

void diagnose_contact(const PointResult&, Verdicts&) {}

}  // namespace kickgas
