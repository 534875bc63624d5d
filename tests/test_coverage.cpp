// Do the error bars mean what they say? (ctest label "physics"; BatchCheck.* and CoverageFast.*
// also run in CI, label "fast").
//
// BatchCheck: the batch-correlation verdict (src/diagnose_batches.cpp) on synthetic series whose
// correlation is known. Coverage: many independent short runs of the energy balance, whose
// expectation is exactly 1, and how often the reported error bar covers it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "kickgas/batch_correlation.hpp"
#include "kickgas/results.hpp"
#include "kickgas/rng.hpp"
#include "kickgas/run.hpp"
#include "kickgas/verdicts.hpp"

using namespace kickgas;

namespace {

// One synthetic point: R replicas of n batches of an AR(1) series x_{i+1} = rho x_i + e_i (stationary
// start), so that rho = 0 is white noise. Every replica has its own random stream.
PointResult synthetic_point(int R, int n, double rho, std::uint64_t seed, const std::string& name = "x") {
  PointResult p;
  for (int r = 0; r < R; ++r) {
    RandomStream rng(StreamKey{seed, 0, static_cast<std::uint32_t>(r)}, StreamPurpose::InitialVelocities);
    std::vector<double> x(n);
    double v = rng.normal() / std::sqrt(1.0 - rho * rho);
    for (int i = 0; i < n; ++i) {
      x[i] = 1.0 + v;
      v = rho * v + rng.normal();
    }
    ReplicaRow row;
    row.replica = r;
    row.outcome.report.series[name] = x;
    p.replicas.push_back(row);
  }
  merge_replicas(p);
  return p;
}

const Verdict* verdict_of(const Verdicts& v, const std::string& name) {
  auto it = v.find(name);
  return it == v.end() ? nullptr : &it->second;
}

}  // namespace

TEST(BatchCheck, StronglyCorrelatedBatchesAreFlaggedWithTheirFactor) {
  // rho = 0.8: the true factor sqrt((1 + rho)/(1 - rho)) = 3; r1's SE over 4 x 63 pairs is 0.063.
  const PointResult p = synthetic_point(4, 64, 0.8, 11);
  Verdicts out;
  diagnose_batches(p, out);
  const Verdict* v = verdict_of(out, "x");
  ASSERT_NE(v, nullptr);
  EXPECT_EQ(v->status, "correlated");
  EXPECT_FALSE(v->stderr_meaningful);
  EXPECT_NE(v->reason.find("over 252 pairs of consecutive batches in 4 replica(s)"), std::string::npos) << v->reason;
  EXPECT_NE(v->reason.find("too small by about x"), std::string::npos) << v->reason;
  // The factor it states is that of the measured r1, which lies within 3 SE (0.19) of 0.8.
  std::vector<std::vector<double>> sequences;
  for (const auto& row : p.replicas) sequences.push_back(row.outcome.report.series.at("x"));
  const BatchCorrelation c = batch_correlation(sequences);
  EXPECT_NEAR(c.r1, 0.8, 3.0 * c.r1_stderr);
  EXPECT_EQ(c.pairs, 252u);
  EXPECT_GT(ar1_stderr_factor(c.r1), 2.0);
}

TEST(BatchCheck, WeakButSignificantCorrelationKeepsTheErrorBar) {
  // rho = 0.05 over 100 x 100 pairs (r1's SE 0.01): significant, but a factor of about 1.05.
  Verdicts out;
  diagnose_batches(synthetic_point(100, 101, 0.05, 13), out);
  const Verdict* v = verdict_of(out, "x");
  ASSERT_NE(v, nullptr);
  EXPECT_EQ(v->status, "weakly correlated");
  EXPECT_TRUE(v->stderr_meaningful);
  EXPECT_NE(v->reason.find("too small by about x1.0"), std::string::npos) << v->reason;
}

TEST(BatchCheck, WhiteNoiseIsNotFlagged) {
  // Independent batches: flagged with probability 0.13 % each; over 2000 points at most a few.
  int flagged = 0;
  for (std::uint64_t seed = 1; seed <= 2000; ++seed) {
    Verdicts out;
    diagnose_batches(synthetic_point(2, 32, 0.0, seed), out);
    if (verdict_of(out, "x") != nullptr) ++flagged;
  }
  // Binomial(2000, 0.0013): mean 2.7, P(> 10) < 1e-4.
  EXPECT_LE(flagged, 10);
  Verdicts out;
  diagnose_batches(synthetic_point(2, 32, 0.0, 1), out);
  EXPECT_EQ(verdict_of(out, "x"), nullptr);
}

