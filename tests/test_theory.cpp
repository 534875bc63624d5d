// Kinetic-theory formulas (include/kickgas/theory.hpp) against direct evaluations of their definitions:
// Monte Carlo over Maxwellian pairs with a fixed seed, and deterministic quadrature over the
// Sonine-corrected velocity distribution. docs/theory.md explains the derivations being checked.
//
// Monte Carlo tolerance: 4 standard errors of the estimate, computed from the same sample. A
// collisional average sum(w A)/sum(w) has SE^2 = sum w^2 (A - mean)^2 / (sum w)^2 (delta method for a
// ratio of sums of independent samples). The seeds are fixed, so the outcome is deterministic; 4 SE
// keeps the chance that a correct formula fails a given check at about 6e-5 for any other seed.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "kickgas/observable_info.hpp"
#include "kickgas/theory.hpp"

namespace th = kickgas::theory;

namespace {

constexpr double pi = std::numbers::pi;

// The Enskog hemisphere moment M^E_nm(T) = chi_E v0^n 2^{n/2} Gamma((d+n)/2) Gamma((m+1)/2) / (sqrt(pi)
// Gamma((d+m)/2)) (eq. Mnm with f2 = chi_E f f; printed eq. a3 is correct). Not a library function:
// kickgas works with its ratios, coll_avg_E_gn_cosm; the tests below check both against the definition.
double ME_nm(int n, int m, double T, double phi, int d) {
  if (n + d <= 0 || m <= -1) throw std::domain_error("ME_nm diverges unless n > -d and m > -1");
  return th::chi_E(phi, d) * std::pow(2.0 * T, 0.5 * n) * std::pow(2.0, 0.5 * n) * std::tgamma(0.5 * (d + n)) *
         std::tgamma(0.5 * (m + 1.0)) / (std::sqrt(pi) * std::tgamma(0.5 * (d + m)));
}

// B_nm from a reduced collisional average (eqs. a6, a10), as observables/moments.hpp forms it.
double reduced_moment_B(int n, int m, double omega_over_omegaE, double T_over_TE, double coll_avg, int d) {
  return omega_over_omegaE * std::pow(T_over_TE, 0.5 * (n - 1)) * coll_avg / th::coll_avg_E_gn_cosm(n - 1, m - 1, d);
}

// ---- Small vector helpers (third component unused in 2D) ------------------------------------------

using Vec = std::array<double, 3>;
// x^n for small integer n (also negative), cheaper than std::pow in the sampling loops.
double ipow(double x, int n) {
  double result = 1.0;
  for (int k = 0; k < std::abs(n); ++k) result *= x;
  return n < 0 ? 1.0 / result : result;
}

double dot(const Vec& a, const Vec& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec add(const Vec& a, const Vec& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
Vec sub(const Vec& a, const Vec& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec scaled(const Vec& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }

// Second Sonine polynomial at x = c^2, written out from eq. expansion (independent of the library's).
double S2(double x, int d) {
  const double dd = d;
  return 0.5 * x * x - 0.5 * (dd + 2.0) * x + dd * (dd + 2.0) / 8.0;
}

// ---- Weighted Monte Carlo mean with its standard error ----------------------------------------------

class WeightedMean {
 public:
  void add(double weight, double value) {
    sum_w_ += weight;
    sum_wa_ += weight * value;
    sum_w2_ += weight * weight;
    sum_w2a_ += weight * weight * value;
    sum_w2a2_ += weight * weight * value * value;
  }
  double mean() const { return sum_wa_ / sum_w_; }
  double standard_error() const {
    const double mu = mean();
    const double spread = sum_w2a2_ - 2.0 * mu * sum_w2a_ + mu * mu * sum_w2_;
    return std::sqrt(std::max(spread, 0.0)) / sum_w_;
  }

 private:
  double sum_w_ = 0.0, sum_wa_ = 0.0, sum_w2_ = 0.0, sum_w2a_ = 0.0, sum_w2a2_ = 0.0;
};

#define EXPECT_WITHIN_4SE(estimate, expected) \
  EXPECT_NEAR((estimate).mean(), (expected), 4.0 * (estimate).standard_error())

// ---- Monte Carlo sampler of precollision pairs -------------------------------------------------------

struct PairSample {
  Vec c1, c2, s;  // reduced velocities and the contact unit vector, g.s < 0
  Vec g;          // c1 - c2
  double gn;      // g.s (negative)
};

// c1, c2 from the Maxwellian pi^{-d/2} exp(-c^2) (components N(0, 1/2)); sigma-hat uniform on the unit
// sphere and reflected into the precollision hemisphere g.s < 0 (which keeps it uniform there). The
// caller weights each sample by |g.s| (times any extra factor of f2) to form collisional averages, or
// uses unit weights for hemisphere averages.
template <class F>
void for_each_precollision_pair(int d, std::size_t count, std::uint64_t seed, F&& visit) {
  std::mt19937_64 engine(seed);
  std::normal_distribution<double> velocity(0.0, std::sqrt(0.5));
  std::normal_distribution<double> direction(0.0, 1.0);
  for (std::size_t i = 0; i < count; ++i) {
    PairSample p{};
    for (int k = 0; k < d; ++k) {
      p.c1[k] = velocity(engine);
      p.c2[k] = velocity(engine);
      p.s[k] = direction(engine);
    }
    p.s = scaled(p.s, 1.0 / std::sqrt(dot(p.s, p.s)));
    p.g = sub(p.c1, p.c2);
    p.gn = dot(p.g, p.s);
    if (p.gn > 0.0) {
      p.s = scaled(p.s, -1.0);
      p.gn = -p.gn;
    }
    visit(p);
  }
}

// Postcollision velocities: c1* = c1 - (1+alpha)/2 (g.s) s, c2* = c2 + (1+alpha)/2 (g.s) s.
std::array<Vec, 2> postcollision(const PairSample& p, double alpha) {
  const Vec kick = scaled(p.s, 0.5 * (1.0 + alpha) * p.gn);
  return {sub(p.c1, kick), add(p.c2, kick)};
}

// ---- Gauss-Legendre quadrature -------------------------------------------------------------------

struct QuadratureRule {
  std::vector<double> x, w;
};

QuadratureRule gauss_legendre(int n, double a, double b) {
  QuadratureRule rule;
  for (int i = 0; i < n; ++i) {
    double z = std::cos(pi * (i + 0.75) / (n + 0.5));
    double derivative = 0.0;
    for (int iteration = 0; iteration < 100; ++iteration) {
      double p0 = 1.0, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      derivative = n * (z * p1 - p0) / (z * z - 1.0);
      const double step = p1 / derivative;
      z -= step;
      if (std::abs(step) < 1e-16) break;
    }
    rule.x.push_back(0.5 * (a + b) + 0.5 * (b - a) * z);
    rule.w.push_back((b - a) / ((1.0 - z * z) * derivative * derivative));
  }
  return rule;
}

// Composite Gauss-Legendre: robust for the distributions, whose kinks sit inside some panels.
template <class F>
double integrate_panels(F&& f, double a, double b, int panels = 64, int nodes = 16) {
  double total = 0.0;
  const double width = (b - a) / panels;
  for (int p = 0; p < panels; ++p) {
    const QuadratureRule rule = gauss_legendre(nodes, a + p * width, a + (p + 1) * width);
    for (std::size_t i = 0; i < rule.x.size(); ++i) total += rule.w[i] * f(rule.x[i]);
  }
  return total;
}

// ---- Deterministic quadrature of collisional averages over the Sonine-corrected f ------------------

// For observables A_k(c1, c2, s) accumulates, over the precollision hemisphere with weight
// |g.s| phi(c1) phi(c2), the integrals of A_k, A_k Sigma, 1 and Sigma, Sigma = S2(c1^2) + S2(c2^2).
// To first order in a2, <A>_coll = A0 + a2 A1 with A0 = N0/D0 and A1 = N1/D0 - N0 D1/D0^2.
// Coordinates: g along the first (2D) or third (3D) axis, G at angle beta to it, sigma-hat at angle
// theta to -g-hat (and azimuth varphi in 3D). Each factor is integrated exactly or to ~1e-14: the radial
// integrands are polynomial x Gaussian on [0, 12] and [0, 6]; the angular ones are polynomials in
// cos beta, cos theta (3D) or trigonometric polynomials (periodic trapezoid rules).
template <std::size_t K>
struct SonineAverages {
  std::array<double, K> N0{}, N1{};
  double D0 = 0.0, D1 = 0.0;
  double mean(std::size_t k) const { return N0[k] / D0; }
  double a2_slope(std::size_t k) const { return N1[k] / D0 - N0[k] * D1 / (D0 * D0); }
};

template <std::size_t K, class F>
SonineAverages<K> sonine_collision_quadrature(int d, F&& observables) {
  SonineAverages<K> sums;
  const QuadratureRule g_rule = gauss_legendre(40, 0.0, 12.0);
  const QuadratureRule G_rule = gauss_legendre(32, 0.0, 6.0);
  auto accumulate = [&](double measure, const PairSample& p) {
    const double sigma = S2(dot(p.c1, p.c1), d) + S2(dot(p.c2, p.c2), d);
    const double w = measure * std::abs(p.gn);
    const std::array<double, K> a = observables(p);
    for (std::size_t k = 0; k < K; ++k) {
      sums.N0[k] += w * a[k];
      sums.N1[k] += w * a[k] * sigma;
    }
    sums.D0 += w;
    sums.D1 += w * sigma;
  };
  for (std::size_t ig = 0; ig < g_rule.x.size(); ++ig) {
    const double g = g_rule.x[ig];
    for (std::size_t iG = 0; iG < G_rule.x.size(); ++iG) {
      const double G = G_rule.x[iG];
      const double radial = g_rule.w[ig] * G_rule.w[iG] * ipow(g * G, d - 1) * std::exp(-0.5 * g * g - 2.0 * G * G);
      if (d == 2) {
        constexpr int n_beta = 32;
        const QuadratureRule theta_rule = gauss_legendre(24, -0.5 * pi, 0.5 * pi);
        for (int ib = 0; ib < n_beta; ++ib) {
          const double beta = 2.0 * pi * ib / n_beta;
          const Vec gv{g, 0.0, 0.0}, Gv{G * std::cos(beta), G * std::sin(beta), 0.0};
          for (std::size_t it = 0; it < theta_rule.x.size(); ++it) {
            const double theta = theta_rule.x[it];
            PairSample p{};
            p.g = gv;
            p.c1 = add(Gv, scaled(gv, 0.5));
            p.c2 = sub(Gv, scaled(gv, 0.5));
            p.s = {-std::cos(theta), std::sin(theta), 0.0};
            p.gn = dot(p.g, p.s);
            accumulate(radial * (2.0 * pi / n_beta) * theta_rule.w[it], p);
          }
        }
      } else {
        constexpr int n_phi = 16;
        const QuadratureRule x_rule = gauss_legendre(12, -1.0, 1.0);   // x = cos beta
        const QuadratureRule mu_rule = gauss_legendre(12, 0.0, 1.0);   // mu = cos theta
        for (std::size_t ix = 0; ix < x_rule.x.size(); ++ix) {
          const double x = x_rule.x[ix];
          const Vec gv{0.0, 0.0, g}, Gv{G * std::sqrt(1.0 - x * x), 0.0, G * x};
          for (std::size_t im = 0; im < mu_rule.x.size(); ++im) {
            const double mu = mu_rule.x[im], sin_theta = std::sqrt(1.0 - mu * mu);
            for (int ip = 0; ip < n_phi; ++ip) {
              const double varphi = 2.0 * pi * ip / n_phi;
              PairSample p{};
              p.g = gv;
              p.c1 = add(Gv, scaled(gv, 0.5));
              p.c2 = sub(Gv, scaled(gv, 0.5));
              p.s = {sin_theta * std::cos(varphi), sin_theta * std::sin(varphi), -mu};
              p.gn = dot(p.g, p.s);
              accumulate(radial * x_rule.w[ix] * mu_rule.w[im] * (2.0 * pi / n_phi), p);
            }
          }
        }
      }
    }
  }
  return sums;
}

double abs_cos_theta(const PairSample& p) { return std::abs(p.gn) / std::sqrt(dot(p.g, p.g)); }

}  // namespace

// ---- Geometry, equation of state, collision frequency ----------------------------------------------

TEST(TheoryGeometry, SphereSurfacesAndPackingFraction) {
  EXPECT_NEAR(th::omega_d(2), 2.0 * pi, 1e-14);
  EXPECT_NEAR(th::omega_d(3), 4.0 * pi, 1e-14);
  // phi = n x (volume of a sphere of radius 1/2): pi n/4 (2D), pi n/6 (3D).
  EXPECT_NEAR(th::number_density(pi / 4.0, 2), 1.0, 1e-14);
  EXPECT_NEAR(th::number_density(pi / 6.0, 3), 1.0, 1e-14);
  EXPECT_THROW(th::omega_d(4), std::invalid_argument);
  EXPECT_THROW(th::chi_E(0.1, 1), std::invalid_argument);
}

TEST(TheoryEquationOfState, EnskogAtAlphaOneIsHendersonAndCarnahanStarling) {
  for (double phi : {0.0, 0.05, 0.2, 0.4, 0.6}) {
    EXPECT_NEAR(th::Z_E(1.0, phi, 2), (1.0 + phi * phi / 8.0) / ((1.0 - phi) * (1.0 - phi)), 1e-12);
    EXPECT_NEAR(th::Z_E(1.0, phi, 3), (1.0 + phi + phi * phi - phi * phi * phi) / std::pow(1.0 - phi, 3), 1e-12);
    for (int d : {2, 3}) EXPECT_NEAR(th::Z_E(1.0, phi, d), th::Z_elastic_reference(phi, d), 1e-12);
  }
  EXPECT_NEAR(th::chi_E(0.3, 2), (1.0 - 7.0 * 0.3 / 16.0) / (0.7 * 0.7), 1e-14);
  EXPECT_NEAR(th::chi_E(0.3, 3), 1.7 / (2.0 * 0.343), 1e-14);
  // Inelastic: the collisional transfer scales with (1 + alpha)/2.
  EXPECT_NEAR(th::Z_E(0.0, 0.2, 2) - 1.0, 0.5 * (th::Z_E(1.0, 0.2, 2) - 1.0), 1e-14);
}

TEST(TheoryCollisionFrequency, TextbookDiluteRatesPerParticle) {
  // Per-particle rates <v>/lambda: 2D 2 n sigma sqrt(pi T/m), 3D 4 n sigma^2 sqrt(pi T/m).
  const double T = 1.7, phi = 0.1;
  EXPECT_NEAR(th::omega0(T, phi, 2), 2.0 * th::number_density(phi, 2) * std::sqrt(pi * T), 1e-12);
  EXPECT_NEAR(th::omega0(T, phi, 3), 4.0 * th::number_density(phi, 3) * std::sqrt(pi * T), 1e-12);
  for (int d : {2, 3}) EXPECT_NEAR(th::omegaE(T, phi, d), th::chi_E(phi, d) * th::omega0(T, phi, d), 1e-12);
}

TEST(TheoryEnskogState, NoiseStrengthIsTheEnskogLossAtTE) {
  for (int d : {2, 3})
    for (double alpha : {0.0, 0.3, 0.9, 0.99})
      for (double phi : {0.05, 0.4})
        for (double TE : {0.25, 1.0, 3.0}) {
          const double xi0sq = th::xi0_squared_for_TE(TE, alpha, phi, d);
          EXPECT_NEAR(th::Gamma_E(TE, alpha, phi, d), xi0sq, 1e-12 * xi0sq);
          // eq. T-Ensk: T_E = [xi0^2 sqrt(pi) / (2 gamma0 Omega_d chi_E n)]^{2/3}.
          const double denominator = 2.0 * th::gamma0(alpha, d) * th::omega_d(d) * th::chi_E(phi, d) * th::number_density(phi, d);
          EXPECT_NEAR(std::pow(xi0sq * std::sqrt(pi) / denominator, 2.0 / 3.0), TE, 1e-12 * TE);
        }
}

// ---- Enskog hemisphere moments -----------------------------------------------------------------------

TEST(TheoryMoments, EnskogMomentsMatchMonteCarlo) {
  // M^E_nm(T) = (2/Omega_d) chi_E int f f int_hemisphere v12^n |cos|^m = chi_E v0^n E[g^n |cos|^m | g.s<0]
  // with sigma-hat uniform on the hemisphere (unit weights).
  const double T = 0.7, phi = 0.2;
  const std::vector<std::array<int, 2>> nm = {{1, 0}, {1, 1}, {2, 2}, {3, 3}, {4, 1}, {0, 2}, {2, 0}};
  for (int d : {2, 3}) {
    SCOPED_TRACE(d);
    std::vector<WeightedMean> estimate(nm.size());
    for_each_precollision_pair(d, 400000, 11 + d, [&](const PairSample& p) {
      const double g = std::sqrt(dot(p.g, p.g)), mu = abs_cos_theta(p);
      for (std::size_t k = 0; k < nm.size(); ++k) estimate[k].add(1.0, ipow(g, nm[k][0]) * ipow(mu, nm[k][1]));
    });
    const double chi = th::chi_E(phi, d), v0 = std::sqrt(2.0 * T);
    for (std::size_t k = 0; k < nm.size(); ++k) {
      SCOPED_TRACE(nm[k][0] * 10 + nm[k][1]);
      const double scale = chi * std::pow(v0, nm[k][0]);
      EXPECT_NEAR(estimate[k].mean() * scale, ME_nm(nm[k][0], nm[k][1], T, phi, d), 4.0 * estimate[k].standard_error() * scale);
    }
    EXPECT_NEAR(ME_nm(0, 0, T, phi, d), chi, 1e-13);  // M_00 is chi^(-) (eq. g-min)
  }
  EXPECT_THROW(ME_nm(-2, 0, 1.0, 0.1, 2), std::domain_error);
  EXPECT_THROW(ME_nm(0, -1, 1.0, 0.1, 2), std::domain_error);
}

TEST(TheoryMoments, MomentRatiosGiveCollisionalAverages) {
  // eq. a1: <v12^n |cos|^m>_coll = M_{n+1,m+1}/M_11, and <v12^n ...> = v0^n <g^n ...> in reduced units.
  const double T = 2.3, phi = 0.3;
  for (int d : {2, 3})
    for (int n = -d; n <= 5; ++n)
      for (int m = -1; m <= 5; ++m) {
        const double ratio = ME_nm(n + 1, m + 1, T, phi, d) / ME_nm(1, 1, T, phi, d);
        const double expected = std::pow(2.0 * T, 0.5 * n) * th::coll_avg_E_gn_cosm(n, m, d);
        EXPECT_NEAR(ratio, expected, 1e-12 * expected) << "d=" << d << " n=" << n << " m=" << m;
      }
}

TEST(TheoryMoments, ThermodynamicsFromMoments) {
  // omega = n sigma^{d-1} (Omega_d/2) M_11 (eq. omegadef); the first lines of eqs. press and gammadef
  // with f2 = chi_E f f are n (Omega_d/2) M_22/v0^2 and n v0 T (Omega_d/2) M_33/v0^3.
  const double T = 1.3, phi = 0.25, alpha = 0.6;
  for (int d : {2, 3}) {
    const double n = th::number_density(phi, d), half_sphere = 0.5 * th::omega_d(d), v0 = std::sqrt(2.0 * T);
    const double omega = th::omegaE(T, phi, d);
    EXPECT_NEAR(omega, n * half_sphere * ME_nm(1, 1, T, phi, d), 1e-12 * omega);
    EXPECT_NEAR(th::Z_E(alpha, phi, d) - 1.0,
                (1.0 + alpha) / (2.0 * d) * n * half_sphere * ME_nm(2, 2, T, phi, d) / (v0 * v0), 1e-12);
    EXPECT_NEAR(th::Gamma_E(T, alpha, phi, d),
                th::gamma0(alpha, d) * n * T * half_sphere * ME_nm(3, 3, T, phi, d) / (v0 * v0), 1e-12);
    // Enskog values give B_nm = 1.
    for (int nn = 0; nn <= 3; ++nn)
      for (int mm = 0; mm <= 3; ++mm)
        EXPECT_NEAR(reduced_moment_B(nn, mm, 1.0, 1.0, th::coll_avg_E_gn_cosm(nn - 1, mm - 1, d), d), 1.0, 1e-13);
  }
}

TEST(TheoryMoments, EnskogCollisionalAveragesMatchQuadrature) {
  // <g^n |cos|^m>^E_coll on a grid including negative powers, from the definition by quadrature.
  for (int d : {2, 3}) {
    constexpr std::size_t K = 5 * 4;
    auto sums = sonine_collision_quadrature<K>(d, [](const PairSample& p) {
      std::array<double, K> a{};
      const double g = std::sqrt(dot(p.g, p.g)), mu = abs_cos_theta(p);
      for (int n = -1; n <= 3; ++n)
        for (int m = -1; m <= 2; ++m) a[(n + 1) * 4 + (m + 1)] = ipow(g, n) * ipow(mu, m);
      return a;
    });
    for (int n = -1; n <= 3; ++n)
      for (int m = -1; m <= 2; ++m) {
        const double expected = th::coll_avg_E_gn_cosm(n, m, d);
        EXPECT_NEAR(sums.mean((n + 1) * 4 + (m + 1)), expected, 1e-11 * expected) << "d=" << d << " n=" << n << " m=" << m;
      }
  }
}

// ---- Molecular-chaos collisional averages, Maxwellian -----------------------------------------------

TEST(TheoryCollisionalAverages, MaxwellianAveragesMatchMonteCarlo) {
  const double alpha = 0.6;
  for (int d : {2, 3}) {
    SCOPED_TRACE(d);
    WeightedMean g2, G2, gn2, gstar2, c1sq, c1c2, c1c2_post, cos_psi, psi_deg, b, abs_cos, c1c2_over_g, c1c2_over_gn;
    const std::vector<std::array<int, 2>> nm = {{1, 0}, {2, 0}, {-1, 0}, {0, 1}, {1, 1}, {2, 2}, {-1, -1}, {1, -1}, {4, 0}};
    std::vector<WeightedMean> gn_cosm(nm.size());
    for_each_precollision_pair(d, 1000000, 1000 + d, [&](const PairSample& p) {
      const double w = std::abs(p.gn), g_sq = dot(p.g, p.g), g = std::sqrt(g_sq), mu = abs_cos_theta(p);
      const Vec G = scaled(add(p.c1, p.c2), 0.5);
      const auto [c1s, c2s] = postcollision(p, alpha);
      const Vec gs = sub(c1s, c2s);
      const double cos12 = dot(p.c1, p.c2) / std::sqrt(dot(p.c1, p.c1) * dot(p.c2, p.c2));
      g2.add(w, g_sq);
      G2.add(w, dot(G, G));
      gn2.add(w, p.gn * p.gn);
      gstar2.add(w, dot(gs, gs));
      c1sq.add(w, dot(p.c1, p.c1));
      c1c2.add(w, dot(p.c1, p.c2));
      c1c2_post.add(w, dot(c1s, c2s));
      cos_psi.add(w, cos12);
      psi_deg.add(w, std::acos(cos12) * 180.0 / pi);
      b.add(w, std::sqrt(std::max(0.0, 1.0 - mu * mu)));
      abs_cos.add(w, mu);
      c1c2_over_g.add(w, dot(p.c1, p.c2) / g);
      c1c2_over_gn.add(w, dot(p.c1, p.c2) / std::abs(p.gn));
      for (std::size_t k = 0; k < nm.size(); ++k) gn_cosm[k].add(w, ipow(g, nm[k][0]) * ipow(mu, nm[k][1]));
    });
    EXPECT_WITHIN_4SE(g2, th::coll_g_squared(0.0, d));
    EXPECT_WITHIN_4SE(G2, th::coll_G_squared(0.0, d));
    EXPECT_WITHIN_4SE(gn2, th::coll_gn_squared(0.0, d));
    EXPECT_WITHIN_4SE(gstar2, th::coll_gstar_squared(alpha, 0.0, d));
    EXPECT_WITHIN_4SE(c1sq, th::coll_c1_squared(0.0, d));
    EXPECT_WITHIN_4SE(c1c2, th::coll_c1_dot_c2(0.0, d));
    EXPECT_WITHIN_4SE(c1c2_post, th::coll_c1star_dot_c2star(alpha, 0.0, d));
    EXPECT_WITHIN_4SE(cos_psi, th::coll_cos_psi12(d));
    EXPECT_WITHIN_4SE(psi_deg, th::coll_psi12_degrees(d));
    EXPECT_WITHIN_4SE(b, th::coll_impact_parameter(d));
    EXPECT_WITHIN_4SE(abs_cos, th::coll_abs_cos_theta(d));
    EXPECT_WITHIN_4SE(c1c2_over_g, 0.0);  // exactly 0 under molecular chaos (theory.hpp)
    EXPECT_WITHIN_4SE(c1c2_over_gn, 0.0);
    for (std::size_t k = 0; k < nm.size(); ++k)
      EXPECT_WITHIN_4SE(gn_cosm[k], th::coll_avg_E_gn_cosm(nm[k][0], nm[k][1], d)) << "n=" << nm[k][0] << " m=" << nm[k][1];
    // The paper's printed <g*^2> = <g^2> - (1 - alpha^2) is far outside the errors.
    EXPECT_GT(std::abs(gstar2.mean() - (th::coll_g_squared(0.0, d) - (1.0 - alpha * alpha))), 50.0 * gstar2.standard_error());
  }
}

TEST(TheoryCollisionalAverages, KnownValues) {
  EXPECT_NEAR(th::coll_g_squared(0.0, 2), 3.0, 1e-15);
  EXPECT_NEAR(th::coll_c1_squared(0.0, 2), 1.25, 1e-15);
  EXPECT_NEAR(th::coll_c1_dot_c2(0.0, 2), -0.25, 1e-15);
  EXPECT_NEAR(th::coll_impact_parameter(2), 0.5, 1e-15);
  EXPECT_NEAR(th::coll_abs_cos_theta(2), pi / 4.0, 1e-15);
  EXPECT_NEAR(th::coll_abs_cos_theta(3), 2.0 / 3.0, 1e-15);
  // Paper (text below eq. averages): <cos psi12> = -0.233 in 2D.
  EXPECT_NEAR(th::coll_cos_psi12(2), -0.233, 5e-4);
  // High-precision values (mpmath, 20 digits, docs/theory.md).
  EXPECT_NEAR(th::coll_cos_psi12(2), -0.23340622603533051, 1e-12);
  EXPECT_NEAR(th::coll_cos_psi12(3), -0.16094757082487300, 1e-12);
  EXPECT_NEAR(th::coll_psi12_degrees(2), 107.13008769833314, 1e-9);
  EXPECT_NEAR(th::coll_psi12_degrees(3), 100.91883092036783, 1e-9);
}

// ---- First-order a2 corrections -------------------------------------------------------------------

TEST(TheoryCollisionalAverages, SonineCorrectionsMatchQuadrature) {
  const double alpha = 0.35;
  for (int d : {2, 3}) {
    SCOPED_TRACE(d);
    auto sums = sonine_collision_quadrature<8>(d, [&](const PairSample& p) {
      const Vec G = scaled(add(p.c1, p.c2), 0.5);
      const auto [c1s, c2s] = postcollision(p, alpha);
      const Vec gs = sub(c1s, c2s);
      return std::array<double, 8>{dot(p.g, p.g), dot(G, G), p.gn * p.gn, dot(gs, gs),
                                   dot(p.c1, p.c1), dot(p.c1, p.c2), dot(c1s, c2s), std::abs(p.gn)};
    });
    // The normalisation is omega (eq. omegadef): its relative a2 slope is the Sonine factor's.
    EXPECT_NEAR(sums.D1 / sums.D0, -1.0 / 16.0, 1e-12);  // omega = chi omega0 (1 - a2/16)
    // Pressure: omega <|g.s|>_coll has no a2 term (text above eq. pressmc), Gamma ~ omega <(g.s)^2> has 3/16.
    EXPECT_NEAR(sums.a2_slope(7) / sums.mean(7) + sums.D1 / sums.D0, 0.0, 1e-12);
    EXPECT_NEAR(sums.a2_slope(2) / sums.mean(2) + sums.D1 / sums.D0, 3.0 / 16.0, 1e-12);
    // The library is linear in a2: value at a2 = 0 and slope.
    const std::array<double (*)(double, int), 5> plain = {th::coll_g_squared, th::coll_G_squared, th::coll_gn_squared,
                                                        th::coll_c1_squared, th::coll_c1_dot_c2};
    const std::array<std::size_t, 5> index = {0, 1, 2, 4, 5};
    for (std::size_t k = 0; k < plain.size(); ++k) {
      EXPECT_NEAR(sums.mean(index[k]), plain[k](0.0, d), 1e-11) << "observable " << index[k];
      EXPECT_NEAR(sums.a2_slope(index[k]), plain[k](1.0, d) - plain[k](0.0, d), 1e-11) << "observable " << index[k];
    }
    EXPECT_NEAR(sums.mean(3), th::coll_gstar_squared(alpha, 0.0, d), 1e-11);
    EXPECT_NEAR(sums.a2_slope(3), th::coll_gstar_squared(alpha, 1.0, d) - th::coll_gstar_squared(alpha, 0.0, d), 1e-11);
    EXPECT_NEAR(sums.mean(6), th::coll_c1star_dot_c2star(alpha, 0.0, d), 1e-11);
    EXPECT_NEAR(sums.a2_slope(6), th::coll_c1star_dot_c2star(alpha, 1.0, d) - th::coll_c1star_dot_c2star(alpha, 0.0, d), 1e-11);
  }
  // The paper's 2D coefficients (eq. averages): 3(1 + a2/4), (1/2)(1 + a2/2), (5/4)(1 + 7a2/20), -(1/4)(1 - a2/4).
  EXPECT_NEAR(th::coll_g_squared(0.1, 2), 3.0 * (1.0 + 0.1 / 4.0), 1e-15);
  EXPECT_NEAR(th::coll_G_squared(0.1, 2), 0.5 * (1.0 + 0.1 / 2.0), 1e-15);
  EXPECT_NEAR(th::coll_c1_squared(0.1, 2), 1.25 * (1.0 + 0.7 * 0.1 / 2.0), 1e-15);
  EXPECT_NEAR(th::coll_c1_dot_c2(0.1, 2), -0.25 * (1.0 - 0.1 / 4.0), 1e-15);
}

TEST(TheoryCollisionalAverages, SonineCorrectionsMatchMonteCarloCovariance) {
  // d<A>_coll/da2 at a2 = 0 is the covariance of A with Sigma = S2(c1^2) + S2(c2^2) under the Maxwellian
  // collisional weight. Two passes over the same samples: means first, then the covariance as a
  // weighted mean of (A - <A>)(Sigma - <Sigma>).
  const int d = 2;
  constexpr std::size_t K = 4;
  auto observables = [](const PairSample& p) {
    const Vec G = scaled(add(p.c1, p.c2), 0.5);
    return std::array<double, K>{dot(p.g, p.g), dot(G, G), dot(p.c1, p.c1), p.gn * p.gn};
  };
  auto sigma_of = [&](const PairSample& p) { return S2(dot(p.c1, p.c1), d) + S2(dot(p.c2, p.c2), d); };
  std::array<WeightedMean, K> means;
  WeightedMean sigma_mean;
  for_each_precollision_pair(d, 600000, 77, [&](const PairSample& p) {
    const auto a = observables(p);
    for (std::size_t k = 0; k < K; ++k) means[k].add(std::abs(p.gn), a[k]);
    sigma_mean.add(std::abs(p.gn), sigma_of(p));
  });
  std::array<WeightedMean, K> covariance;
  for_each_precollision_pair(d, 600000, 77, [&](const PairSample& p) {
    const auto a = observables(p);
    const double ds = sigma_of(p) - sigma_mean.mean();
    for (std::size_t k = 0; k < K; ++k) covariance[k].add(std::abs(p.gn), (a[k] - means[k].mean()) * ds);
  });
  EXPECT_WITHIN_4SE(covariance[0], th::coll_g_squared(1.0, d) - th::coll_g_squared(0.0, d));
  EXPECT_WITHIN_4SE(covariance[1], th::coll_G_squared(1.0, d) - th::coll_G_squared(0.0, d));
  EXPECT_WITHIN_4SE(covariance[2], th::coll_c1_squared(1.0, d) - th::coll_c1_squared(0.0, d));
  EXPECT_WITHIN_4SE(covariance[3], th::coll_gn_squared(1.0, d) - th::coll_gn_squared(0.0, d));
}

// ---- Sonine coefficient a2 ---------------------------------------------------------------------------

TEST(TheorySonine, A2FromMomentEquationsByQuadrature) {
  // First Sonine approximation: the stationary moment equations with Fokker-Planck heating give
  // <Delta c^4> = (d+2) <Delta c^2> for the collisional changes Delta psi = psi(c1*) + psi(c2*) - psi(c1)
  // - psi(c2), averaged with weight |g.s| f f; linear in a2, a2 = ((d+2) N0[D2] - N0[D4]) / (N1[D4] -
  // (d+2) N1[D2]).
  for (int d : {2, 3})
    for (double alpha : {0.0, 0.5, 0.9}) {
      auto sums = sonine_collision_quadrature<2>(d, [&](const PairSample& p) {
        const auto [c1s, c2s] = postcollision(p, alpha);
        const double before2 = dot(p.c1, p.c1), before2b = dot(p.c2, p.c2);
        const double after2 = dot(c1s, c1s), after2b = dot(c2s, c2s);
        return std::array<double, 2>{after2 + after2b - before2 - before2b,
                                     after2 * after2 + after2b * after2b - before2 * before2 - before2b * before2b};
      });
      const double dd = d;
      const double a2 = ((dd + 2.0) * sums.N0[0] - sums.N0[1]) / (sums.N1[1] - (dd + 2.0) * sums.N1[0]);
      EXPECT_NEAR(th::a2_sonine(alpha, d), a2, 1e-11) << "d=" << d << " alpha=" << alpha;
    }
}

TEST(TheorySonine, A2ShapeAndCumulant) {
  for (int d : {2, 3}) {
    EXPECT_NEAR(th::a2_sonine(1.0, d), 0.0, 1e-15);
    EXPECT_NEAR(th::a2_sonine(1.0 / std::sqrt(2.0), d), 0.0, 1e-15);
    EXPECT_NEAR(th::a2_sonine(0.0, d), 16.0 / (73.0 + 56.0 * d), 1e-15);
    for (double alpha = 0.0; alpha <= 1.0; alpha += 0.05) {
      const double a2 = th::a2_sonine(alpha, d);
      EXPECT_LT(std::abs(a2), 0.1);
      if (alpha < 0.7) {
        EXPECT_GT(a2, 0.0);
      } else if (alpha > 0.71 && alpha < 0.999) {
        EXPECT_LT(a2, 0.0);
      }
    }
  }
  EXPECT_NEAR(th::sonine_S2(1.5, 2), S2(1.5, 2), 1e-15);
}

// ---- B-moment relations on a synthetic non-Enskog f2 ---------------------------------------------------

TEST(TheoryReducedMoments, RelationsHoldForSyntheticPairFunction) {
  // f2 = chi_E f(c1) f(c2) h with h = 1 + beta (g.s)^2 at kinetic temperature T = tau T_E: G stays
  // independent of (g, theta) with <G^2>_coll = d/4, as the appendix relations assume, but the moments
  // are not Enskog's: B_nm = tau^{n/2} [1 + beta (d+n)(m+1)/(d+m)] and omega/omega_E = B_11.
  const double beta = 1.0, tau = 1.3;
  for (int d : {2, 3}) {
    SCOPED_TRACE(d);
    const double dd = d;
    auto B = [&](int n, int m) { return std::pow(tau, 0.5 * n) * (1.0 + beta * (dd + n) * (m + 1) / (dd + m)); };
    WeightedMean c1c2, c1sq, c1c2_over_g, c1c2_over_gn, c1c2_dyn_pre;
    const std::vector<std::array<int, 2>> nm = {{0, 0}, {2, 0}, {0, 1}, {2, 1}, {3, 1}, {2, 2}, {3, 3}};
    std::vector<WeightedMean> lowered(nm.size());  // <g^{n-1} |cos|^{m-1}>_coll
    for_each_precollision_pair(d, 800000, 500 + d, [&](const PairSample& p) {
      const double h = 1.0 + beta * p.gn * p.gn, w = std::abs(p.gn) * h;
      const double g = std::sqrt(dot(p.g, p.g)), mu = abs_cos_theta(p), y = dot(p.c1, p.c2);
      c1c2.add(w, y);
      c1sq.add(w, dot(p.c1, p.c1));
      c1c2_over_g.add(w, y / g);
      c1c2_over_gn.add(w, y / std::abs(p.gn));
      c1c2_dyn_pre.add(h, y);  // weight |g.s| h / |g.s|: the <.. |g cos|^{-1}>/<|g cos|^{-1}> ratio
      for (std::size_t k = 0; k < nm.size(); ++k) lowered[k].add(w, ipow(g, nm[k][0] - 1) * ipow(mu, nm[k][1] - 1));
    });
    EXPECT_WITHIN_4SE(c1c2, th::coll_c1_dot_c2_from_B(B(1, 1), B(3, 1), tau, d));
    EXPECT_WITHIN_4SE(c1sq, th::coll_c1_squared_from_B(B(1, 1), B(3, 1), tau, d));
    EXPECT_WITHIN_4SE(c1c2_over_g, th::coll_c1_dot_c2_over_g_from_B(B(0, 1), B(1, 1), B(2, 1), tau, d));
    EXPECT_WITHIN_4SE(c1c2_over_gn, th::coll_c1_dot_c2_over_abs_gn_from_B(B(0, 0), B(1, 1), B(2, 0), tau, d));
    EXPECT_WITHIN_4SE(c1c2_dyn_pre, th::c1_dot_c2_dyn_precollision_from_B(B(0, 0), B(2, 0), tau, d));
    // The printed eq. a20 (B21/B01 in the bracket) is clearly excluded.
    const double printed_a20 = 0.25 * dd * std::sqrt(0.5 * pi * tau) * B(0, 0) / B(1, 1) * (1.0 - B(2, 1) / (tau * B(0, 1)));
    EXPECT_GT(std::abs(c1c2_over_gn.mean() - printed_a20), 10.0 * c1c2_over_gn.standard_error());
    // eq. a6: B_nm recovered from measured collisional averages and omega/omega_E = B_11.
    for (std::size_t k = 0; k < nm.size(); ++k) {
      const int n = nm[k][0], m = nm[k][1];
      const double from_average = reduced_moment_B(n, m, B(1, 1), tau, lowered[k].mean(), d);
      const double error = from_average / lowered[k].mean() * lowered[k].standard_error();
      EXPECT_NEAR(from_average, B(n, m), 4.0 * error) << "n=" << n << " m=" << m;
    }
  }
}

// ---- Distributions -------------------------------------------------------------------------------

TEST(TheoryDistributions, NormalisationAndMoments) {
  for (int d : {2, 3}) {
    SCOPED_TRACE(d);
    for (double a2 : {0.0, 0.08, -0.05}) {
      auto Pr = [&](double g) { return th::P_relative_speed(g, a2, d); };
      auto Pcm = [&](double G) { return th::P_cm_speed(G, a2, d); };
      EXPECT_NEAR(integrate_panels(Pr, 0.0, 14.0), 1.0, 1e-12);
      EXPECT_NEAR(integrate_panels(Pcm, 0.0, 7.0), 1.0, 1e-12);
      EXPECT_NEAR(integrate_panels([&](double g) { return g * g * Pr(g); }, 0.0, 14.0), th::coll_g_squared(a2, d), 1e-11);
      EXPECT_NEAR(integrate_panels([&](double G) { return G * G * Pcm(G); }, 0.0, 7.0), th::coll_G_squared(a2, d), 1e-11);
    }
    auto Pv = [&](double v) { return th::P_colliding_speed(v, d); };
    EXPECT_NEAR(integrate_panels(Pv, 0.0, 9.0), 1.0, 1e-12);
    EXPECT_NEAR(integrate_panels([&](double v) { return v * v * Pv(v); }, 0.0, 9.0), th::coll_c1_squared(0.0, d), 1e-11);
    auto Pb = [&](double b) { return th::P_impact_parameter(b, d); };
    EXPECT_NEAR(integrate_panels(Pb, 0.0, 1.0), 1.0, 1e-13);
    EXPECT_NEAR(integrate_panels([&](double b) { return b * Pb(b); }, 0.0, 1.0), th::coll_impact_parameter(d), 1e-13);
    // <sqrt(1-b^2)> with b = sin(theta), which removes the endpoint square root.
    EXPECT_NEAR(integrate_panels([&](double t) { return std::cos(t) * Pb(std::sin(t)) * std::cos(t); }, 0.0, 0.5 * pi),
                th::coll_abs_cos_theta(d), 1e-13);
    auto Ppsi = [&](double psi) { return th::P_psi12(psi, d); };
    EXPECT_NEAR(integrate_panels(Ppsi, 0.0, pi, 16, 16), 1.0, 1e-8);
    EXPECT_NEAR(integrate_panels([&](double psi) { return std::cos(psi) * Ppsi(psi); }, 0.0, pi, 16, 16),
                th::coll_cos_psi12(d), 1e-8);
    for (double psi : {0.2, 1.0, 2.5}) EXPECT_NEAR(th::P_cos_psi12(std::cos(psi), d) * std::sin(psi), Ppsi(psi), 1e-13);
    // P(c1.c2) has |y|^{3/2} terms at y = 0; y = +-u^2 makes both halves smooth.
    auto Py_folded = [&](double u) { return 2.0 * u * (th::P_c1_dot_c2(u * u, d) + th::P_c1_dot_c2(-u * u, d)); };
    auto yPy_folded = [&](double u) {
      return 2.0 * u * u * u * (th::P_c1_dot_c2(u * u, d) - th::P_c1_dot_c2(-u * u, d));
    };
    EXPECT_NEAR(integrate_panels(Py_folded, 0.0, 6.0), 1.0, 1e-12);
    EXPECT_NEAR(integrate_panels(yPy_folded, 0.0, 6.0), th::coll_c1_dot_c2(0.0, d), 1e-12);
  }
  // The paper's 2D forms (eqs. b1, b2, Pc_1).
  for (double x : {0.3, 1.1, 2.4}) {
    const double a2 = 0.07;
    EXPECT_NEAR(th::P_relative_speed(x, a2, 2),
                std::sqrt(2.0 / pi) * x * x * std::exp(-0.5 * x * x) * (1.0 + a2 / 16.0 * (std::pow(x, 4) - 8.0 * x * x + 9.0)), 1e-14);
    EXPECT_NEAR(th::P_cm_speed(x, a2, 2), 4.0 * x * std::exp(-2.0 * x * x) * (1.0 + a2 * (std::pow(x, 4) - x * x)), 1e-14);
  }
  // High-speed tail quoted below eq. Pc_1: P(v) ~ 2 sqrt(2/pi) v^2 exp(-v^2).
  const double v = 25.0;
  EXPECT_NEAR(th::P_colliding_speed(v, 2) / (2.0 * std::sqrt(2.0 / pi) * v * v * std::exp(-v * v)), 1.0, 2e-3);
}

// The density of log10(v12/v_E) is that of the flux-weighted reduced speed, P_r(u) at a2 = 0, in
// the variable y = log10 u: ln(10) u P_r(u), normalised over y (the histogram P_log10_g's theory).
TEST(TheoryDistributions, LogRelativeSpeedIsTheRelativeSpeedDensityInLog10) {
  for (int d : {2, 3}) {
    SCOPED_TRACE(d);
    for (double y : {-3.0, -0.5, 0.0, 0.4})
      EXPECT_NEAR(th::P_log10_relative_speed(y, d),
                  std::numbers::ln10 * std::pow(10.0, y) * th::P_relative_speed(std::pow(10.0, y), 0.0, d),
                  1e-13 * std::max(1.0, th::P_log10_relative_speed(y, d)));
    EXPECT_NEAR(integrate_panels([&](double y) { return th::P_log10_relative_speed(y, d); }, -7.0, 1.5), 1.0, 1e-10);
  }
}

TEST(TheoryDistributions, SoninePartsMatchQuadratureMoments) {
  // The a2 polynomials of P_r (degree 4 in g) and P_CM (degree 4 in G) are fixed by normalisation and by
  // the a2 slopes of their second and fourth moments, here computed from the definition.
  for (int d : {2, 3}) {
    SCOPED_TRACE(d);
    auto sums = sonine_collision_quadrature<4>(d, [](const PairSample& p) {
      const Vec G = scaled(add(p.c1, p.c2), 0.5);
      const double g2 = dot(p.g, p.g), G2 = dot(G, G);
      return std::array<double, 4>{g2, g2 * g2, G2, G2 * G2};
    });
    auto slope = [&](auto&& moment) { return moment(1.0) - moment(0.0); };
    auto rel_moment = [&](int power) {
      return [=](double a2) {
        return integrate_panels([&](double g) { return ipow(g, power) * th::P_relative_speed(g, a2, d); }, 0.0, 14.0);
      };
    };
    auto cm_moment = [&](int power) {
      return [=](double a2) {
        return integrate_panels([&](double G) { return ipow(G, power) * th::P_cm_speed(G, a2, d); }, 0.0, 7.0);
      };
    };
    EXPECT_NEAR(rel_moment(4)(0.0), sums.mean(1), 1e-10);
    EXPECT_NEAR(slope(rel_moment(2)), sums.a2_slope(0), 1e-10);
    EXPECT_NEAR(slope(rel_moment(4)), sums.a2_slope(1), 1e-10);
    EXPECT_NEAR(cm_moment(4)(0.0), sums.mean(3), 1e-10);
    EXPECT_NEAR(slope(cm_moment(2)), sums.a2_slope(2), 1e-10);
    EXPECT_NEAR(slope(cm_moment(4)), sums.a2_slope(3), 1e-10);
  }
}

TEST(TheoryDistributions, MaxwellianDistributionsMatchMonteCarloHistograms) {
  // Probability of each bin: Monte Carlo fraction of |g.s|-weighted samples against the integral of the
  // density over the bin.
  struct Histogram {
    double lo, hi;
    std::vector<WeightedMean> bins;
  };
  constexpr int n_bins = 12;
  auto make = [](double lo, double hi) { return Histogram{lo, hi, std::vector<WeightedMean>(n_bins)}; };
  auto fill = [](Histogram& h, double w, double x) {
    const int bin = static_cast<int>(std::floor((x - h.lo) / (h.hi - h.lo) * n_bins));
    for (int k = 0; k < n_bins; ++k) h.bins[k].add(w, k == bin ? 1.0 : 0.0);
  };
  auto check = [](const Histogram& h, auto&& density, const char* name) {
    const double width = (h.hi - h.lo) / n_bins;
    for (int k = 0; k < n_bins; ++k) {
      const double mass = integrate_panels(density, h.lo + k * width, h.lo + (k + 1) * width, 2, 12);
      EXPECT_WITHIN_4SE(h.bins[k], mass) << name << " bin " << k;
    }
  };
  for (int d : {2, 3}) {
    SCOPED_TRACE(d);
    Histogram rel = make(0.0, 5.0), cm = make(0.0, 2.5), speed = make(0.0, 3.5), impact = make(0.0, 1.0),
              psi = make(0.0, pi), y = make(-2.5, 2.5);
    for_each_precollision_pair(d, 500000, 2000 + d, [&](const PairSample& p) {
      const double w = std::abs(p.gn), c1 = std::sqrt(dot(p.c1, p.c1)), c2 = std::sqrt(dot(p.c2, p.c2));
      const Vec G = scaled(add(p.c1, p.c2), 0.5);
      const double mu = abs_cos_theta(p);
      fill(rel, w, std::sqrt(dot(p.g, p.g)));
      fill(cm, w, std::sqrt(dot(G, G)));
      fill(speed, w, c1);
      fill(impact, w, std::sqrt(std::max(0.0, 1.0 - mu * mu)));
      fill(psi, w, std::acos(dot(p.c1, p.c2) / (c1 * c2)));
      fill(y, w, dot(p.c1, p.c2));
    });
    check(rel, [&](double x) { return th::P_relative_speed(x, 0.0, d); }, "P_r");
    check(cm, [&](double x) { return th::P_cm_speed(x, 0.0, d); }, "P_CM");
    check(speed, [&](double x) { return th::P_colliding_speed(x, d); }, "P(v)");
    check(impact, [&](double x) { return th::P_impact_parameter(x, d); }, "P(b)");
    check(psi, [&](double x) { return th::P_psi12(x, d); }, "P(psi12)");
    check(y, [&](double x) { return th::P_c1_dot_c2(x, d); }, "P(c1.c2)");
  }
}

// ---- The table behind the result file's attributes and `kickgas theory` (observable_info.hpp) ------

namespace {

kickgas::ReferencePoint driven_point(double alpha, double phi, int d) {
  kickgas::ReferencePoint p;
  p.alpha = alpha;
  p.phi = phi;
  p.dim = d;
  p.driven = alpha < 1.0;
  p.xi0_squared = th::xi0_squared_for_TE(1.0, alpha, phi, d);
  p.injection_factor = 1.0 - 1.0 / 500.0;
  return p;
}

double reference_value(const std::string& name, const kickgas::ReferencePoint& p) {
  const auto ref = kickgas::observable_reference(name, p);
  if (!ref) throw std::runtime_error("no reference for " + name);
  return ref->value;
}

}  // namespace

TEST(ObservableTable, EveryNameHasADescriptionAndNumberedEquations) {
  const auto names = kickgas::observable_names();
  EXPECT_GT(names.size(), 150u);
  for (const auto& name : names) {
    const auto info = kickgas::observable_info(name);
    ASSERT_TRUE(info) << name;
    EXPECT_FALSE(info->description.empty()) << name;
    EXPECT_FALSE(info->units.empty()) << name;
    for (const auto& e : info->equations) EXPECT_EQ(kickgas::paper_equation(e.label).number, e.number) << name;
  }
  EXPECT_FALSE(kickgas::observable_info("no_such_series"));
  EXPECT_FALSE(kickgas::observable_info("B_5"));
  EXPECT_FALSE(kickgas::observable_info("T_cut0p1"));  // T has no cutoff scan, but the name parses
  EXPECT_TRUE(kickgas::observable_info("chi_minus_cut0p003"));
  EXPECT_THROW(kickgas::paper_equation("eq:nonexistent"), std::invalid_argument);
  // The two omega_E labels of the paper (docs/theory.md, "Equation numbers").
  EXPECT_EQ(kickgas::paper_equation("eq:omega-Ensk").number, "9");
  EXPECT_EQ(kickgas::paper_equation("omega-Ensk").number, "19");
  EXPECT_EQ(kickgas::equation_numbers(kickgas::observable_info("omega_over_omegaE")->equations), "(5), (19)");
  EXPECT_EQ(kickgas::equation_labels(kickgas::observable_info("omega_over_omegaE")->equations),
            "eq:omegadef, omega-Ensk");
}

TEST(ObservableTable, ReferencesAreTheTheoryFunctions) {
  for (int d : {2, 3})
    for (double alpha : {0.0, 0.5, 0.9}) {
      SCOPED_TRACE(100 * d + alpha);
      const double phi = 0.2, a2 = th::a2_sonine(alpha, d);
      auto p = driven_point(alpha, phi, d);
      EXPECT_EQ(reference_value("a2", p), a2);
      EXPECT_EQ(reference_value("Z", p), th::Z_E(alpha, phi, d));
      EXPECT_EQ(reference_value("g2_coll", p), th::coll_g_squared(a2, d));
      EXPECT_EQ(reference_value("G2_coll", p), th::coll_G_squared(a2, d));
      EXPECT_EQ(reference_value("gstar2_coll", p), th::coll_gstar_squared(alpha, a2, d));
      EXPECT_EQ(reference_value("gn2_coll", p), th::coll_gn_squared(a2, d));
      EXPECT_EQ(reference_value("c1sq_coll", p), th::coll_c1_squared(a2, d));
      EXPECT_EQ(reference_value("c1c2_coll", p), th::coll_c1_dot_c2(a2, d));
      EXPECT_EQ(reference_value("c1starc2star_coll", p), th::coll_c1star_dot_c2star(alpha, a2, d));
      EXPECT_EQ(reference_value("cos_psi12_coll", p), th::coll_cos_psi12(d));
      EXPECT_EQ(reference_value("psi12_deg_coll", p), th::coll_psi12_degrees(d));
      EXPECT_EQ(reference_value("b_coll", p), th::coll_impact_parameter(d));
      EXPECT_EQ(reference_value("sqrt1mb2_coll", p), th::coll_abs_cos_theta(d));
      for (const char* name : {"Y", "Y_minus", "Y_plus", "chi_minus", "chi_minus_cut0p01"})
        EXPECT_EQ(reference_value(name, p), th::chi_E(phi, d)) << name;
      EXPECT_EQ(reference_value("c1c2_dyn", p), 0.25 * (1.0 - alpha));
      EXPECT_EQ(reference_value("Gamma", p), p.injection_factor * th::Gamma_E(1.0, alpha, phi, d));
      EXPECT_EQ(reference_value("B_3_3", p), p.injection_factor);
      EXPECT_EQ(reference_value("Gamma_over_GammaE", p), p.injection_factor);
      EXPECT_EQ(reference_value("B_2_2", p), 1.0);
      EXPECT_NEAR(reference_value("frac_gn_below_0p1", p), 1.0 - std::exp(-0.005), 1e-15);
      // n(delta) = n chi_E x (shell volume): 2 pi n chi_E delta (1 + delta/2) in 2D.
      const double n = th::number_density(phi, d), delta = 1e-3;
      const double shell = d == 2 ? pi * delta * (2.0 + delta) : 4.0 * pi / 3.0 * (std::pow(1.0 + delta, 3) - 1.0);
      EXPECT_NEAR(reference_value("n_contact_1em3", p), n * th::chi_E(phi, d) * shell, 1e-13);
      // Taken at the measured T only when there is one.
      EXPECT_FALSE(kickgas::observable_reference("Gamma_over_GammaE_T", p));
      p.measured_T_over_TE = 1.21;
      EXPECT_NEAR(reference_value("Gamma_over_GammaE_T", p), p.injection_factor / (1.1 * 1.1 * 1.1), 1e-14);
      EXPECT_EQ(kickgas::observable_reference("Gamma_over_GammaE_T", p)->temperature, "measured T");
      EXPECT_EQ(kickgas::observable_reference("T_over_TE", p)->temperature, "T_E");
    }
  // Undriven: no T_E, so nothing that compares with it.
  auto elastic = driven_point(1.0, 0.2, 2);
  elastic.xi0_squared = 0.0;
  for (const char* name : {"T_over_TE", "omega_over_omegaE", "energy_balance", "Gamma", "frac_gn_below_0p1"})
    EXPECT_FALSE(kickgas::observable_reference(name, elastic)) << name;
  EXPECT_NEAR(reference_value("Z", elastic), th::Z_elastic_reference(0.2, 2), 1e-14);
  for (const char* name : {"R0", "R1", "Y_fit_systematic", "T", "a3"})
    EXPECT_FALSE(kickgas::observable_reference(name, driven_point(0.5, 0.2, 2))) << name;
}

TEST(ObservableTable, MomentPredictionsAreEnskogAtEnskogMoments) {
  for (int d : {2, 3}) {
    const auto p = driven_point(0.4, 0.3, d);
    std::map<std::string, double> means{{"T_over_TE", 1.0}};
    for (int n = 0; n <= 4; ++n)
      for (int m = 0; m <= 4; ++m) means["B_" + std::to_string(n) + "_" + std::to_string(m)] = 1.0;
    auto predicted = [&](const char* name) { return kickgas::moment_prediction(name, p, means)->value; };
    EXPECT_NEAR(predicted("c1c2_coll"), th::coll_c1_dot_c2(0.0, d), 1e-14);
    EXPECT_NEAR(predicted("c1sq_coll"), th::coll_c1_squared(0.0, d), 1e-14);
    EXPECT_NEAR(predicted("c1c2_over_g_coll"), 0.0, 1e-14);
    EXPECT_NEAR(predicted("c1c2_over_gcos_coll"), 0.0, 1e-14);
    EXPECT_NEAR(predicted("c1c2_dyn_minus"), 0.0, 1e-14);
    EXPECT_NEAR(predicted("c1c2_dyn"), 0.25 * (1.0 - 0.4), 1e-14);
    EXPECT_NEAR(predicted("Z"), th::Z_E(0.4, 0.3, d), 1e-14);
    // p/(nT) through B_22 at a hotter state: 1 + B22 (Z_E - 1)/(T/T_E), with the error of B_22 carried.
    means["T_over_TE"] = 1.25;
    means["B_2_2"] = 1.1;
    const auto z = kickgas::moment_prediction("Z", p, means, {{"B_2_2", 0.02}});
    EXPECT_NEAR(z->value, 1.0 + 1.1 * (th::Z_E(0.4, 0.3, d) - 1.0) / 1.25, 1e-14);
    EXPECT_NEAR(z->stderr_of_mean, 0.02 * (th::Z_E(0.4, 0.3, d) - 1.0) / 1.25, 1e-15);
    means.erase("T_over_TE");
    EXPECT_FALSE(kickgas::moment_prediction("c1c2_coll", p, means));
    EXPECT_FALSE(kickgas::moment_prediction("a2", p, {{"T_over_TE", 1.0}}));
  }
}

TEST(ObservableTable, HistogramDensitiesAreBinAveragesOfTheDistributions) {
  for (int d : {2, 3}) {
    SCOPED_TRACE(d);
    const double a2 = th::a2_sonine(0.2, d);
    for (const auto& h : kickgas::theory_histograms()) {
      SCOPED_TRACE(h.name);
      const int bins = 200;
      std::vector<double> edges(bins + 1);
      for (int k = 0; k <= bins; ++k) edges[static_cast<std::size_t>(k)] = h.lo + (h.hi - h.lo) * k / bins;
      const auto t = kickgas::histogram_theory_density(h.name, edges, a2, d);
      ASSERT_TRUE(t);
      ASSERT_EQ(t->density.size(), static_cast<std::size_t>(bins));
      double mass = 0.0;
      for (int k = 0; k < bins; ++k) mass += t->density[static_cast<std::size_t>(k)] * (h.hi - h.lo) / bins;
      // In-range probability: 1 but for the tails beyond the range (P(|c1.c2| > 3) = 1 %, P(g > 6) in
      // 3D = 1.4e-6), to the quadrature's accuracy.
      EXPECT_NEAR(mass, 1.0, h.name == "P_c1c2" ? 1.5e-2 : 2e-6);
      // A bin far from singularities: its average is close to the midpoint value.
      const std::size_t k = bins / 3;
      const auto mid = kickgas::histogram_theory_curve(h.name, {0.5 * (edges[k] + edges[k + 1])}, a2, d);
      EXPECT_NEAR(t->density[k], mid->front(), 1e-3 * std::max(1.0, std::abs(mid->front())));
    }
    EXPECT_FALSE(kickgas::histogram_theory_density("pair_n", {0.0, 1.0}, 0.0, d));
  }
  // The Sonine speed distribution (eq. expansion) is normalised and has <c^2> = d/2 for any a2.
  for (int d : {2, 3})
    for (double a2 : {0.0, 0.08}) {
      double norm = 0.0, second = 0.0;
      const int n = 20000;
      for (int k = 0; k < n; ++k) {
        const double c = 8.0 * (k + 0.5) / n, w = th::P_speed(c, a2, d) * 8.0 / n;
        norm += w;
        second += w * c * c;
      }
      EXPECT_NEAR(norm, 1.0, 1e-7);  // midpoint rule: O(h^2) = 1.4e-8 from the c^{d-1} at 0
      EXPECT_NEAR(second, 0.5 * d, 1e-7);
    }
}
