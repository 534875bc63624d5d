// Physics validation of the optional observers (ctest label "physics"; docs/observables.md).
//
// Fixed seeds. Every statistical tolerance is 3 standard errors of the mean measured by the run
// itself (20 batch means, statistics.hpp); exact identities are checked per batch to round-off.
// References: kinetic theory (theory::*) with the exact finite-N corrections of an equilibrium
// system with fixed energy and momentum (observables/microcanonical.hpp), which are several
// standard errors at N = 1000 for some averages (e.g. <G^2>_coll).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "kickgas/observables/microcanonical.hpp"
#include "kickgas/observables/structure.hpp"
#include "kickgas/results.hpp"
#include "kickgas/run.hpp"
#include "kickgas/theory.hpp"
#include "kickgas/verdicts.hpp"

using namespace kickgas;

namespace {

constexpr double kSigmas = 3.0;

// Local exponents of g near contact at alpha = 0, phi = 0.05, K = 10, no-recollision rotation
// guard, N = 1024, 3000 collisions per particle, 16 batches, seed 1 (jackknife SE): over
// 1e-6 <= r - sigma < 1e-2 and over 1e-6 <= r - sigma < 1e-4.
constexpr double kNoPlateauExponent = 0.5547, kNoPlateauExponentSE = 0.0005;
constexpr double kNoPlateauNearExponent = 0.3209, kNoPlateauNearExponentSE = 0.0020;

struct Measured {
  ModelParams model;
  DerivedUnits units;
  Report report;
  std::map<std::string, Estimate> est;
  Verdicts verdicts;
};

Measured run_point(double alpha, double phi, int N, double production, std::uint64_t seed,
              const std::vector<std::string>& observables, double K = 10.0, GuardKind guard = GuardKind::None) {
  Measured r;
  r.model.N = N;
  r.model.phi = phi;
  r.model.alpha = alpha;
  r.model.kicks_per_collision = K;
  r.units = derive_units(r.model);
  RunControl c;
  c.equilibration = 50.0;
  c.production = production;
  c.batches = 20;
  c.observables = observables;
  c.guard.kind = guard;
  PointResult p;
  p.model = r.model;
  p.units = r.units;
  p.replicas.push_back({0, 0, run_replica(r.model, c, StreamKey{seed, 0, 0})});
  EXPECT_FALSE(p.replicas[0].outcome.failed) << p.replicas[0].outcome.error;
  merge_replicas(p);
  r.report = p.merged;
  r.est = point_estimates(p);
  r.verdicts = point_verdicts(p);
  return r;
}

const Estimate& get(const Measured& r, const std::string& name) {
  static const Estimate missing;
  auto it = r.est.find(name);
  EXPECT_TRUE(it != r.est.end()) << "no series " << name;
  return it == r.est.end() ? missing : it->second;
}

// |mean - expected| <= 3 SE, and the SE must be small enough for the test to be able to fail.
void expect_within(const Estimate& e, double expected, double max_stderr, const std::string& what) {
  ASSERT_TRUE(std::isfinite(e.stderr_of_mean)) << what;
  std::printf("  %-22s %12.6f +- %.2e   expected %12.6f   (%+.1f SE)\n", what.c_str(), e.mean,
              e.stderr_of_mean, expected, (e.mean - expected) / e.stderr_of_mean);
  EXPECT_NEAR(e.mean, expected, kSigmas * e.stderr_of_mean) << what;
  EXPECT_LT(e.stderr_of_mean, max_stderr) << what;
}
void expect_within(const Measured& r, const std::string& name, double expected, double max_stderr) {
  expect_within(get(r, name), expected, max_stderr, name);
}

// Per-batch identity a == f(b) to a relative tolerance.
template <class F>
void expect_identity(const Measured& r, const std::string& a, const std::string& b, F f, double rel) {
  const auto& A = r.report.series.at(a);
  const auto& B = r.report.series.at(b);
  ASSERT_EQ(A.size(), B.size()) << a << " " << b;
  ASSERT_FALSE(A.empty());
  for (std::size_t k = 0; k < A.size(); ++k) EXPECT_NEAR(A[k], f(B[k]), rel * std::abs(A[k])) << a << " vs " << b;
}

// Upper tail probability of chi-square with k degrees of freedom, Wilson-Hilferty approximation.
double chi_square_p_value(double x, double k) {
  const double z = (std::cbrt(x / k) - (1.0 - 2.0 / (9.0 * k))) / std::sqrt(2.0 / (9.0 * k));
  return 0.5 * std::erfc(z / std::sqrt(2.0));
}


// Near contact in the elastic fluid (docs/observables.md, "Contact"): the log-grid g is flat at
// chi_E from the smallest bin with 20 pairs up to r - sigma = 0.01 (chi-square of the pooled bins
// against chi_E, batch errors; the local exponent is 0 within 3 SE), the contact verdict is
// "converged", the two fit ranges agree (3 SE), and n(delta) = 2 pi n chi_E delta (1 + delta/2)
// within 3 SE at delta = 1e-4 ... 1e-2.
void expect_flat_at_contact(const Measured& r, double chiE) {
  PointResult p;
  p.model = r.model;
  p.units = r.units;
  p.merged = r.report;
  const Verdicts v = diagnose(p);
  ASSERT_TRUE(v.count("Y"));
  std::printf("  Y verdict: %s (%s)\n", v.at("Y").status.c_str(), v.at("Y").reason.c_str());
  EXPECT_TRUE(has_status(v.at("Y"), "converged"));
  EXPECT_TRUE(v.at("Y").stderr_meaningful);
  expect_within(r, "Y_fit_systematic", 0.0, 0.03);
  const auto e = obs::fit_contact_exponent(r.report, "");
  ASSERT_TRUE(e.resolved);
  std::printf("  local exponent %.4f +- %.4f over [%.1e, %.1e)\n", e.exponent, e.stderr_of_exponent, e.delta_lo, e.delta_hi);
  EXPECT_NEAR(e.exponent, 0.0, kSigmas * e.stderr_of_exponent);
  EXPECT_LT(e.stderr_of_exponent, 0.02);
  EXPECT_LE(e.delta_lo, 1e-4);
  const auto& rows = r.report.arrays.at("g_contact_log");
  const std::size_t B = rows.size() / 31;
  double chi2 = 0.0;
  int dof = 0;
  for (int k = 1; k <= 25; ++k) {
    if (obs::contact_log_row_edges(k).first < e.delta_lo * (1 - 1e-9)) continue;
    std::vector<double> g;
    for (std::size_t b = 0; b < B; ++b) g.push_back(rows[b * 31 + static_cast<std::size_t>(k)]);
    const Estimate est = estimate(g);
    chi2 += (est.mean - chiE) * (est.mean - chiE) / (est.stderr_of_mean * est.stderr_of_mean);
    ++dof;
  }
  const double p_flat = chi_square_p_value(chi2, dof);
  std::printf("  log-grid g flat at chi_E: chi2 = %.1f for %d bins, p = %.3f\n", chi2, dof, p_flat);
  EXPECT_GT(p_flat, 1e-3);
  EXPECT_GE(dof, 10);
  const double n = r.units.number_density;
  for (int M = 4; M >= 2; --M) {
    const double delta = std::pow(10.0, -M);
    const std::string name = "n_contact_1em" + std::to_string(M);
    expect_within(get(r, name), 2.0 * std::numbers::pi * n * chiE * delta * (1.0 + 0.5 * delta),
                  0.1 * 2.0 * std::numbers::pi * n * chiE * delta, name);
  }
}

}  // namespace

