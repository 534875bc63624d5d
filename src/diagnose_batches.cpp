// Are the batch means independent? The summary's error bar (statistics.hpp) assumes so. This
// diagnostic tests it with the lag-1 autocorrelation of the batch means, pooled over the point's
// replicas (docs/observables.md, "Error bars", gives the rule and its figures).
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "kickgas/batch_correlation.hpp"
#include "kickgas/results.hpp"
#include "kickgas/verdicts.hpp"

namespace kickgas {

namespace {

std::string general(double v) { return format_number("%.2g", v); }

}  // namespace

BatchCorrelation batch_correlation(const std::vector<std::vector<double>>& sequences) {
  BatchCorrelation c;
  double sum = 0.0;
  for (const auto& s : sequences) {
    for (double x : s) {
      if (!std::isfinite(x)) return c;  // a non-finite batch: nothing to test (and no error bar)
      sum += x;
    }
    c.batches += s.size();
    if (s.size() >= 2) c.pairs += s.size() - 1;
  }
  if (c.batches < 2) return c;
  // Deviations from the grand mean, not from each replica's own: a mode slower than a replica
  // then shows up as positive correlation instead of being subtracted replica by replica.
  const double mean = sum / static_cast<double>(c.batches);
  double c0 = 0.0, c1 = 0.0;
  for (const auto& s : sequences)
    for (std::size_t i = 0; i < s.size(); ++i) {
      c0 += (s[i] - mean) * (s[i] - mean);
      if (i + 1 < s.size()) c1 += (s[i] - mean) * (s[i + 1] - mean);
    }
  if (!(c0 > 0.0)) return c;  // constant series: the zero error bar is right
  c.testable = true;
  if (c.pairs == 0) return c;
  c.r1 = (c1 / static_cast<double>(c.pairs)) / (c0 / static_cast<double>(c.batches));
  c.r1_stderr = 1.0 / std::sqrt(static_cast<double>(c.pairs));
  return c;
}

double ar1_stderr_factor(double r1) {
  if (r1 <= 0.0) return 1.0;
  if (r1 >= 1.0) return std::numeric_limits<double>::infinity();
  return std::sqrt((1.0 + r1) / (1.0 - r1));
}

double replica_scatter_ratio(const std::vector<std::vector<double>>& sequences) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (sequences.size() < kMinReplicasForScatter) return nan;
  const std::size_t n = sequences.front().size();
  std::vector<double> means, all;
  for (const auto& s : sequences) {
    if (s.size() != n || n == 0) return nan;
    double sum = 0.0;
    for (double x : s) sum += x;
    means.push_back(sum / static_cast<double>(n));
    all.insert(all.end(), s.begin(), s.end());
  }
  const double batches = estimate(all).stderr_of_mean;
  return batches > 0.0 ? estimate(means).stderr_of_mean / batches : nan;
}

void diagnose_batches(const PointResult& point, Verdicts& out) {
  for (const auto& [name, merged] : point.merged.series) {
    // An error bar another diagnostic already calls not meaningful is not checked again.
    if (auto v = out.find(name); v != out.end() && !v->second.stderr_meaningful) continue;
    std::vector<std::vector<double>> sequences;
    for (const auto& row : point.replicas) {
      auto it = row.outcome.report.series.find(name);
      if (it != row.outcome.report.series.end()) sequences.push_back(it->second);
    }
    if (sequences.empty()) continue;  // no replica rows: nothing to test
    const BatchCorrelation c = batch_correlation(sequences);
    if (!c.testable) continue;  // no error bar, or a zero one that is right
    if (c.pairs < kMinBatchPairs) {
      const std::string r1 = c.pairs == 0 ? "no replica has two batches"
                                          : "lag-1 autocorrelation r1 = " + format_fixed(c.r1, 2) + " +- " + format_fixed(c.r1_stderr, 2);
      add_verdict(out, name, {"unchecked",
                              std::to_string(c.pairs) + " pairs of consecutive batches in " +
                                  std::to_string(sequences.size()) + " replica(s) (fewer than " +
                                  std::to_string(kMinBatchPairs) +
                                  ") cannot show whether the batch means are correlated (" + r1 +
                                  "); the error bar assumes they are not: use more batches or replicas",
                              true});
      continue;
    }
    if (c.r1 <= kCorrelationSigmas * c.r1_stderr) continue;  // consistent with independent batches
    const std::string figures = "lag-1 autocorrelation of the batch means r1 = " + format_fixed(c.r1, 2) + " +- " +
                                format_fixed(c.r1_stderr, 2) + " over " + std::to_string(c.pairs) +
                                " pairs of consecutive batches in " + std::to_string(sequences.size()) + " replica(s)";
    // The factor: AR(1)'s from r1, or the replica means' scatter where there are enough replicas
    // and it is larger (a correlation reaching beyond one batch, which r1 alone underrates).
    double factor = ar1_stderr_factor(c.r1);
    std::string how = "sqrt((1 + r1)/(1 - r1)), AR(1)";
    if (const double q = replica_scatter_ratio(sequences); q > factor) {
      factor = q;
      how = "the scatter of the " + std::to_string(sequences.size()) + " replica means";
    }
    const double batch_stderr = estimate(merged).stderr_of_mean;
    std::string size = std::isfinite(factor)
                           ? "too small by about x" + format_fixed(factor, 2) + " (" + how + "): about +- " +
                                 general(factor * batch_stderr) + " instead of +- " + general(batch_stderr)
                           : "far too small";
    if (factor < kMaterialStderrFactor)
      add_verdict(out, name, {"weakly correlated", figures + ": the batch error bar is " + size, true});
    else
      add_verdict(out, name, {"correlated", figures + ": the batch error bar is " + size + "; use longer batches", false});
  }
}

}  // namespace kickgas
