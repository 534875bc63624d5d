#include "kickgas/verdicts.hpp"

namespace kickgas {

void diagnose_batches(const Report&, const ModelParams&, Verdicts&) {}

}  // namespace kickgas
