#include "kickgas/verdicts.hpp"

namespace kickgas {

void diagnose_heavy_tails(const Report&, const ModelParams&, Verdicts&) {}

}  // namespace kickgas
