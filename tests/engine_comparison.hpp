#pragma once
// Shared by the engine validation tests (test_noise_path.cpp, test_bridge.cpp): the statistics of
// one point from two engines, independent seeds, compared observable by observable.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "kickgas/batch_correlation.hpp"
#include "kickgas/verdicts.hpp"
#include "physics_support.hpp"

namespace kickgas::engine_comparison {

using physics_test::Measured;

inline ModelParams model(int dim, int N, double phi, double alpha, double K) {
  ModelParams m;
  m.dim = dim;
  m.N = N;
  m.phi = phi;
  m.alpha = alpha;
  m.kicks_per_collision = K;
  return m;
}

struct Plan {
  int replicas = 8;
  double equilibration = 20.0;  // collisions per particle (at alpha < 0.1: at least 60, below)
  double production = 25.0;
  int batches = 5;
  std::vector<std::string> observables = {"recollisions", "moments"};
};

// `plan.replicas` independent replicas (stream keys seed, 0, r) of one point. Each statistic's
// error bar is the batch one, enlarged where its batch means are correlated by the factor the
// "correlated" verdict reports (src/diagnose_batches.cpp: AR(1) from the pooled lag-1
// autocorrelation, or the scatter of the replica means with 8 replicas or more, whichever is
// larger): at alpha = 0 the temperature's batch means of 10 collisions per particle have
// r1 = 0.7, and the plain batch error bar is 2.5 times too small. At alpha < 0.1 (with the
// rotation guard, which alpha = 0 needs against collapse) the temperature relaxes over about 30
// collisions per particle, so the equilibration is at least 60.
struct EngineMeasurement {
  Measured measured;
  // Statistics whose error bar the verdicts call not meaningful for a reason other than
  // correlated batches (which the factor below handles): heavy tails (the 1/|g.n| moments, and the
  // 1/v12 moments B_0_m where clusters at small alpha fill the density of v12 near 0), no contact
  // plateau. They cannot be compared by their error bars.
  std::map<std::string, std::string> unreliable;
};

inline EngineMeasurement measure(EngineKind engine, const ModelParams& m, const Plan& plan, std::uint64_t seed) {
  RunControl c;
  c.equilibration = m.alpha < 0.1 ? std::max(plan.equilibration, 60.0) : plan.equilibration;
  c.production = plan.production;
  c.batches = plan.batches;
  c.engine = engine;
  c.observables = plan.observables;
  if (m.alpha < 0.1) c.guard.kind = GuardKind::Rotation;
  PointResult p;
  p.model = m;
  p.units = derive_units(m);
  for (int r = 0; r < plan.replicas; ++r) {
    p.replicas.push_back({r, 0, run_replica(m, c, StreamKey{seed, 0, static_cast<std::uint32_t>(r)})});
    EXPECT_FALSE(p.replicas.back().outcome.failed) << p.replicas.back().outcome.error;
  }
  merge_replicas(p);
  EngineMeasurement result{{p.merged, point_estimates(p)}, {}};
  for (const auto& [name, v] : diagnose(p)) {
    if (v.stderr_meaningful) continue;
    std::istringstream parts(v.status);
    for (std::string part; std::getline(parts, part, ';');) {
      part.erase(0, part.find_first_not_of(' '));
      if (part != "correlated") result.unreliable[name] = v.status;
    }
  }
  Measured& out = result.measured;
  for (auto& [name, e] : out.est) {
    const auto s = p.statistics.find(name);
    if (s == p.statistics.end()) continue;
    const BatchCorrelation& bc = s->second.correlation;
    if (!bc.testable || bc.pairs < kMinBatchPairs || !(bc.r1 > kCorrelationSigmas * bc.r1_stderr)) continue;
    double factor = ar1_stderr_factor(bc.r1);
    if (std::isfinite(s->second.scatter_ratio)) factor = std::max(factor, s->second.scatter_ratio);
    e.stderr_of_mean *= std::max(1.0, factor);
  }
  return result;
}

// The statistics of a and b that differ by more than n_se combined standard errors, among
// `names` (all of a's when empty), skipping the machine's figures and those whose error bar either
// side's verdicts call not meaningful (see EngineMeasurement). Prints each comparison.
struct Comparison {
  int compared = 0;
  std::vector<std::string> differing;
};
inline Comparison compare(const EngineMeasurement& ma, const EngineMeasurement& mb, const char* tested_name,
                          double n_se, const std::set<std::string>& names = {}) {
  Comparison out;
  for (const auto& [name, e] : ma.measured.est) {
    if (name == "collisions_per_second" || name == "ns_per_particle_kick") continue;
    if (!names.empty() && !names.count(name)) continue;
    if (ma.unreliable.count(name) || mb.unreliable.count(name)) {
      std::printf("    %-28s not compared: %s\n", name.c_str(),
                  (ma.unreliable.count(name) ? ma.unreliable.at(name) : mb.unreliable.at(name)).c_str());
      continue;
    }
    const auto it = mb.measured.est.find(name);
    EXPECT_TRUE(it != mb.measured.est.end()) << name;
    if (it == mb.measured.est.end()) continue;
    const Estimate& n = it->second;
    if (!std::isfinite(e.stderr_of_mean) || !std::isfinite(n.stderr_of_mean)) continue;
    const double se = std::hypot(e.stderr_of_mean, n.stderr_of_mean);
    ++out.compared;
    if (se == 0.0) {
      if (e.mean != n.mean) out.differing.push_back(name);
      continue;
    }
    std::printf("    %-28s explicit %11.6f  %s %11.6f  (%+.1f SE)\n", name.c_str(), e.mean, tested_name, n.mean,
                (n.mean - e.mean) / se);
    if (std::abs(n.mean - e.mean) > n_se * se) out.differing.push_back(name);
  }
  return out;
}

// Every batch series of the two engines agrees within n_se combined standard errors, in two
// stages. Stage 1 compares all of them (seeds 11 and 12, plan.replicas each). A point has some
// 80 statistics, so identical engines would put about 0.2 of them beyond 3 SE (0.27 % each;
// their correlation does not change that expectation), and a grid of 12 points two or three:
// a single stage cannot hold its false-alarm rate. So each statistic beyond n_se in stage 1 is
// measured again from fresh seeds (13 and 14) with twice the replicas, and fails only if it is
// beyond n_se there too. For identical engines and exact error bars that happens with
// probability 0.27 %^2 per statistic (1e-5 per point); a real difference of 3 stage-1 standard
// errors is 4.2 of stage 2's and fails it 9 times in 10. (With 8 replicas, stage 1 is beyond
// 3 SE more often than 0.27 %, in clumps: one replica's excursion moves every statistic that
// follows the collision frequency; docs/performance.md, "The grids".) The main statistics also have a cap on their error bar, so that the
// comparison can fail (checked in both stages, below).
inline void expect_same_statistics(EngineKind reference, EngineKind tested, const char* tested_name,
                                   const ModelParams& m, const Plan& plan, double n_se) {
  const EngineMeasurement ma = measure(reference, m, plan, 11);
  const EngineMeasurement mb = measure(tested, m, plan, 12);
  std::printf("  alpha=%.2f phi=%.2f K=%g d=%d N=%d, stage 1: %d replicas each\n", m.alpha, m.phi,
              m.kicks_per_collision, m.dim, m.N, plan.replicas);
  const Comparison first = compare(ma, mb, tested_name, n_se);
  EXPECT_GT(first.compared, 5);
  // The main statistics' error bars must be small enough for the comparison to fail: at most 5 %
  // of the value. A slow statistic's error bar carries the AR(1) factor of its batch means'
  // lag-1 autocorrelation r1, estimated from a few batches per replica (+- 0.18 at alpha = 0), and
  // sqrt((1 + r1) / (1 - r1)) explodes as the estimate nears 1 (r1 = 0.98 +- 0.18 gave x9.6 for T
  // where 0.7 gives x2.4). So a bar over the cap in stage 1 is measured again in stage 2, and the
  // cap must hold there, on twice the data.
  const auto too_wide = [](const EngineMeasurement& a, const EngineMeasurement& b) {
    std::vector<std::string> out;
    for (const char* name : {"T", "omega", "Z", "energy_balance", "R1"}) {
      const double se = std::hypot(a.measured.est.at(name).stderr_of_mean, b.measured.est.at(name).stderr_of_mean);
      if (!(se < 0.05 * std::max(1.0, std::abs(a.measured.est.at(name).mean)))) out.push_back(name);
    }
    return out;
  };
  const std::vector<std::string> wide = too_wide(ma, mb);
  if (first.differing.empty() && wide.empty()) return;
  Plan again = plan;
  again.replicas = 2 * plan.replicas;
  std::printf("  stage 2 (%zu beyond %.0f SE, %zu error bars over 5 %% in stage 1): %d replicas each, seeds 13 and 14\n",
              first.differing.size(), n_se, wide.size(), again.replicas);
  const std::set<std::string> suspects(first.differing.begin(), first.differing.end());
  const EngineMeasurement ra = measure(reference, m, again, 13);
  const EngineMeasurement rb = measure(tested, m, again, 14);
  for (const std::string& name : too_wide(ra, rb))
    ADD_FAILURE() << name << ": combined error bar over 5 % of the value in both stages (the comparison could not fail)";
  if (suspects.empty()) return;
  const Comparison second = compare(ra, rb, tested_name, n_se, suspects);
  // A suspect that stage 2's verdicts, from twice the data, call not meaningful (a 1/|g.n| average
  // whose density near 0 is then shown to fall below linear, say) had no standard error in stage 1
  // either: it is set aside as stage 1 would have done (printed as "not compared" above).
  for (const std::string& name : second.differing)
    ADD_FAILURE() << name << ": beyond " << n_se << " combined SE in both stages";
}

}  // namespace kickgas::engine_comparison
