#pragma once
// Mean and standard error of a series of independent batch (or replica) values.
#include <cmath>
#include <limits>
#include <vector>

namespace kickgas {

struct Estimate {
  double mean = std::numeric_limits<double>::quiet_NaN();
  double stderr_of_mean = std::numeric_limits<double>::quiet_NaN();  // NaN with fewer than 2 values
  std::size_t samples = 0;
};

// stderr = sample standard deviation / sqrt(n): valid when the values are independent, which
// batches much longer than the correlation time are (docs/observables.md, "Error bars").
inline Estimate estimate(const std::vector<double>& values) {
  Estimate e;
  e.samples = values.size();
  if (values.empty()) return e;
  double sum = 0.0;
  for (double v : values) sum += v;
  e.mean = sum / static_cast<double>(values.size());
  if (values.size() >= 2) {
    double ss = 0.0;
    for (double v : values) ss += (v - e.mean) * (v - e.mean);
    e.stderr_of_mean = std::sqrt(ss / static_cast<double>(values.size() - 1) / static_cast<double>(values.size()));
  }
  return e;
}

}  // namespace kickgas
