// Physics validation (ctest label "physics"): kickgas against the hard-disk equation of state,
// Enskog theory and the exact steady-state energy balance. Fixed seeds; every tolerance is a
// stated number of standard errors measured by the run itself (batch means).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "kickgas/results.hpp"
#include "kickgas/run.hpp"
#include "kickgas/theory.hpp"

using namespace kickgas;

namespace {

std::map<std::string, Estimate> run_point(double alpha, double phi, int N, double production,
                                          std::uint64_t seed) {
  ModelParams m;
  m.N = N;
  m.phi = phi;
  m.alpha = alpha;
  m.kicks_per_collision = 10.0;
  RunControl c;
  c.equilibration = 30.0;
  c.production = production;
  c.batches = 20;
  PointResult p;
  p.model = m;
  p.units = derive_units(m);
  p.replicas.push_back({0, 0, run_replica(m, c, StreamKey{seed, 0, 0})});
  EXPECT_FALSE(p.replicas[0].outcome.failed) << p.replicas[0].outcome.error;
  merge_replicas(p);
  return point_estimates(p);
}

void expect_within(const Estimate& e, double expected, double n_sigma, const char* what) {
  ASSERT_TRUE(std::isfinite(e.stderr_of_mean)) << what;
  EXPECT_NEAR(e.mean, expected, n_sigma * e.stderr_of_mean)
      << what << ": " << e.mean << " +- " << e.stderr_of_mean << " vs " << expected;
  // The test must be able to fail: the error bar is small against the effect being tested.
  EXPECT_LT(e.stderr_of_mean, 0.02 * std::abs(expected)) << what;
}

}  // namespace

// Elastic hard disks: Z = p/nT against Henderson's equation of state (which is Enskog with the
// Verlet-Levesque chi_E, eq. pressmc at alpha = 1), and the collision frequency against Enskog
// at the measured temperature, eq. omega-Ensk: omega / omega_E(T) = g(sigma)/chi_E = (Z-1)/(Z_E-1).
// Tolerance: 3 standard errors of the batch means.
class ElasticDisks : public ::testing::TestWithParam<double> {};

TEST_P(ElasticDisks, EquationOfStateAndCollisionFrequency) {
  const double phi = GetParam();
  const auto est = run_point(1.0, phi, 1000, 1500.0, 7);
  const double Z_ref = theory::Z_elastic_reference(phi, 2);
  expect_within(est.at("Z"), Z_ref, 3.0, "Z");
  expect_within(est.at("omega_over_omegaE_T"), 1.0, 3.0, "omega/omega_E(T)");
  EXPECT_EQ(est.count("T_over_TE"), 0u);
  EXPECT_EQ(est.count("energy_balance"), 0u);
  EXPECT_NEAR(est.at("T").mean, 1.0, 1e-9);  // elastic: temperature conserved exactly
}

INSTANTIATE_TEST_SUITE_P(Physics, ElasticDisks, ::testing::Values(0.05, 0.2));

// Driven alpha = 0.5, phi = 0.2: collisional dissipation equals the injected power in the steady
// state (eq. gammadef, B33 = 1). Tolerance: 3 standard errors of the batch means.
TEST(DrivenDisks, EnergyBalanceIsOne) {
  const auto est = run_point(0.5, 0.2, 1000, 1000.0, 3);
  expect_within(est.at("energy_balance"), 1.0, 3.0, "energy_balance");
  // T/T_E is near 1 (paper, Fig. 1: slightly above 1) - a sanity bound, not the test.
  EXPECT_GT(est.at("T_over_TE").mean, 0.9);
  EXPECT_LT(est.at("T_over_TE").mean, 1.3);
}

// The CI subset (label "fast"): short runs of the same comparisons, with the wider error bars a
// short run has and caps to match. Elastic phi = 0.2, N = 500, 5 * 10^5 collisions (seed 17):
// Z against Henderson (1.57031) and omega/omega_E(T) against 1, 3 SE each; at 1.5 * 10^5
// collisions the SE were 0.0019 and 0.0022, measured below.
TEST(FastPhysics, ElasticEquationOfState) {
  ModelParams m;
  m.N = 500;
  m.phi = 0.2;
  m.alpha = 1.0;
  RunControl c;
  c.equilibration = 20.0;
  c.production = 1000.0;
  c.batches = 20;
  PointResult p;
  p.model = m;
  p.replicas.push_back({0, 0, run_replica(m, c, StreamKey{17, 0, 0})});
  merge_replicas(p);
  const auto est = point_estimates(p);
  for (const char* name : {"Z", "omega_over_omegaE_T"}) {
    const Estimate& e = est.at(name);
    const double ref = std::string(name) == "Z" ? theory::Z_elastic_reference(0.2, 2) : 1.0;
    std::printf("  %-20s %.5f +- %.1e   reference %.5f\n", name, e.mean, e.stderr_of_mean, ref);
    EXPECT_NEAR(e.mean, ref, 3.0 * e.stderr_of_mean) << name;
    EXPECT_LT(e.stderr_of_mean, 0.0015) << name;
  }
}
