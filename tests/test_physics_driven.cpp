// Physics validation of driven states (ctest label "physics"; the FastDriven.* cases also "fast"):
// kickgas against the paper's measurements (Pagonabarraga, Trizac, van Noije & Ernst, PRE 65,
// 011303 (2002): N = 5000 disks, a kicking frequency "much larger than the collision frequency")
// and against kinetic theory where it holds (alpha >= 0.8, low density).
//
// Fixed seeds. A statistical comparison is n standard errors of the 20 batch means (n stated at
// each), with a cap on the standard error so the test can fail; the values and SE in the comments
// were measured with the test's own seed. A paper value quoted to a given precision (6.7 %, 4 %)
// is compared with that rounding added to the n SE. K is the number of kicks per Enskog mean free
// time. Where kickgas and the paper differ, the test measures the dependence on K that explains it.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "kickgas/theory.hpp"
#include "physics_support.hpp"

using namespace kickgas;
using namespace kickgas::physics_test;

namespace {

// The estimate of a per-batch combination of series (batches are independent, so its SE is the
// batch spread of the combination: correlations between the series are accounted for).
Estimate per_batch(const Measured& r, const std::vector<std::string>& names,
                   const std::function<double(const std::vector<double>&)>& f) {
  std::vector<const std::vector<double>*> s;
  for (const auto& n : names) s.push_back(&r.report.series.at(n));
  std::vector<double> values(s[0]->size()), args(names.size());
  for (std::size_t k = 0; k < values.size(); ++k) {
    for (std::size_t j = 0; j < s.size(); ++j) args[j] = (*s[j])[k];
    values[k] = f(args);
  }
  return estimate(values);
}

// The paper's state: phi = 0.2, N = 1000, K = 10, 3 * 10^5 collisions, every observer the
// comparisons need.
Measured scan_point(double alpha, std::uint64_t seed) {
  return measure({.alpha = alpha, .phi = 0.2, .N = 1000, .K = 10.0, .production = 300.0, .seed = seed,
                  .observables = {"recollisions", "collisional", "moments", "structure"}});
}

}  // namespace

// ---- Against the paper ----------------------------------------------------------------------

// Elastic disks at phi = 0.2 (undriven, so K plays no part): the paper's table gives R1 = 6.7 %
// (N = 5000). Measured (N = 1000, 4 * 10^5 collisions, seed 2): R1 = 0.06748 +- 0.00052.
// Tolerance 3 SE + 0.0005 (the paper's rounding); R0 = 0 exactly without noise.
TEST(Paper, ElasticRecollisionsR1) {
  const Measured r = measure({.alpha = 1.0, .phi = 0.2, .N = 1000, .production = 400.0, .seed = 2,
                              .observables = {"recollisions"}});
  const Estimate& R1 = get(r, "R1");
  print("R1 (paper 0.067)", R1, 0.067);
  EXPECT_NEAR(R1.mean, 0.067, 3.0 * R1.stderr_of_mean + 0.0005);
  EXPECT_LT(R1.stderr_of_mean, 0.0006);
  for (double x : r.report.series.at("R0")) EXPECT_EQ(x, 0.0);
}

