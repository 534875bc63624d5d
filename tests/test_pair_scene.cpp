// The two-particle scene (docs/pair-scene.md): the collision kernel it starts from, elastic
// limits, determinism, and the collapse guards' effect on recollisions.
#include <gtest/gtest.h>

#include <cmath>

#include "kickgas/pair_scene.hpp"
#include "kickgas/statistics.hpp"

namespace kickgas {
namespace {

constexpr StreamKey kKey{20261218, 3, 7};

// Units without noise: the pair collides once and separates.
PairUnits quiet_units() {
  PairUnits u;
  u.omega_E = 0.1;
  return u;
}

PairUnits noisy_units(double xi0_squared, double dt) {
  PairUnits u;
  u.omega_E = 0.1;
  u.xi0_squared = xi0_squared;
  u.kick_interval = dt;
  return u;
}

template <int D>
void expect_single_elastic_collisions(const PairUnits& units, int trials, bool all_single) {
  PairSceneParams p;
  PairScene<D> scene(1.0, units, p, kKey);
  int singles = 0;
  for (int k = 0; k < trials; ++k) {
    const PairTrial<D> tr = scene.run_trial();
    if (all_single) {
      ASSERT_EQ(tr.collisions, 1);
    }
    // Elastic: every collision conserves the relative speed, so no energy is lost at all (the
    // round-off of each collision is relative to the g^2 of that collision).
    const double scale = tr.g_in.squaredNorm() + tr.g_end.squaredNorm() + 1.0;
    EXPECT_NEAR(tr.energy_loss, 0.0, 1e-14 * scale * tr.collisions);
    if (tr.collisions != 1) continue;
    ++singles;
    EXPECT_NEAR(tr.alpha_eff(), 1.0, 1e-14);
    // One elastic collision reflects g_n and keeps g_t: the deflection is pi - 2 asin(b).
    EXPECT_NEAR(tr.deflection(), std::numbers::pi - 2.0 * std::asin(tr.b), 1e-7);
  }
  EXPECT_GT(singles, trials / 2);
}

TEST(PairScene, ElasticWithoutNoiseIsOneCollisionWithAlphaEffOne) {
  expect_single_elastic_collisions<2>(quiet_units(), 20000, true);
  expect_single_elastic_collisions<3>(quiet_units(), 20000, true);
}

TEST(PairScene, ElasticSingleCollisionsUnderNoiseHaveAlphaEffOne) {
  // alpha_eff removes the kicks: a single elastic collision gives exactly 1 whatever the noise.
  expect_single_elastic_collisions<2>(noisy_units(1.0, 0.05), 20000, false);
  expect_single_elastic_collisions<3>(noisy_units(1.0, 0.05), 20000, false);
}

// The first collision follows the kernel Theta(-g.n) |g.n| at T_E = 1: b uniform on [0, 1] in
// 2D (<b> = 1/2), density 2b in 3D (<b> = 2/3); |g_n|^2 exponential with mean 4; tangential
// components of variance 2. Each mean within 4 measured standard errors.
template <int D>
void expect_kernel_moments(double mean_b) {
  PairSceneParams p;
  PairScene<D> scene(0.5, quiet_units(), p, kKey);
  std::vector<double> b, gn2, gt2;
  for (int k = 0; k < 200000; ++k) {
    const PairTrial<D> tr = scene.run_trial();
    b.push_back(tr.b);
    gn2.push_back(tr.gn_in * tr.gn_in);
    gt2.push_back(tr.g_in.template tail<D - 1>().squaredNorm() / (D - 1));
  }
  const Estimate eb = estimate(b), egn = estimate(gn2), egt = estimate(gt2);
  ASSERT_LT(eb.stderr_of_mean, 0.002);
  EXPECT_NEAR(eb.mean, mean_b, 4 * eb.stderr_of_mean);
  ASSERT_LT(egn.stderr_of_mean, 0.02);
  EXPECT_NEAR(egn.mean, 4.0, 4 * egn.stderr_of_mean);
  EXPECT_NEAR(egt.mean, 2.0, 4 * egt.stderr_of_mean);
}

TEST(PairScene, FirstCollisionFollowsTheFluxWeightedKernel) {
  expect_kernel_moments<2>(0.5);
  expect_kernel_moments<3>(2.0 / 3.0);
}

TEST(PairScene, InelasticSingleCollisionWithoutNoiseHasAlphaEffAlpha) {
  PairSceneParams p;
  PairScene<2> scene(0.3, quiet_units(), p, kKey);
  for (int k = 0; k < 1000; ++k) {
    const PairTrial<2> tr = scene.run_trial();
    ASSERT_EQ(tr.collisions, 1);
    EXPECT_NEAR(tr.alpha_eff(), 0.3, 1e-14);
    EXPECT_NEAR(tr.alpha_eff_end(), 0.3, 1e-14);
    EXPECT_NEAR(tr.energy_loss, 0.25 * (1 - 0.09) * tr.gn_in * tr.gn_in, 1e-13 * tr.g_in.squaredNorm());
  }
}

TEST(PairScene, ReplicaDependsOnlyOnItsKey) {
  ModelParams m;
  m.alpha = 0.2;
  m.phi = 0.05;
  m.kicks_per_collision = 20;
  PairSceneParams p;
  p.trials = 4000;
  p.batches = 4;
  const ReplicaOutcome a = run_pair_replica(m, p, kKey), b = run_pair_replica(m, p, kKey);
  EXPECT_EQ(a.report.series, b.report.series);
  EXPECT_EQ(a.report.histograms, b.report.histograms);
  EXPECT_EQ(a.collisions, b.collisions);
  ASSERT_EQ(a.report.series.at("R0").size(), 4u);
  EXPECT_EQ(a.report.histograms.at("pair_n").total(), 4000u);
  EXPECT_EQ(a.report.histograms.at("pair_kernel").total(), 4000u);
  EXPECT_EQ(a.report.arrays.at("pair_alpha_eff_table").size(), 4u * PairTableBins::gn * PairTableBins::b);
}

// At alpha = 0 the original rotation rule sends half of the rotated pairs back into contact at
// once, and the episode repeats: a geometric number of collisions with mean 2 where the
// no-recollision rule has one, and afterwards the same state. So <n> doubles exactly in
// expectation (the paper's factor of two in omega, Sec. III), and R0 >= 1/2.
TEST(PairScene, OriginalRotationRuleDoublesTheCollisionsAtAlphaZero) {
  ModelParams m;
  m.alpha = 0.0;
  m.phi = 0.05;
  m.kicks_per_collision = 10;
  PairSceneParams p;
  p.trials = 40000;
  p.batches = 20;
  p.guard.kind = GuardKind::Rotation;
  const auto rotation = run_pair_replica(m, p, kKey).report.series.at("pair_collisions");
  p.guard.kind = GuardKind::RotationNoRecollision;
  const auto norecollision = run_pair_replica(m, p, kKey).report.series.at("pair_collisions");
  const Estimate er = estimate(rotation), en = estimate(norecollision);
  const double ratio = er.mean / en.mean;
  const double se = ratio * std::hypot(er.stderr_of_mean / er.mean, en.stderr_of_mean / en.mean);
  ASSERT_LT(se, 0.03);
  EXPECT_NEAR(ratio, 2.0, 4 * se);
  EXPECT_GE(1.0 - 1.0 / er.mean, 0.5);
}

// nu(u), the collision rate of a particle of speed u relative to the mean: 1/sqrt(2) at rest,
// mean 1 over a Maxwellian at T = 1 (Monte Carlo, 4 SE), and the large-u forms.
TEST(PairScene, RelativeCollisionRateIsNormalisedOverTheMaxwellian) {
  for (int d : {2, 3}) {
    EXPECT_NEAR(relative_collision_rate(0.0, d), 1.0 / std::numbers::sqrt2, 1e-12);
    RandomStream s(kKey, StreamPurpose::PairScene);
    std::vector<double> nu;
    for (int k = 0; k < 200000; ++k) {
      double u2 = 0.0;
      for (int c = 0; c < d; ++c) {
        const double x = s.normal();
        u2 += x * x;
      }
      nu.push_back(relative_collision_rate(std::sqrt(u2), d));
    }
    const Estimate e = estimate(nu);
    ASSERT_LT(e.stderr_of_mean, 0.002);
    EXPECT_NEAR(e.mean, 1.0, 4 * e.stderr_of_mean);
  }
  // Large u: <|u - v3|> = u + (d - 1)/(2u) + O(u^-3); the 2D Bessel form against it below the
  // switch to the asymptotic form at u = 40.
  EXPECT_NEAR(relative_collision_rate(30.0, 2), (30.0 + 0.5 / 30.0) / std::sqrt(std::numbers::pi), 1e-4);
  EXPECT_NEAR(relative_collision_rate(39.9, 2), relative_collision_rate(40.1, 2) - 0.2 / std::sqrt(std::numbers::pi), 1e-4);
  EXPECT_NEAR(relative_collision_rate(30.0, 3), (30.0 + 1.0 / 30.0) * std::sqrt(std::numbers::pi) / 4.0, 1e-9);
}

// Without noise the velocities stay those after the first collision, so the speed clock's hazard
// h = omega_E (nu(|G + g/2|) + nu(|G - g/2|)) is constant and h x duration is exponential with
// mean 1 (4 SE). The centre of mass at T_E has variance 1/2 per component.
TEST(PairScene, SpeedClockEndsTrialsAtTheEnskogRateOfTheirSpeeds) {
  PairSceneParams p;
  p.interruption = PairInterruption::SpeedClock;
  const PairUnits units = quiet_units();
  PairScene<2> scene(0.5, units, p, kKey);
  std::vector<double> spent, centre;
  for (int k = 0; k < 100000; ++k) {
    const PairTrial<2> tr = scene.run_trial();
    const double h = units.omega_E * (relative_collision_rate((tr.centre + 0.5 * tr.g_end).norm(), 2) +
                                      relative_collision_rate((tr.centre - 0.5 * tr.g_end).norm(), 2));
    spent.push_back(h * tr.duration);
    centre.push_back(tr.centre.squaredNorm() / 2);
  }
  const Estimate es = estimate(spent), ec = estimate(centre);
  ASSERT_LT(es.stderr_of_mean, 0.005);
  EXPECT_NEAR(es.mean, 1.0, 4 * es.stderr_of_mean);
  EXPECT_NEAR(ec.mean, 0.5, 4 * ec.stderr_of_mean);
}

TEST(PairScene, InterruptionModesEndTheTrial) {
  PairSceneParams p;
  p.interruption = PairInterruption::Horizon;
  p.horizon = 0.5;
  PairScene<2> horizon(0.5, noisy_units(0.3, 0.01), p, kKey);
  for (int k = 0; k < 100; ++k) EXPECT_DOUBLE_EQ(horizon.run_trial().duration, 5.0);  // 0.5 / omega_E
  p.interruption = PairInterruption::Radius;
  p.separation_radius = 1.5;
  p.horizon = 1000.0;
  PairScene<2> radius(0.5, quiet_units(), p, kKey);
  for (int k = 0; k < 100; ++k) {
    const PairTrial<2> tr = radius.run_trial();
    if (tr.duration > 0.999e4) continue;  // capped by the horizon (a very slow pair)
    // Without noise the pair leaves along a straight line from contact: |n0 + g_out t| = 1.5.
    Vec<2> r = Vec<2>(1.0, 0.0) + tr.g_out * tr.duration;
    EXPECT_NEAR(r.norm(), 1.5, 1e-12);
  }
}

}  // namespace
}  // namespace kickgas