// Elastic disks, phi = 0.05, N = 1000 (no driving; T = T_E = 1 exactly): molecular chaos holds,
// so every collisional average equals its Maxwellian value up to the exact finite-N correction,
// P(b) is uniform, b_nm = B_nm = 1 (times the finite-N factor of the velocity moments), the
// static and dynamic contact values equal chi_E, and there are no noise-induced recollisions.
TEST(ElasticLimit, CollisionalStatisticsAreMolecularChaos) {
  const int N = 1000, d = 2;
  const Measured r = run_point(1.0, 0.05, N, 4000.0, 11,
                          {"velocity", "rates", "moments", "collisional", "structure", "recollisions"});
  namespace mc = microcanonical;
  std::printf("elastic phi = 0.05, N = %d, %zu batches\n", N, r.report.series.at("T").size());

  // Collisional averages (eq. averages with a2 = 0; finite-N values tend to them, unit-tested).
  expect_within(r, "g2_coll", mc::coll_g_power(2.0, N, d), 0.005);
  expect_within(r, "gstar2_coll", mc::coll_g_power(2.0, N, d), 0.005);  // alpha = 1: g* = g
  expect_within(r, "G2_coll", mc::coll_G_squared(N, d), 0.002);
  expect_within(r, "c1sq_coll", mc::coll_c1_squared(N, d), 0.002);
  expect_within(r, "c1c2_coll", mc::coll_c1_dot_c2(N, d), 0.002);
  expect_within(r, "c1starc2star_coll", mc::coll_c1_dot_c2(N, d), 0.002);
  expect_within(r, "gn2_coll", theory::coll_gn_squared(0.0, d) * mc::coll_g_power(2.0, N, d) /
                                   theory::coll_g_squared(0.0, d), 0.005);
  expect_within(r, "cos_psi12_coll", mc::coll_cos_psi12(N, d), 0.002);
  expect_within(r, "psi12_deg_coll", mc::coll_psi12_degrees(N, d), 0.2);
  expect_within(r, "b_coll", theory::coll_impact_parameter(d), 0.001);
  expect_within(r, "sqrt1mb2_coll", theory::coll_abs_cos_theta(d), 0.001);
  expect_within(r, "c1c2_over_g_coll", mc::coll_c1_dot_c2_over_g(N, d), 0.002);
  expect_within(r, "c1c2_over_gcos_coll", mc::coll_c1_dot_c2_over_abs_gn(N, d), 0.003);

  // P(b) uniform (eq. b3): chi-square over the 50 bins, p > 0.001.
  const Histogram& Pb = r.report.histograms.at("P_b");
  EXPECT_EQ(Pb.underflow + Pb.overflow, 0u);
  const double total = static_cast<double>(Pb.total()), expected = total / static_cast<double>(Pb.counts.size());
  double chi2 = 0.0;
  for (auto c : Pb.counts) chi2 += (static_cast<double>(c) - expected) * (static_cast<double>(c) - expected) / expected;
  const double p = chi_square_p_value(chi2, static_cast<double>(Pb.counts.size() - 1));
  std::printf("  P(b) uniform: chi2 = %.1f for %zu dof, p = %.3f (%.0f collisions)\n", chi2, Pb.counts.size() - 1,
              p, total);
  EXPECT_GT(p, 1e-3);

  // Reduced moments: b_nm = B_nm (T = T_E = 1) = (omega/omega_E) <g^{n-1}>/<g^{n-1}>^E, i.e. 1 up
  // to the finite-N factors of <|g|> (the collision rate) and <g^{n-1}>_coll; the |cos| parts are
  // exact. B_n_0 is the plain mean of a heavy-tailed average, whose error bar stands here (the
  // verdicts below).
  const double rate_factor = mc::pair_mean_g(N, d) / (std::sqrt(2.0) * std::tgamma((d + 1) / 2.0) / std::tgamma(d / 2.0));
  for (int n = 0; n < 5; ++n) {
    const double k = n - 1.0;
    const double velocity_factor = mc::coll_g_power(k, N, d) / theory::coll_avg_E_gn_cosm(n - 1, 0, d);
    for (int m = 0; m < 5; ++m) {
      const std::string nm = std::to_string(n) + "_" + std::to_string(m);
      expect_within(r, "b_" + nm, rate_factor * velocity_factor, 0.003);
      expect_identity(r, "b_" + nm, "B_" + nm, [](double B) { return B; }, 1e-9);
    }
  }
  expect_identity(r, "B_1_1", "omega_over_omegaE_T", [](double x) { return x; }, 1e-12);
  expect_identity(r, "B_2_2", "pex_over_pexE", [](double x) { return x; }, 1e-9);

  // Molecular chaos: the density of |v12.n| is linear near 0 (beta = 1), so every average of
  // 1/|v12.n| converges and its error bar stands (the variance of 1/|v12.n| is log-divergent).
  for (const char* name : {"B_0_0", "b_4_0", "chi_minus", "c1c2_dyn_minus", "c1c2_over_gcos_coll"}) {
    ASSERT_TRUE(r.verdicts.contains(name)) << name;
    const Verdict& v = r.verdicts.at(name);
    EXPECT_TRUE(has_status(v, "converged")) << name << ": " << v.reason;
    EXPECT_TRUE(v.stderr_meaningful) << name;
  }
  std::printf("  verdict: %s\n", r.verdicts.at("B_0_0").reason.c_str());

  // Static structure: Y, Y(-), Y(+) = g(sigma) = chi_E in equilibrium (Verlet-Levesque is accurate
  // to ~1e-5 at phi = 0.05, far below the error bar); <c1.c2>(r) = <c1.c2>_pairs = -d/(2N) at every r.
  const double chiE = theory::chi_E(0.05, d);
  expect_within(r, "Y", chiE, 0.02);
  expect_within(r, "Y_minus", chiE, 0.02);
  expect_within(r, "Y_plus", chiE, 0.02);
  expect_within(r, "c1c2_contact", mc::pair_c1_dot_c2(N, d), 0.01);
  // Dynamic: chi_minus = chi_E B_0_0; <c1.c2>_dyn = <c1.c2>_dyn(-) = <c1.c2>_pairs at alpha = 1.
  expect_within(r, "chi_minus", chiE * rate_factor * mc::coll_g_power(-1.0, N, d) /
                                    theory::coll_avg_E_gn_cosm(-1, 0, d), 0.003);
  expect_within(r, "c1c2_dyn_minus", mc::pair_c1_dot_c2(N, d), 0.002);
  expect_identity(r, "c1c2_dyn", "c1c2_dyn_minus", [](double x) { return x; }, 1e-12);
  expect_flat_at_contact(r, chiE);

  // Single particle: a2 and a3 of the microcanonical distribution (a2 = -1/N + O(1/N^2)).
  expect_within(r, "a2", mc::a2(N, d), 0.003);
  expect_within(r, "a3", mc::a3(N, d), 0.003);
  // p/p_E = Z/Z_E at T = 1, the excess part scaled like B_2_2 (rate factor x <g>_coll factor).
  const double ZE = theory::Z_E(1.0, 0.05, d);
  const double B22 = rate_factor * mc::coll_g_power(1.0, N, d) / theory::coll_avg_E_gn_cosm(1, 0, d);
  expect_within(r, "p_over_pE", (1.0 + (ZE - 1.0) * B22) / ZE, 0.001);

  // No driving, no noise-induced recollisions: R0 = 0 exactly.
  for (double x : r.report.series.at("R0")) EXPECT_EQ(x, 0.0);
  std::printf("  R1 = %.4f +- %.1e (phi = 0.05)\n", get(r, "R1").mean, get(r, "R1").stderr_of_mean);
}