TEST(BatchCheck, TooFewBatchesSaySoAndKeepTheErrorBar) {
  Verdicts out;
  diagnose_batches(synthetic_point(1, 16, 0.8, 3), out);  // 15 pairs, even though correlated
  const Verdict* v = verdict_of(out, "x");
  ASSERT_NE(v, nullptr);
  EXPECT_EQ(v->status, "unchecked");
  EXPECT_TRUE(v->stderr_meaningful);
  EXPECT_NE(v->reason.find("15 pairs of consecutive batches in 1 replica(s) (fewer than 30)"), std::string::npos) << v->reason;
  Verdicts one_batch_each;
  diagnose_batches(synthetic_point(3, 1, 0.0, 3), one_batch_each);
  ASSERT_NE(verdict_of(one_batch_each, "x"), nullptr);
  EXPECT_EQ(verdict_of(one_batch_each, "x")->status, "unchecked");
  EXPECT_NE(verdict_of(one_batch_each, "x")->reason.find("no replica has two batches"), std::string::npos);
}

TEST(BatchCheck, ConstantSeriesAreLeftAlone) {
  PointResult p = synthetic_point(1, 16, 0.0, 5, "T");
  p.replicas[0].outcome.report.series["T"] = std::vector<double>(16, 1.0);  // elastic T: exact
  merge_replicas(p);
  Verdicts out;
  diagnose_batches(p, out);
  EXPECT_TRUE(out.empty());
}

TEST(BatchCheck, SlowModeAcrossReplicasIsCaughtThroughTheGrandMean) {
  // Each replica sits at its own offset (a mode slower than the replica) over white noise: within
  // a replica the batches look independent around the replica's mean, but not around the point's.
  PointResult p = synthetic_point(8, 8, 0.0, 21);
  for (std::size_t r = 0; r < p.replicas.size(); ++r)
    for (double& x : p.replicas[r].outcome.report.series["x"]) x += (r % 2 ? 2.0 : -2.0);
  merge_replicas(p);
  Verdicts out;
  diagnose_batches(p, out);
  ASSERT_NE(verdict_of(out, "x"), nullptr);
  EXPECT_EQ(verdict_of(out, "x")->status, "correlated");
}

namespace {

// Independent short driven runs (one replica each, replica index k of one seed): disks at
// phi = 0.2, alpha = 0.7, K = 10, 20 collisions per particle of equilibration, then 32 batches.
struct CoverageCount {
  int runs = 0, within_1 = 0, within_2 = 0, flagged = 0;
  double sum = 0.0, sum_sq = 0.0;
  double se_sq = 0.0;  // sum of the reported SE^2
  PointResult pooled;  // every run as one replica of one point
  double mean() const { return sum / runs; }
  double scatter() const { return std::sqrt(sum_sq / runs - mean() * mean()); }  // of the run means
};

constexpr int kCoverageBatches = 32;

CoverageCount coverage(int runs, int N, double batch_collisions_per_particle, std::uint64_t seed) {
  ModelParams m;
  m.N = N;
  m.phi = 0.2;
  m.alpha = 0.7;
  m.kicks_per_collision = 10.0;
  RunControl c;
  c.equilibration = 20.0;
  c.batches = kCoverageBatches;
  c.production = batch_collisions_per_particle * kCoverageBatches;
  CoverageCount n;
  n.pooled.model = m;
  n.pooled.units = derive_units(m);
  for (int k = 0; k < runs; ++k) {
    PointResult p;
    p.model = m;
    p.units = n.pooled.units;
    p.replicas.push_back({k, 0, run_replica(m, c, StreamKey{seed, 0, static_cast<std::uint32_t>(k)})});
    EXPECT_FALSE(p.replicas[0].outcome.failed) << p.replicas[0].outcome.error;
    merge_replicas(p);
    const Estimate e = point_estimates(p).at("energy_balance");
    const Verdicts v = point_verdicts(p);
    if (auto it = v.find("energy_balance"); it != v.end() && !it->second.stderr_meaningful) ++n.flagged;
    const double z = std::abs(e.mean - 1.0) / e.stderr_of_mean;
    ++n.runs;
    n.within_1 += z < 1.0;
    n.within_2 += z < 2.0;
    n.sum += e.mean;
    n.sum_sq += e.mean * e.mean;
    n.se_sq += e.stderr_of_mean * e.stderr_of_mean;
    ReplicaRow row;  // thermo's series only: the pooled point needs no histograms
    row.replica = k;
    row.outcome.report.series = p.replicas[0].outcome.report.series;
    n.pooled.replicas.push_back(std::move(row));
  }
  merge_replicas(n.pooled);
  std::vector<std::vector<double>> sequences;
  for (const auto& row : n.pooled.replicas) sequences.push_back(row.outcome.report.series.at("energy_balance"));
  const BatchCorrelation r = batch_correlation(sequences);
  std::printf("energy_balance, N = %d, %d runs of %d batches of %g collisions per particle: within 1 SE %.1f %%, "
              "within 2 SE %.1f %%; mean of the run means %.5f +- %.5f; %d runs flagged correlated; scatter of the "
              "run means / rms SE %.3f; lag-1 autocorrelation pooled over the runs %.3f +- %.3f\n",
              N, n.runs, kCoverageBatches, batch_collisions_per_particle, 100.0 * n.within_1 / n.runs,
              100.0 * n.within_2 / n.runs, n.mean(), n.scatter() / std::sqrt(n.runs - 1.0), n.flagged,
              n.scatter() / std::sqrt(n.se_sq / n.runs), r.r1, r.r1_stderr);
  return n;
}

// The bands of the issue (62-74 % within 1 SE, 93-97 % within 2 SE), widened where fewer runs
// make the coverage itself scatter more: each band reaches at least 3 binomial standard errors
// of the expected coverage. For the mean of 32 independent normal batches, (mean - 1)/SE is
// Student t with 31 degrees of freedom: the expected coverages are 67.5 % and 94.6 % (normal:
// 68.3 %, 95.4 %). At 1000 runs that is the bands but 92.5 % below the second; at 200
// runs (binomial SE 3.3 % and 1.6 %) 57.6-77.4 % and 89.8-99.4 %.
void expect_coverage(const CoverageCount& n) {
  const double f1 = static_cast<double>(n.within_1) / n.runs, f2 = static_cast<double>(n.within_2) / n.runs;
  auto band = [&](double expected, double lo, double hi) {
    const double reach = 3.0 * std::sqrt(expected * (1.0 - expected) / n.runs);
    return std::pair{std::min(lo, expected - reach), std::max(hi, expected + reach)};
  };
  const auto [lo1, hi1] = band(0.675, 0.62, 0.74);
  const auto [lo2, hi2] = band(0.946, 0.93, 0.97);
  EXPECT_GE(f1, lo1);
  EXPECT_LE(f1, hi1);
  EXPECT_GE(f2, lo2);
  EXPECT_LE(f2, hi2);
  // The bias of the energy balance, O(1/collisions per batch) from batches that end at a collision
  // count (+0.0015 +- 0.0004 over the 1000 runs, 800 collisions per batch), is below a fifth of one
  // run's error bar, so it moves the coverage by less than 1.5 %.
  EXPECT_LT(std::abs(n.mean() - 1.0), 0.2 * std::sqrt(n.se_sq / n.runs));
  // The check on each run (31 pairs) flags at most a few of them.
  EXPECT_LE(n.flagged, n.runs / 20);
  // The pooled runs (31 pairs each) show at most a weak correlation, not one that matters.
  Verdicts v;
  diagnose_batches(n.pooled, v);
  EXPECT_TRUE(v.count("energy_balance") == 0 || v["energy_balance"].stderr_meaningful) << v["energy_balance"].reason;
}

}  // namespace

