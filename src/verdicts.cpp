#include "kickgas/verdicts.hpp"

#include "kickgas/results.hpp"

#include <cstdio>

namespace kickgas {

void add_verdict(Verdicts& out, const std::string& name, const Verdict& v) {
  auto [it, inserted] = out.try_emplace(name, v);
  if (inserted) return;
  Verdict& w = it->second;
  w.status += "; " + v.status;
  w.reason += "; " + v.reason;
  w.stderr_meaningful = w.stderr_meaningful && v.stderr_meaningful;
}

std::string format_number(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

std::string format_fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

bool has_status(const Verdict& v, const std::string& status) {
  std::size_t start = 0;
  while (true) {
    const std::size_t end = v.status.find("; ", start);
    if (v.status.compare(start, end == std::string::npos ? std::string::npos : end - start, status) == 0) return true;
    if (end == std::string::npos) return false;
    start = end + 2;
  }
}

Verdicts diagnose(const PointResult& point) {
  Verdicts out;
  diagnose_heavy_tails(point, out);
  diagnose_contact(point, out);
  diagnose_batches(point, out);
  return out;
}

}  // namespace kickgas