// Noise-induced recollisions at alpha = 0.6, phi = 0.2: the paper's table gives R0 = 4 %, with a
// kicking frequency much larger than the collision frequency. R0 grows with K, because a pair
// that has just separated slowly is turned back by the next kick sooner:
// measured (N = 1000, 1.5 * 10^5 collisions, seed 4) R0 = 0.0331 +- 0.0005 at K = 10 and
// 0.0382 +- 0.0007 at K = 200, near the paper's 4 % (with seed 1 and 3 * 10^5 collisions:
// 0.0332, 0.0381 +- 0.0006 at K = 50, 0.0396 +- 0.0006 at K = 200). Tolerances: K = 200 within
// 3 SE + 0.005 of 0.04 (the paper's rounding); K = 200 above K = 10 by more than 3 combined SE
// (measured 5.2). R1 (the paper: 15 %) is 0.110-0.112 at K = 10, 50, 200 and at N = 4000:
// printed, not explained (docs/observables.md, "Tests").
TEST(Paper, NoiseInducedRecollisionsReachThePaperAtLargeK) {
  const Measured k10 = measure({.alpha = 0.6, .phi = 0.2, .N = 1000, .K = 10.0, .production = 150.0,
                                .seed = 4, .observables = {"recollisions"}});
  const Measured k200 = measure({.alpha = 0.6, .phi = 0.2, .N = 1000, .K = 200.0, .equilibration = 20.0,
                                 .production = 150.0, .seed = 4, .observables = {"recollisions"}});
  const Estimate& R0 = get(k200, "R0");
  print("R0 at K = 200 (paper 0.04)", R0, 0.04);
  EXPECT_NEAR(R0.mean, 0.04, 3.0 * R0.stderr_of_mean + 0.005);
  EXPECT_LT(R0.stderr_of_mean, 0.001);
  expect_greater(R0, get(k10, "R0"), 3.0, 0.001, "R0: K = 200 above K = 10");
  print("R1 at K = 10 (paper 0.15)", get(k10, "R1"), 0.15);
  print("R1 at K = 200 (paper 0.15)", get(k200, "R1"), 0.15);
}

