#pragma once
// Shared by the physics validation tests (test_physics_driven.cpp, test_physics_3d.cpp): one
// replica of a point, its estimates, and the statistical assertion every comparison uses.
//
// A statistical comparison passes when |mean - expected| <= n SE (n stated at each call), SE the
// standard error of the batch means (statistics.hpp), and the SE is below a cap, so that the test
// can fail: without the cap a noisy run would pass anything.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "kickgas/results.hpp"
#include "kickgas/run.hpp"

namespace kickgas::physics_test {

struct Point {
  int dim = 2;
  double alpha = 1.0, phi = 0.2;
  int N = 1000;
  double K = 10.0;               // kicks per Enskog mean free time
  double equilibration = 30.0;   // collisions per particle
  double production = 200.0;     // collisions per particle
  int batches = 20;
  std::uint64_t seed = 1;
  std::vector<std::string> observables;
};

struct Measured {
  Report report;
  std::map<std::string, Estimate> est;
};

inline Measured measure(const Point& pt) {
  ModelParams m;
  m.dim = pt.dim;
  m.N = pt.N;
  m.phi = pt.phi;
  m.alpha = pt.alpha;
  m.kicks_per_collision = pt.K;
  RunControl c;
  c.equilibration = pt.equilibration;
  c.production = pt.production;
  c.batches = pt.batches;
  c.observables = pt.observables;
  PointResult p;
  p.model = m;
  p.units = derive_units(m);
  p.replicas.push_back({0, 0, run_replica(m, c, StreamKey{pt.seed, 0, 0})});
  EXPECT_FALSE(p.replicas[0].outcome.failed) << p.replicas[0].outcome.error;
  merge_replicas(p);
  return {p.merged, point_estimates(p)};
}

inline const Estimate& get(const Measured& r, const std::string& name) {
  static const Estimate missing;
  auto it = r.est.find(name);
  EXPECT_TRUE(it != r.est.end()) << "no series " << name;
  return it == r.est.end() ? missing : it->second;
}

inline void print(const std::string& what, const Estimate& e, double expected) {
  std::printf("  %-26s %11.6f +- %.2e   reference %11.6f   (%+.1f SE)\n", what.c_str(), e.mean,
              e.stderr_of_mean, expected, (e.mean - expected) / e.stderr_of_mean);
}

// |mean - expected| <= n_se SE and SE < max_se.
inline void expect_within(const Estimate& e, double expected, double n_se, double max_se,
                          const std::string& what) {
  ASSERT_TRUE(std::isfinite(e.stderr_of_mean)) << what;
  print(what, e, expected);
  EXPECT_NEAR(e.mean, expected, n_se * e.stderr_of_mean) << what;
  EXPECT_LT(e.stderr_of_mean, max_se) << what << ": the error bar is too large for the test to fail";
}
inline void expect_within(const Measured& r, const std::string& name, double expected, double n_se,
                          double max_se) {
  expect_within(get(r, name), expected, n_se, max_se, name);
}

// a - b > n_se combined SE (independent estimates), both SE below max_se.
inline void expect_greater(const Estimate& a, const Estimate& b, double n_se, double max_se,
                           const std::string& what) {
  const double se = std::hypot(a.stderr_of_mean, b.stderr_of_mean);
  std::printf("  %-26s %11.6f > %11.6f   difference %+.1f SE\n", what.c_str(), a.mean, b.mean,
              (a.mean - b.mean) / se);
  EXPECT_GT(a.mean - b.mean, n_se * se) << what;
  EXPECT_LT(a.stderr_of_mean, max_se) << what;
  EXPECT_LT(b.stderr_of_mean, max_se) << what;
}

}  // namespace kickgas::physics_test
