#pragma once
// Mean and standard error of a series of independent batch (or replica) values, and the sums
// they come from. Every floating-point sum is exact, rounded once (exact_sum.hpp), so the
// statistics of a point do not depend on the order of its batches or on how its replicas were
// spread over ranks: the ensemble reduction adds up these sums across ranks (src/results.cpp).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "kickgas/bytes.hpp"
#include "kickgas/exact_sum.hpp"

namespace kickgas {

struct Estimate {
  double mean = std::numeric_limits<double>::quiet_NaN();
  double stderr_of_mean = std::numeric_limits<double>::quiet_NaN();  // NaN with fewer than 2 values
  std::size_t samples = 0;
};

// stderr = sample standard deviation / sqrt(n): valid when the values are independent, which
// batches much longer than the correlation time are (docs/observables.md, "Error bars").
// mean = sum / n and ss = sum (x - mean)^2, each sum exact and rounded once.
inline Estimate estimate_from_sums(std::size_t n, double sum, double ss) {
  Estimate e;
  e.samples = n;
  if (n == 0) return e;
  e.mean = sum / static_cast<double>(n);
  if (n >= 2) e.stderr_of_mean = std::sqrt(ss / static_cast<double>(n - 1) / static_cast<double>(n));
  return e;
}

inline Estimate estimate(const std::vector<double>& values) {
  const double sum = exact_sum(values);
  const double mean = values.empty() ? 0.0 : sum / static_cast<double>(values.size());
  ExactSum ss;
  for (double v : values) ss.add((v - mean) * (v - mean));
  return estimate_from_sums(values.size(), sum, ss.value());
}

// The sums behind one series' statistics over the replicas of a point, one sequence (a replica's
// batch values, in batch order) at a time, in two passes: the first gives the grand mean m and
// the mean of the replica means mm, which the second needs for the squares about them. Merging
// two instances equals adding their sequences to one.
struct SeriesSums {
  // First pass.
  std::uint64_t values = 0;     // batches of all sequences
  std::uint64_t pairs = 0;      // pairs of consecutive batches within a sequence
  std::uint64_t sequences = 0;
  std::uint64_t shortest = std::numeric_limits<std::uint64_t>::max(), longest = 0;
  bool all_finite = true;
  ExactSum sum;           // of the values
  ExactSum replica_means;  // of each sequence's mean (its exact sum / length)
  // Second pass.
  ExactSum squares;              // sum (x - m)^2
  ExactSum lag1;                 // sum over pairs (x_i - m)(x_{i+1} - m)
  ExactSum replica_mean_squares;  // sum over sequences (mean - mm)^2

  void add_first(const std::vector<double>& s) {
    values += s.size();
    if (s.size() >= 2) pairs += s.size() - 1;
    ++sequences;
    shortest = std::min<std::uint64_t>(shortest, s.size());
    longest = std::max<std::uint64_t>(longest, s.size());
    for (double x : s) {
      all_finite = all_finite && std::isfinite(x);
      sum.add(x);
    }
    if (!s.empty()) replica_means.add(sequence_mean(s));
  }
  // m = mean(), mm = mean_of_replica_means() of the first pass over all sequences.
  void add_second(const std::vector<double>& s, double m, double mm) {
    for (std::size_t i = 0; i < s.size(); ++i) {
      squares.add((s[i] - m) * (s[i] - m));
      if (i + 1 < s.size()) lag1.add((s[i] - m) * (s[i + 1] - m));
    }
    if (!s.empty()) {
      const double d = sequence_mean(s) - mm;
      replica_mean_squares.add(d * d);
    }
  }
  double mean() const { return values == 0 ? 0.0 : sum.value() / static_cast<double>(values); }
  double mean_of_replica_means() const {
    return sequences == 0 ? 0.0 : replica_means.value() / static_cast<double>(sequences);
  }

  void merge_first(const SeriesSums& o) {
    values += o.values;
    pairs += o.pairs;
    sequences += o.sequences;
    shortest = std::min(shortest, o.shortest);
    longest = std::max(longest, o.longest);
    all_finite = all_finite && o.all_finite;
    sum.merge(o.sum);
    replica_means.merge(o.replica_means);
  }
  void merge_second(const SeriesSums& o) {
    squares.merge(o.squares);
    lag1.merge(o.lag1);
    replica_mean_squares.merge(o.replica_mean_squares);
  }
  void save_first(ByteWriter& w) const {
    w.put(values);
    w.put(pairs);
    w.put(sequences);
    w.put(shortest);
    w.put(longest);
    w.put<std::uint8_t>(all_finite ? 1 : 0);
    sum.save(w);
    replica_means.save(w);
  }
  void load_first(ByteReader& r) {
    values = r.get<std::uint64_t>();
    pairs = r.get<std::uint64_t>();
    sequences = r.get<std::uint64_t>();
    shortest = r.get<std::uint64_t>();
    longest = r.get<std::uint64_t>();
    all_finite = r.get<std::uint8_t>() != 0;
    sum.load(r);
    replica_means.load(r);
  }
  void save_second(ByteWriter& w) const {
    squares.save(w);
    lag1.save(w);
    replica_mean_squares.save(w);
  }
  void load_second(ByteReader& r) {
    squares.load(r);
    lag1.load(r);
    replica_mean_squares.load(r);
  }

  Estimate estimate() const { return estimate_from_sums(values, sum.value(), squares.value()); }

 private:
  static double sequence_mean(const std::vector<double>& s) { return exact_sum(s) / static_cast<double>(s.size()); }
};

}  // namespace kickgas