// The paper's Fig. 1 and its text (Sec. II C, III C-E), phi = 0.2, K = 10, alpha = 0.95, 0.8,
// 0.65, 0.5 (seeds 10..13):
// * T/T_E is "only somewhat larger than 1 for all alpha, approaches 1 in the elastic limit and
//   increases monotonically with decreasing alpha"; omega/omega_E "also approaches 1" and
//   increases. Measured T/T_E: 1.024, 1.057, 1.107, 1.166 (SE 0.004-0.008); omega/omega_E 1.001,
//   1.019, 1.077, 1.180 (SE 0.003-0.005); the steps are 4-16 combined SE. Tolerances: each step
//   > 2 combined SE; at alpha = 0.95 omega/omega_E within 3 SE of 1 and T/T_E - 1 < 0.05;
//   T/T_E < 1.3 everywhere. (K = 50 moves T/T_E and omega/omega_E by at most 2 SE at seed 1.)
// * B_nn (Fig. Bnn): the deviations from 1 decrease rapidly as n increases to 3 (B_33 = 1 - 1/N
//   exactly in the steady state, eq. B33) and then increase slowly. At alpha = 0.5 measured
//   B_33 = 0.9991 +- 0.0031 (1 - 1/N, 3 SE) and, per batch, |B_11 - 1| - |B_22 - 1| = 0.149 +-
//   0.004, |B_22 - 1| - |B_33 - 1| = 0.018 +- 0.003, |B_44 - 1| - |B_33 - 1| = 0.015 +- 0.004
//   (each > 3 SE; B_11 = 1.22, B_22 = 1.04, B_44 = 1.01).
// * Contact values (Sec. III B): without noise-induced recollisions Y(-) = alpha Y(+) (flux
//   continuity); the noise breaks it, Y(-) > alpha Y(+), at strong inelasticity. Measured with
//   the contact fit on the 0.002 sigma grid (docs/observables.md, "Contact"): Y(-) - alpha Y(+) =
//   0.001 +- 0.036 at alpha = 0.95 (within 3 SE of 0), 0.045 +- 0.037 at 0.8, 0.072 +- 0.041 at
//   0.65 (1.8 SE: this run cannot resolve it there) and 0.336 +- 0.033 at 0.5 (> 3 SE asserted);
//   Y = (Y(-) + Y(+))/2 per batch (eq. sumY).
// * Static against dynamic contact values (Sec. IV C): chi(-)/Y(-) per batch = 1.008 +- 0.018,
//   1.014 +- 0.019, 1.052 +- 0.019 at alpha = 0.95, 0.8, 0.65 ("about equal for alpha >~ 0.6":
//   within 5 % + 3 SE asserted) and 1.069 +- 0.014 at 0.5 (chi(-) > Y(-) by 5 SE; > 3 SE asserted).
// * The table: R1 = 7 % at alpha = 0.95; measured 0.0710 +- 0.0006 (3 SE + 0.005 rounding).
TEST(Paper, DrivenScanOverAlpha) {
  const std::vector<double> alphas{0.95, 0.8, 0.65, 0.5};
  std::vector<Measured> runs;
  for (std::size_t k = 0; k < alphas.size(); ++k) runs.push_back(scan_point(alphas[k], 10 + k));
  for (std::size_t k = 0; k < alphas.size(); ++k) {
    std::printf("alpha = %.2f\n", alphas[k]);
    print("T_over_TE", get(runs[k], "T_over_TE"), 1.0);
    print("omega_over_omegaE", get(runs[k], "omega_over_omegaE"), 1.0);
    EXPECT_LT(get(runs[k], "T_over_TE").mean, 1.3);
    if (k == 0) continue;
    expect_greater(get(runs[k], "T_over_TE"), get(runs[k - 1], "T_over_TE"), 2.0, 0.01, "T/T_E increases");
    expect_greater(get(runs[k], "omega_over_omegaE"), get(runs[k - 1], "omega_over_omegaE"), 2.0, 0.01,
                   "omega/omega_E increases");
  }
  const Measured& nearly_elastic = runs.front();
  expect_within(nearly_elastic, "omega_over_omegaE", 1.0, 3.0, 0.005);
  EXPECT_LT(get(nearly_elastic, "T_over_TE").mean - 1.0, 0.05);

  const Measured& strong = runs.back();
  const double N = 1000.0;
  expect_within(strong, "B_3_3", 1.0 - 1.0 / N, 3.0, 0.006);
  auto deviation_drop = [&](const std::string& a, const std::string& b, const char* what) {
    // |B_a - 1| - |B_b - 1| per batch: the deviation of a is the larger one.
    const Estimate e = per_batch(strong, {a, b}, [&](const std::vector<double>& x) {
      return std::abs(x[0] - 1.0) - std::abs(x[1] - (1.0 - 1.0 / N));
    });
    print(what, e, 0.0);
    EXPECT_GT(e.mean, 3.0 * e.stderr_of_mean) << what;
    EXPECT_LT(e.stderr_of_mean, 0.01) << what;
  };
  deviation_drop("B_1_1", "B_2_2", "|B11-1| - |B22-1|");
  deviation_drop("B_2_2", "B_3_3", "|B22-1| - |B33-1|");
  deviation_drop("B_4_4", "B_3_3", "|B44-1| - |B33-1|");

  for (std::size_t k = 0; k < alphas.size(); ++k) {
    const double alpha = alphas[k];
    const Estimate flux = per_batch(runs[k], {"Y_minus", "Y_plus"},
                                    [&](const std::vector<double>& x) { return x[0] - alpha * x[1]; });
    std::printf("alpha = %.2f: ", alpha);
    print("Y(-) - alpha Y(+)", flux, 0.0);
    EXPECT_LT(flux.stderr_of_mean, 0.05);
    if (k == 0) {
      EXPECT_LT(std::abs(flux.mean), 3.0 * flux.stderr_of_mean);
    }
    if (alpha <= 0.5) {
      EXPECT_GT(flux.mean, 3.0 * flux.stderr_of_mean);
    }
    const auto& Y = runs[k].report.series.at("Y");
    const auto& Ym = runs[k].report.series.at("Y_minus");
    const auto& Yp = runs[k].report.series.at("Y_plus");
    for (std::size_t b = 0; b < Y.size(); ++b) EXPECT_NEAR(Y[b], 0.5 * (Ym[b] + Yp[b]), 1e-9 * Y[b]);
  }

  // Static against dynamic contact values (Sec. IV C, Fig. grcontact b): "for alpha >~ 0.6 both
  // are about equal", and at small alpha the dynamic chi(-) exceeds Y(-) (grazing collisions are
  // oversampled). "About equal" is read as within 5 % (+ 3 SE) of the per-batch ratio; at alpha = 0.5
  // chi(-)/Y(-) - 1 must exceed 3 SE. SE cap 0.025 (measured 0.014-0.019).
  for (std::size_t k = 0; k < alphas.size(); ++k) {
    const Estimate ratio = per_batch(runs[k], {"chi_minus", "Y_minus"},
                                     [](const std::vector<double>& x) { return x[0] / x[1]; });
    std::printf("alpha = %.2f: ", alphas[k]);
    print("chi(-)/Y(-)", ratio, 1.0);
    EXPECT_LT(ratio.stderr_of_mean, 0.025);
    if (alphas[k] >= 0.6) {
      EXPECT_LT(std::abs(ratio.mean - 1.0), 0.05 + 3.0 * ratio.stderr_of_mean);
    } else {
      EXPECT_GT(ratio.mean - 1.0, 3.0 * ratio.stderr_of_mean);
    }
  }

  const Estimate& R1 = get(nearly_elastic, "R1");
  print("R1 at alpha 0.95 (paper 0.07)", R1, 0.07);
  EXPECT_NEAR(R1.mean, 0.07, 3.0 * R1.stderr_of_mean + 0.005);
  EXPECT_LT(R1.stderr_of_mean, 0.001);
}