// Driven, alpha = 0.7, phi = 0.2, N = 1000, K = 10 synchronous kicks per mean free time with the
// mean kick removed: the exact identities B_1_1 = omega/omega_E, B_3_3 = Gamma/Gamma_E(T_E) =
// (1 - 1/N) energy_balance, B_2_2 = p_ex/p_ex,E, chi_minus = chi_E B_0_0 hold per batch, and the
// steady state gives B_3_3 = 1 - 1/N (the injected power is (1 - 1/N) N (d/2) xi0^2, params.hpp).
TEST(DrivenState, ExactIdentitiesAndEnergyBalance) {
  const int N = 1000;
  const double alpha = 0.7, phi = 0.2;
  const Measured r = run_point(alpha, phi, N, 2000.0, 5, {"rates", "moments", "structure", "recollisions"});
  std::printf("driven alpha = %.1f phi = %.1f, N = %d\n", alpha, phi, N);
  expect_identity(r, "B_1_1", "omega_over_omegaE", [](double x) { return x; }, 1e-12);
  const double removed = 1.0 - 1.0 / N;
  expect_identity(r, "B_3_3", "energy_balance", [&](double x) { return removed * x; }, 1e-9);
  expect_identity(r, "B_3_3", "Gamma_over_GammaE", [](double x) { return x; }, 1e-9);
  expect_identity(r, "B_2_2", "pex_over_pexE", [](double x) { return x; }, 1e-9);
  const double chiE = theory::chi_E(phi, 2);
  expect_identity(r, "chi_minus", "B_0_0", [&](double x) { return chiE * x; }, 1e-9);
  expect_identity(r, "chi_minus_cut0p01", "B_0_0_cut0p01", [&](double x) { return chiE * x; }, 1e-9);
  expect_within(r, "B_3_3", removed, 0.005);
  expect_within(r, "Gamma_over_GammaE", removed, 0.005);

  // Eq. a22's postcollision term from the collisions, ((1-alpha)/4) <g_n>/<1/g_n>, against its
  // B-moment form ((1-alpha)/4)(T_E/T) B_2_2/B_0_0 (exact at constant T; here T varies by a few
  // 1e-3 within a batch and the velocities are reduced per collision, so agreement to 1e-2).
  const auto& dyn = r.report.series.at("c1c2_dyn");
  const auto& pre = r.report.series.at("c1c2_dyn_minus");
  const auto& B22 = r.report.series.at("B_2_2");
  const auto& B00 = r.report.series.at("B_0_0");
  const auto& T = r.report.series.at("T");
  for (std::size_t k = 0; k < dyn.size(); ++k) {
    const double post_B = 0.25 * (1.0 - alpha) / T[k] * B22[k] / B00[k];
    EXPECT_NEAR(dyn[k] - pre[k], post_B, 1e-2 * post_B) << k;
  }

  // Recollisions (paper, Table: phi = 0.2, N = 5000, a faster drive): R0 = 4%, R1 = 15% at
  // alpha = 0.6 and 0.15%, 7% at alpha = 0.95. A sanity bracket for alpha = 0.7, not a validation.
  const double R0 = get(r, "R0").mean, R1 = get(r, "R1").mean;
  std::printf("  R0 = %.4f +- %.1e, R1 = %.4f +- %.1e\n", R0, get(r, "R0").stderr_of_mean, R1,
              get(r, "R1").stderr_of_mean);
  EXPECT_GT(R0, 0.0015);
  EXPECT_LT(R0, 0.04);
  EXPECT_GT(R1, 0.07);
  EXPECT_LT(R1, 0.15);
}

