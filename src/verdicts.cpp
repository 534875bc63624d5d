#include "kickgas/verdicts.hpp"

#include "kickgas/results.hpp"

namespace kickgas {

void add_verdict(Verdicts& out, const std::string& name, const Verdict& v) {
  auto [it, inserted] = out.try_emplace(name, v);
  if (inserted) return;
  Verdict& w = it->second;
  w.status += "; " + v.status;
  w.reason += "; " + v.reason;
  w.stderr_meaningful = w.stderr_meaningful && v.stderr_meaningful;
}

Verdicts diagnose(const PointResult& point) {
  Verdicts out;
  diagnose_heavy_tails(point, out);
  diagnose_contact(point, out);
  diagnose_batches(point, out);
  return out;
}

}  // namespace kickgas