// Batches of 16 collisions per particle, N = 50 (about 6 s of CPU for 200 runs).
TEST(CoverageFast, EnergyBalanceOver200Runs) { expect_coverage(coverage(200, 50, 16.0, 4242)); }

TEST(Coverage, EnergyBalanceOver1000Runs) { expect_coverage(coverage(1000, 50, 16.0, 4243)); }

// Batches of 4 collisions per particle (N = 100) are too short: the energy relaxes over about half
// a collision per particle, the batch means are correlated (r1 = 0.08-0.11 +- 0.018 over 100
// runs, seeds 4244-4248), the error bar of each run is too small (the run means scatter 1.00-1.16
// times the rms error bar) and the coverage falls below the bands (61 % and 89 % at seed 4245).
// One run's 31 pairs cannot see it (r1's SE 0.18); the pooled runs can. Whether the factor
// reaches kMaterialStderrFactor (1.1), "correlated" rather than "weakly correlated", depends on
// the seed (the scatter ratio has an SE of about 7 % itself), so the test asserts the correlation
// (r1 beyond 4 of its SE; above 4.5 for all five seeds) and either status.
TEST(CoverageFast, ShortBatchesAreCorrelatedAndThePooledCheckSaysSo) {
  const CoverageCount n = coverage(100, 100, 4.0, 4244);
  std::vector<std::vector<double>> sequences;
  for (const auto& row : n.pooled.replicas) sequences.push_back(row.outcome.report.series.at("energy_balance"));
  const BatchCorrelation r = batch_correlation(sequences);
  EXPECT_GT(r.r1, 4.0 * r.r1_stderr);
  Verdicts v;
  diagnose_batches(n.pooled, v);
  ASSERT_EQ(v.count("energy_balance"), 1u);
  const std::string& status = v["energy_balance"].status;
  EXPECT_TRUE(status == "correlated" || status == "weakly correlated") << status;
  EXPECT_NE(v["energy_balance"].reason.find("r1 = "), std::string::npos) << v["energy_balance"].reason;
}
