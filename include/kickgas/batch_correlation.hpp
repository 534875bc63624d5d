#pragma once
// The test behind the "correlated" verdict (src/diagnose_batches.cpp): the lag-1 autocorrelation
// of a statistic's batch means, pooled over the replicas of a point (docs/observables.md,
// "Error bars").
#include <cstddef>
#include <limits>
#include <vector>

#include "kickgas/statistics.hpp"

namespace kickgas {

// Fewer pairs of consecutive batches than this: the test cannot tell correlation from noise
// (r1's standard error 1/sqrt(pairs) exceeds 0.18, and at 3 SE it would miss an error bar too
// small by less than x1.85).
inline constexpr std::size_t kMinBatchPairs = 30;
// r1 above this many standard errors: the batch means are correlated (one-sided; a statistic of
// independent batches is flagged with probability 0.13 %).
inline constexpr double kCorrelationSigmas = 3.0;
// A significant correlation whose AR(1) factor (below) is smaller than this leaves an error bar
// too small by less than its own uncertainty with 32 batches (1/sqrt(2 x 31) = 13 %): the
// statistic is "weakly correlated" and keeps its error bar.
inline constexpr double kMaterialStderrFactor = 1.1;

struct BatchCorrelation {
  std::size_t batches = 0;  // all batches of all sequences
  std::size_t pairs = 0;    // pairs of consecutive batches within a sequence
  double r1 = std::numeric_limits<double>::quiet_NaN();         // lag-1 autocorrelation
  double r1_stderr = std::numeric_limits<double>::quiet_NaN();  // 1/sqrt(pairs), independent batches
  bool testable = false;  // at least 2 batches, all finite, not all equal (r1 needs a pair too)
};

// r1 = [sum over pairs (x_i - m)(x_{i+1} - m) / pairs] / [sum (x_i - m)^2 / batches], m the grand
// mean of all sequences (one per replica, consecutive batches in order); pairs never straddle two
// sequences.
BatchCorrelation batch_correlation(const std::vector<std::vector<double>>& sequences);
// Both passes of SeriesSums over the sequences, in one process.
SeriesSums series_sums(const std::vector<std::vector<double>>& sequences);
// The same from the sums of both passes (the reduction's form).
BatchCorrelation batch_correlation(const SeriesSums& sums);

// With at least this many replicas of equal length, the scatter of the replica means (an error bar
// valid whatever the batches do) also sizes a correlated statistic's error bar: with fewer, its
// own uncertainty, 1/sqrt(2(R - 1)), exceeds 25 %.
inline constexpr std::size_t kMinReplicasForScatter = 8;

// The standard error of the mean of the sequences' means over that of all values pooled, s/sqrt(n);
// NaN unless there are kMinReplicasForScatter sequences or more, all of one length.
double replica_scatter_ratio(const std::vector<std::vector<double>>& sequences);
double replica_scatter_ratio(const SeriesSums& sums);

// How much the standard error of the mean of many AR(1) values with lag-1 correlation r1 exceeds
// s/sqrt(n): sqrt((1 + r1)/(1 - r1)) (1 for r1 <= 0, where s/sqrt(n) is conservative).
double ar1_stderr_factor(double r1);

}  // namespace kickgas