// alpha = 0, phi = 0.05, K = 10 with the rotation-no-recollision guard: a quarter of the
// collisions have |v12.n| < 0.1 v_E, and the density of |v12.n| near 0 is far from linear (its
// local exponent beta is about -0.45 between 0.01 and 0.1 v_E and rises to about 0.1-0.2 below
// 1e-3 v_E). So the averages of 1/|v12.n| are at best barely convergent with an infinite variance:
// the verdict marks their error bars as not meaningful, and the cut values are finite and grow as
// the cutoff falls, as they must where the density near 0 is less than linear.
TEST(StronglyInelastic, AveragesOfTheInverseNormalSpeedHaveNoErrorBar) {
  const Measured r = run_point(0.0, 0.05, 256, 300.0, 3, {"moments", "structure", "collisional"}, 10.0,
                               GuardKind::RotationNoRecollision);
  std::printf("alpha = 0, phi = 0.05, N = 256, K = 10, rotation-no-recollision\n");
  for (const char* name : {"B_0_0", "b_0_0", "B_2_0", "chi_minus", "c1c2_dyn_minus", "c1c2_dyn", "c1c2_over_gcos_coll"}) {
    ASSERT_TRUE(r.verdicts.contains(name)) << name;
    const Verdict& v = r.verdicts.at(name);
    EXPECT_TRUE(has_status(v, "divergent") || has_status(v, "infinite variance")) << name << ": " << v.reason;
    EXPECT_FALSE(v.stderr_meaningful) << name;
  }
  std::printf("  verdict: %s: %s\n", r.verdicts.at("B_0_0").status.c_str(), r.verdicts.at("B_0_0").reason.c_str());
  ASSERT_TRUE(r.verdicts.contains("B_0_0_cut0p01"));
  EXPECT_TRUE(has_status(r.verdicts.at("B_0_0_cut0p01"), "cutoff-dependent"));
  EXPECT_TRUE(r.verdicts.at("B_0_0_cut0p01").stderr_meaningful);
  // The scan: each cut value several of its standard errors above the one at the next larger
  // cutoff, and far below the plain mean.
  const char* scan[] = {"B_0_0_cut0p1", "B_0_0_cut0p03", "B_0_0_cut0p01", "B_0_0_cut0p003"};
  for (int j = 0; j < 4; ++j)
    std::printf("  %-16s %8.3f +- %.3f  (frac below: %.4f)\n", scan[j], get(r, scan[j]).mean,
                get(r, scan[j]).stderr_of_mean,
                get(r, std::string("frac_gn_below_") + (std::string(scan[j]).substr(9))).mean);
  std::printf("  B_0_0 (plain)    %8.3f\n", get(r, "B_0_0").mean);
  for (int j = 1; j < 4; ++j) {
    const Estimate &lo = get(r, scan[j - 1]), &hi = get(r, scan[j]);
    EXPECT_GT(hi.mean - lo.mean, kSigmas * std::hypot(lo.stderr_of_mean, hi.stderr_of_mean)) << scan[j];
  }
  EXPECT_GT(get(r, "B_0_0").mean, get(r, "B_0_0_cut0p003").mean);
  EXPECT_GT(get(r, "frac_gn_below_0p1").mean, 0.1);
}

