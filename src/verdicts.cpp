#include "kickgas/verdicts.hpp"

namespace kickgas {

void add_verdict(Verdicts& out, const std::string& name, const Verdict& v) {
  auto [it, inserted] = out.try_emplace(name, v);
  if (inserted) return;
  Verdict& w = it->second;
  w.status += "; " + v.status;
  w.reason += "; " + v.reason;
  w.stderr_meaningful = w.stderr_meaningful && v.stderr_meaningful;
}

Verdicts diagnose(const Report& merged, const ModelParams& model) {
  Verdicts out;
  diagnose_heavy_tails(merged, model, out);
  diagnose_contact(merged, model, out);
  diagnose_batches(merged, model, out);
  return out;
}

}  // namespace kickgas