// <b> (Sec. III F, Fig. coll1 at phi = 0.05): "a plateau value 1/2 for alpha >~ 0.5", which holds
// for any f under molecular chaos. The paper reads it off a figure where the full scale is the
// 50 % rise at alpha -> 0, so "about 1/2" is taken as within 0.02. Measured (phi = 0.05, K = 10,
// N = 1000, seed 6): <b> = 0.50584 +- 0.00070 at alpha = 0.5 (within 0.02, but 8 SE above 1/2:
// the start of the rise), 0.50079 +- 0.00071 at alpha = 0.9 (1/2 within 3 SE). At phi = 0.2 the
// rise is larger: 0.526 at alpha = 0.5.
TEST(Paper, ImpactParameterPlateau) {
  const Measured half = measure({.alpha = 0.5, .phi = 0.05, .N = 1000, .production = 200.0, .seed = 6,
                                 .observables = {"collisional"}});
  const Estimate& b = get(half, "b_coll");
  print("<b> at alpha 0.5", b, 0.5);
  EXPECT_LT(std::abs(b.mean - 0.5), 0.02);
  EXPECT_GT(b.mean - 0.5, 3.0 * b.stderr_of_mean);  // the plateau's end: already measurably above
  EXPECT_LT(b.stderr_of_mean, 0.001);
  const Measured weak = measure({.alpha = 0.9, .phi = 0.05, .N = 1000, .production = 200.0, .seed = 6,
                                 .observables = {"collisional"}});
  expect_within(weak, "b_coll", 0.5, 3.0, 0.001);
}

// ---- Against kinetic theory ---------------------------------------------------------------------

// Sonine coefficient (eq. a2) at phi = 0.01, K = 10, N = 1000, 4 * 10^5 collisions (seeds 8, 9):
// 3 SE, SE capped at 0.003 (a2 = 0 would be 7-13 SE away). Measured: a2 = -0.0215 +- 0.0016 at
// alpha = 0.9 (theory -0.0199) and -0.0129 +- 0.0018 at alpha = 0.8 (theory -0.0135).
// At phi = 0.05 alpha = 0.8 already sits above the theory (-0.0061 +- 0.0017 with seed 9,
// -0.0110 +- 0.0016 with seed 1), at phi = 0.2 far above (-0.0019 +- 0.0019): the paper's
// "no density dependence" (Sec. III A) is stated for phi >= 0.2 at stronger inelasticity.
// Also the flux-weighted averages that are independent of f under molecular chaos, <b> = 1/2 and
// <|cos theta|> = pi/4, 3 SE.
TEST(KineticTheory, SonineCoefficient) {
  for (const auto& [alpha, seed] : {std::pair{0.9, 8u}, std::pair{0.8, 9u}}) {
    const Measured r = measure({.alpha = alpha, .phi = 0.01, .N = 1000, .production = 400.0, .seed = seed,
                                .observables = {"collisional"}});
    std::printf("alpha = %.2f\n", alpha);
    expect_within(r, "a2", theory::a2_sonine(alpha, 2), 3.0, 0.003);
    expect_within(r, "b_coll", theory::coll_impact_parameter(2), 3.0, 0.001);
    expect_within(r, "sqrt1mb2_coll", theory::coll_abs_cos_theta(2), 3.0, 0.001);
  }
}