// Completely inelastic disks (alpha = 0, phi = 0.05, K = 10, the no-recollision rotation guard):
// g has no plateau at contact. After a collision the pair slides at contact and separates only by
// the guard's small rotation and the kicks, so g keeps growing toward contact down to 1e-7 sigma,
// almost entirely through receding pairs. The verdict on Y is "divergent" and its error bar is not
// one. Reference exponents: the same point with N = 1024, 3000 collisions per particle, seed 1
// (docs/observables.md, "Contact"); bands of 3 combined SE, the test's own SE capped.
TEST(ContactDivergence, CompletelyInelasticHasNoPlateau) {
  Measured r;
  r.model.N = 512;
  r.model.phi = 0.05;
  r.model.alpha = 0.0;
  r.model.kicks_per_collision = 10.0;
  r.units = derive_units(r.model);
  RunControl c;
  c.equilibration = 50.0;
  c.production = 300.0;
  c.batches = 16;
  c.sample_interval = 0.05;
  c.observables = {"structure"};
  c.guard.kind = GuardKind::RotationNoRecollision;
  PointResult p;
  p.model = r.model;
  p.units = r.units;
  p.replicas.push_back({0, 0, run_replica(r.model, c, StreamKey{7, 0, 0})});
  ASSERT_FALSE(p.replicas[0].outcome.failed) << p.replicas[0].outcome.error;
  merge_replicas(p);
  r.report = p.merged;
  r.est = point_estimates(p);
  const Verdicts v = diagnose(p);
  for (const char* name : {"Y", "Y_plus", "Y_fit_systematic", "c1c2_contact"}) {
    ASSERT_TRUE(v.count(name)) << name;
    std::printf("  %s: %s (%s)\n", name, v.at(name).status.c_str(), v.at(name).reason.c_str());
    EXPECT_TRUE(has_status(v.at(name), "divergent")) << name;
    EXPECT_FALSE(v.at(name).stderr_meaningful) << name;
  }
  struct Band {
    const char* side;
    double delta_hi, delta_min, reference, reference_se;
  };
  for (const Band& b : {Band{"", 1e-2, 1e-6, kNoPlateauExponent, kNoPlateauExponentSE},
                        Band{"", 1e-4, 1e-6, kNoPlateauNearExponent, kNoPlateauNearExponentSE}}) {
    const auto e = obs::fit_contact_exponent(r.report, b.side, b.delta_hi, b.delta_min);
    ASSERT_TRUE(e.resolved) << b.delta_hi;
    std::printf("  local exponent %.4f +- %.4f over [%.0e, %.0e) (reference %.4f +- %.4f)\n", e.exponent,
                e.stderr_of_exponent, e.delta_lo, e.delta_hi, b.reference, b.reference_se);
    EXPECT_NEAR(e.delta_lo, b.delta_min, 1e-3 * b.delta_min);
    EXPECT_LT(e.stderr_of_exponent, 0.03);
    EXPECT_NEAR(e.exponent, b.reference, kSigmas * std::hypot(e.stderr_of_exponent, b.reference_se));
  }
  // The divergence sits in the receding pairs: their g exceeds the approaching pairs' by far.
  const auto plus = obs::fit_contact_exponent(r.report, "_plus", 1e-2, 1e-6);
  const auto minus = obs::fit_contact_exponent(r.report, "_minus", 1e-2, 1e-6);
  EXPECT_GT(plus.g_lo, 10.0 * minus.g_lo);
  EXPECT_GT(plus.exponent - minus.exponent, kSigmas * std::hypot(plus.stderr_of_exponent, minus.stderr_of_exponent));
}
