#include "kickgas/verdicts.hpp"

namespace kickgas {

void diagnose_contact(const Report&, const ModelParams&, Verdicts&) {}

}  // namespace kickgas