// The collisional averages of eq. averages to first order in a2 (a2 from eq. a2) at alpha = 0.95,
// phi = 0.01, K = 10, N = 1000, 4 * 10^5 collisions (seed 12); 3 SE each, SE capped. Measured:
// <g^2> 2.9780 +- 0.0045 (theory 2.9882, -2.3 SE), <g_n^2> 1.9860 +- 0.0035 (1.9921, -1.8 SE),
// <c1^2> 1.2388 +- 0.0016 (1.2431, -2.7 SE), <c1.c2> -0.2502 +- 0.0013 (-0.2510); with seed 1 the
// g-moments are within 0.3 SE. At alpha <= 0.9 the g-moments fall 3-4 SE short even at phi = 0.01
// (<g^2> 2.974 +- 0.003 against 2.985 at alpha = 0.9), and more at higher density (2.951 +- 0.004
// at phi = 0.05): see docs/observables.md, "Tests".
TEST(KineticTheory, CollisionalAveragesNearlyElastic) {
  const double alpha = 0.95;
  const int d = 2;
  const Measured r = measure({.alpha = alpha, .phi = 0.01, .N = 1000, .production = 400.0, .seed = 12,
                              .observables = {"collisional"}});
  const double a2 = theory::a2_sonine(alpha, d);
  expect_within(r, "g2_coll", theory::coll_g_squared(a2, d), 3.0, 0.006);
  expect_within(r, "G2_coll", theory::coll_G_squared(a2, d), 3.0, 0.0015);
  expect_within(r, "gn2_coll", theory::coll_gn_squared(a2, d), 3.0, 0.004);
  expect_within(r, "gstar2_coll", theory::coll_gstar_squared(alpha, a2, d), 3.0, 0.006);
  expect_within(r, "c1sq_coll", theory::coll_c1_squared(a2, d), 3.0, 0.002);
  expect_within(r, "c1c2_coll", theory::coll_c1_dot_c2(a2, d), 3.0, 0.002);
  expect_within(r, "c1starc2star_coll", theory::coll_c1star_dot_c2star(alpha, a2, d), 3.0, 0.002);
}

// ---- The CI subset ----------------------------------------------------------------------------

// Driven alpha = 0.7, phi = 0.2, N = 500, K = 10, 5 * 10^4 collisions (seed 21): the energy
// balance, exactly 1 in the steady state (measured 1.0052 +- 0.0082, 3 SE), and T/T_E above 1
// (measured 1.0886 +- 0.0098, > 3 SE above 1).
TEST(FastDriven, EnergyBalanceAndTemperature) {
  const Measured r = measure({.alpha = 0.7, .phi = 0.2, .N = 500, .production = 100.0, .seed = 21, .observables = {}});
  expect_within(r, "energy_balance", 1.0, 3.0, 0.01);
  const Estimate& T = get(r, "T_over_TE");
  print("T_over_TE", T, 1.0);
  EXPECT_GT(T.mean - 1.0, 3.0 * T.stderr_of_mean);
  EXPECT_LT(T.stderr_of_mean, 0.015);
}

// Elastic R1 at phi = 0.2 against the paper's 6.7 %, short: N = 500, 10^5 collisions (seed 22);
// measured 0.06817 +- 0.00089, 3 SE + 0.0005.
TEST(FastDriven, ElasticRecollisionsR1) {
  const Measured r = measure({.alpha = 1.0, .phi = 0.2, .N = 500, .production = 200.0, .seed = 22,
                              .observables = {"recollisions"}});
  const Estimate& R1 = get(r, "R1");
  print("R1 (paper 0.067)", R1, 0.067);
  EXPECT_NEAR(R1.mean, 0.067, 3.0 * R1.stderr_of_mean + 0.0005);
  EXPECT_LT(R1.stderr_of_mean, 0.001);
}
