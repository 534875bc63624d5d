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
  // correlated batches (which the factor below handles): heavy tails (1/v12 and 1/|g.n| moments
  // at small alpha), no contact plateau. They cannot be compared by their error bars.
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
  // The 1/v12 moments B_0_m, b_0_m are heavy-tailed where clusters make collisions at tiny
  // relative speed common (alpha < 0.1: between independent runs of one engine they differ by
  // several of their error bars); the verdicts test the tail of |g.n| only, so they are set
  // aside here by name.
  if (m.alpha < 0.1)
    for (const auto& [name, e] : result.measured.est)
      if (name.rfind("B_0_", 0) == 0 || name.rfind("b_0_", 0) == 0)
        result.unreliable.emplace(name, "1/v12 moment at alpha < 0.1: heavy-tailed");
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

// Every batch series of the two engines (apart from the machine's figures and those whose error
// bar either engine's verdicts call not meaningful, see EngineMeasurement) agrees within n_se
// combined standard errors (seeds 11 and 12); the main ones with a cap on the error bar, so that
// the comparison can fail.
inline void expect_same_statistics(EngineKind reference, EngineKind tested, const char* tested_name,
                                   const ModelParams& m, const Plan& plan, double n_se) {
  const EngineMeasurement ma = measure(reference, m, plan, 11);
  const EngineMeasurement mb = measure(tested, m, plan, 12);
  const Measured& a = ma.measured;
  const Measured& b = mb.measured;
  std::printf("  alpha=%.2f phi=%.2f K=%g d=%d N=%d\n", m.alpha, m.phi, m.kicks_per_collision, m.dim, m.N);
  int compared = 0;
  for (const auto& [name, e] : a.est) {
    if (name == "collisions_per_second" || name == "ns_per_particle_kick") continue;
    if (ma.unreliable.count(name) || mb.unreliable.count(name)) {
      std::printf("    %-28s not compared: %s\n", name.c_str(),
                  (ma.unreliable.count(name) ? ma.unreliable.at(name) : mb.unreliable.at(name)).c_str());
      continue;
    }
    const auto it = b.est.find(name);
    ASSERT_TRUE(it != b.est.end()) << name;
    const Estimate& n = it->second;
    if (!std::isfinite(e.stderr_of_mean) || !std::isfinite(n.stderr_of_mean)) continue;
    const double se = std::hypot(e.stderr_of_mean, n.stderr_of_mean);
    if (se == 0.0) {
      EXPECT_EQ(e.mean, n.mean) << name;
      continue;
    }
    std::printf("    %-28s explicit %11.6f  %s %11.6f  (%+.1f SE)\n", name.c_str(), e.mean, tested_name, n.mean,
                (n.mean - e.mean) / se);
    EXPECT_LE(std::abs(n.mean - e.mean), n_se * se) << name;
    ++compared;
  }
  EXPECT_GT(compared, 5);
  for (const char* name : {"T", "omega", "Z", "energy_balance", "R1"}) {
    const double se = std::hypot(a.est.at(name).stderr_of_mean, b.est.at(name).stderr_of_mean);
    EXPECT_LT(se, 0.05 * std::max(1.0, std::abs(a.est.at(name).mean))) << name;
  }
}

}  // namespace kickgas::engine_comparison
