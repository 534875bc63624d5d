// Physics validation of hard spheres (3D; ctest label "physics", the Fast3D.* cases also "fast"):
// the same templates as the disks, against the hard-sphere equation of state, Enskog theory and
// the 3D Maxwellian collisional averages, and a driven state's exact energy balance.
// Fixed seeds; tolerances are n standard errors of the 20 batch means (n stated), with a cap on
// the standard error; the SE recorded in each comment was measured with the test's seed.
#include <gtest/gtest.h>

#include <cmath>
#include <utility>
#include <vector>

#include "kickgas/observables/microcanonical.hpp"
#include "kickgas/theory.hpp"
#include "physics_support.hpp"

using namespace kickgas;
using namespace kickgas::physics_test;

namespace {

// Kolafa's hard-sphere equation of state (Boublik & Nezbeda, Collect. Czech. Chem. Commun. 51,
// 2301 (1986)), accurate to ~1e-4 at phi = 0.2: Z = (1 + phi + phi^2 - (2/3)(phi^3 + phi^4))/(1 - phi)^3.
// At phi = 0.2 it gives 2.409375; Carnahan-Starling (theory::Z_elastic_reference, the EOS of
// chi_E) gives 2.40625.
double Z_kolafa(double phi) {
  return (1.0 + phi + phi * phi - (2.0 / 3.0) * (std::pow(phi, 3) + std::pow(phi, 4))) / std::pow(1.0 - phi, 3);
}

}  // namespace

TEST(Kolafa, ValueAtPhi02) { EXPECT_NEAR(Z_kolafa(0.2), 2.4094, 1e-4); }

// Elastic spheres, phi = 0.2, N = 1000, 10^6 collisions (seed 7), 3 SE each:
// * Z = p/(nT) against Kolafa (2.40938): measured 2.40733 +- 0.00129 (-1.6 SE). Carnahan-Starling
//   (2.40625) is +0.8 SE away: this run does not separate the two (seed 1 gave 2.4099 +- 0.0016);
// * omega/omega_E(T) against Enskog with the true contact value: the collision rate is
//   g(sigma) omega_0, and g(sigma) = (Z - 1)/(4 phi) (the virial, eq. press at alpha = 1), so
//   omega/omega_E(T) = (Z_K - 1)/(Z_CS - 1) = 1.00222, times the finite-N factor of <|g|>
//   (microcanonical.hpp), 1.00231 in all; measured 1.00203 +- 0.00082;
// * <b> = 2/3 and <|cos theta|> = 2/3 for any f (eq. b33 in 3D): 0.66695 +- 0.00017,
//   0.66640 +- 0.00018;
// * <cos psi12> = -0.1609 of the 3D Maxwellian (theory::coll_cos_psi12(3) = -0.160948; a Monte
//   Carlo of 2e7 flux-weighted Maxwellian pairs gives -0.1611 +- 0.0001), at N = 1000 the
//   microcanonical value -0.16182; measured -0.16106 +- 0.00067.
TEST(ElasticSpheres, EquationOfStateCollisionFrequencyAndAngles) {
  const int N = 1000, d = 3;
  const double phi = 0.2;
  const Measured r = measure({.dim = d, .alpha = 1.0, .phi = phi, .N = N, .production = 1000.0, .seed = 7,
                              .observables = {"collisional"}});
  namespace mc = microcanonical;
  EXPECT_NEAR(theory::coll_cos_psi12(d), -0.1609, 1e-4);
  EXPECT_NEAR(theory::coll_impact_parameter(d), 2.0 / 3.0, 1e-12);
  expect_within(r, "Z", Z_kolafa(phi), 3.0, 0.002);
  const double rate_factor = mc::pair_mean_g(N, d) / (std::sqrt(2.0) * std::tgamma((d + 1) / 2.0) / std::tgamma(d / 2.0));
  const double enskog_true_contact = (Z_kolafa(phi) - 1.0) / (theory::Z_elastic_reference(phi, d) - 1.0);
  expect_within(r, "omega_over_omegaE_T", enskog_true_contact * rate_factor, 3.0, 0.0012);
  expect_within(r, "b_coll", 2.0 / 3.0, 3.0, 0.0004);
  expect_within(r, "sqrt1mb2_coll", 2.0 / 3.0, 3.0, 0.0004);
  expect_within(r, "cos_psi12_coll", mc::coll_cos_psi12(N, d), 3.0, 0.0008);
  EXPECT_NEAR(get(r, "T").mean, 1.0, 1e-9);  // elastic: the temperature is conserved exactly
}

// Driven spheres, phi = 0.2, N = 1000, K = 10, alpha = 0.8 and 0.6 (seeds 3, 4): the collisional
// loss equals the injected power (eq. gammadef: energy_balance = 1 exactly in the steady state),
// 3 SE with the SE capped at 0.006; and as for disks (the paper's Fig. 1) T/T_E lies above 1 and
// grows as alpha decreases, each by more than 3 SE. Measured: energy_balance 1.0050 +- 0.0043 and
// 1.0016 +- 0.0031, T/T_E 1.0347 +- 0.0036 and 1.0815 +- 0.0038 at alpha = 0.8 and 0.6.
TEST(DrivenSpheres, EnergyBalanceAndTemperature) {
  std::vector<Measured> runs;
  for (const auto& [alpha, seed] : {std::pair{0.8, 3u}, std::pair{0.6, 4u}}) {
    runs.push_back(measure({.dim = 3, .alpha = alpha, .phi = 0.2, .N = 1000, .K = 10.0, .production = 300.0,
                            .seed = seed, .observables = {}}));
    std::printf("alpha = %.1f\n", alpha);
    expect_within(runs.back(), "energy_balance", 1.0, 3.0, 0.006);
    const Estimate& T = get(runs.back(), "T_over_TE");
    print("T_over_TE", T, 1.0);
    EXPECT_GT(T.mean - 1.0, 3.0 * T.stderr_of_mean);
    EXPECT_LT(T.stderr_of_mean, 0.006);
  }
  expect_greater(get(runs[1], "T_over_TE"), get(runs[0], "T_over_TE"), 3.0, 0.006, "T/T_E increases");
}

// The CI subset: 2 * 10^5 collisions of elastic spheres (seed 5), Z against Kolafa and <b> = 2/3
// with the wider error bars of the short run, 3 SE: measured Z = 2.4073 +- 0.0027,
// <b> = 0.66666 +- 0.00050.
TEST(Fast3D, ElasticEquationOfStateAndImpactParameter) {
  const Measured r = measure({.dim = 3, .alpha = 1.0, .phi = 0.2, .N = 500, .production = 400.0, .seed = 5,
                              .observables = {"collisional"}});
  expect_within(r, "Z", Z_kolafa(0.2), 3.0, 0.006);
  expect_within(r, "b_coll", 2.0 / 3.0, 3.0, 0.001);
}
