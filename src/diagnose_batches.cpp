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

SeriesSums series_sums(const std::vector<std::vector<double>>& sequences) {
  SeriesSums sums;
  for (const auto& s : sequences) sums.add_first(s);
  const double m = sums.mean(), mm = sums.mean_of_replica_means();
  for (const auto& s : sequences) sums.add_second(s, m, mm);
  return sums;
}

BatchCorrelation batch_correlation(const SeriesSums& sums) {
  BatchCorrelation c;
  if (!sums.all_finite) return c;  // a non-finite batch: nothing to test (and no error bar)
  c.batches = sums.values;
  c.pairs = sums.pairs;
  if (c.batches < 2) return c;
  // Deviations from the grand mean, not from each replica's own: a mode slower than a replica
  // then shows up as positive correlation instead of being subtracted replica by replica.
  const double c0 = sums.squares.value(), c1 = sums.lag1.value();
  if (!(c0 > 0.0)) return c;  // constant series: the zero error bar is right
  c.testable = true;
  if (c.pairs == 0) return c;
  c.r1 = (c1 / static_cast<double>(c.pairs)) / (c0 / static_cast<double>(c.batches));
  c.r1_stderr = 1.0 / std::sqrt(static_cast<double>(c.pairs));
  return c;
}

BatchCorrelation batch_correlation(const std::vector<std::vector<double>>& sequences) {
  return batch_correlation(series_sums(sequences));
}

double ar1_stderr_factor(double r1) {
  if (r1 <= 0.0) return 1.0;
  if (r1 >= 1.0) return std::numeric_limits<double>::infinity();
  return std::sqrt((1.0 + r1) / (1.0 - r1));
}

double replica_scatter_ratio(const SeriesSums& sums) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (sums.sequences < kMinReplicasForScatter || sums.shortest != sums.longest || sums.longest == 0) return nan;
  const double batches = sums.estimate().stderr_of_mean;
  const double means =
      estimate_from_sums(sums.sequences, sums.replica_means.value(), sums.replica_mean_squares.value()).stderr_of_mean;
  return batches > 0.0 ? means / batches : nan;
}

double replica_scatter_ratio(const std::vector<std::vector<double>>& sequences) {
  return replica_scatter_ratio(series_sums(sequences));
}

void diagnose_batches(const PointResult& point, Verdicts& out) {
  for (const auto& [name, stats] : point.statistics) {
    // An error bar another diagnostic already calls not meaningful is not checked again.
    if (auto v = out.find(name); v != out.end() && !v->second.stderr_meaningful) continue;
    if (stats.sequences == 0) continue;  // no replica rows: nothing to test
    const BatchCorrelation& c = stats.correlation;
    if (!c.testable) continue;  // no error bar, or a zero one that is right
    if (c.pairs < kMinBatchPairs) {
      const std::string r1 = c.pairs == 0 ? "no replica has two batches"
                                          : "lag-1 autocorrelation r1 = " + format_fixed(c.r1, 2) + " +- " + format_fixed(c.r1_stderr, 2);
      add_verdict(out, name, {"unchecked",
                              std::to_string(c.pairs) + " pairs of consecutive batches in " +
                                  std::to_string(stats.sequences) + " replica(s) (fewer than " +
                                  std::to_string(kMinBatchPairs) +
                                  ") cannot show whether the batch means are correlated (" + r1 +
                                  "); the error bar assumes they are not: use more batches or replicas",
                              true});
      continue;
    }
    if (c.r1 <= kCorrelationSigmas * c.r1_stderr) continue;  // consistent with independent batches
    const std::string figures = "lag-1 autocorrelation of the batch means r1 = " + format_fixed(c.r1, 2) + " +- " +
                                format_fixed(c.r1_stderr, 2) + " over " + std::to_string(c.pairs) +
                                " pairs of consecutive batches in " + std::to_string(stats.sequences) + " replica(s)";
    // The factor: AR(1)'s from r1, or the replica means' scatter where there are enough replicas
    // and it is larger (a correlation reaching beyond one batch, which r1 alone underrates).
    double factor = ar1_stderr_factor(c.r1);
    std::string how = "sqrt((1 + r1)/(1 - r1)), AR(1)";
    if (const double q = stats.scatter_ratio; q > factor) {
      factor = q;
      how = "the scatter of the " + std::to_string(stats.sequences) + " replica means";
    }
    const double batch_stderr = stats.estimate.stderr_of_mean;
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
