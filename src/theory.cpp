// Kinetic-theory predictions; derivations and checks in docs/theory.md.
#include "kickgas/theory.hpp"

#include <boost/math/quadrature/tanh_sinh.hpp>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace kickgas::theory {
namespace {

constexpr double pi = std::numbers::pi;
constexpr double sqrt2 = std::numbers::sqrt2;

void require_dimension(int d) {
  if (d != 2 && d != 3) throw std::invalid_argument("kickgas::theory: dimension must be 2 or 3, got " + std::to_string(d));
}

double dim(int d) {
  require_dimension(d);
  return static_cast<double>(d);
}

// Tanh-sinh (double-exponential) quadrature on [a, b], Boost.Math's: the psi12 integrands below have
// kinks and logarithmic singularities at the corners of their domain, which it resolves without
// knowing where they are, and it never evaluates an endpoint. Relative tolerance 1e-13; it agrees
// with the hand-written integrator it replaced to all 16 digits (docs/theory.md).
template <class F>
double integrate(F&& f, double a, double b) {
  // Abscissas computed once per thread (integrate refines the table lazily, so it is not shared).
  thread_local boost::math::quadrature::tanh_sinh<double> rule;
  return rule.integrate(f, a, b, 1e-13);
}

// Under molecular chaos with Maxwellian f the collisional weight of (c1, c2) is proportional to
// |g| phi(c1) phi(c2) for observables that do not depend on sigma-hat (the hemisphere integral of |g.s|
// is proportional to |g|). Writing c1 = r cos u, c2 = r sin u
// the weight is homogeneous in r, which integrates out; with t = 2u and psi the angle between c1 and c2
// the remaining weight is
//   W(t, psi) = sin^{d-1} t  sin^{d-2} psi  sqrt(1 - sin t cos psi),   t in [0, pi/2], psi in [0, pi].
// The radicand is written as a sum of two non-negative terms so it stays accurate near its zero at
// (t, psi) = (pi/2, 0) (two equal, parallel velocities).
double psi_weight(double t, double psi, int d) {
  const double s_quarter = std::sin(0.25 * pi - 0.5 * t);
  const double s_half_psi = std::sin(0.5 * psi);
  const double radicand = 2.0 * s_quarter * s_quarter + 2.0 * std::sin(t) * s_half_psi * s_half_psi;
  return std::pow(std::sin(t), d - 1) * std::pow(std::sin(psi), d - 2) * std::sqrt(radicand);
}

// Marginal weight of psi: int_0^{pi/2} dt W(t, psi).
double psi_marginal_weight(double psi, int d) {
  return integrate([&](double t) { return psi_weight(t, psi, d); }, 0.0, 0.5 * pi);
}

// Total weight int dt dpsi W, in closed form by comparing with int dc1 dc2 |g| e^{-c1^2-c2^2}
// = pi^d <g> (see docs/theory.md): Z = pi^d sqrt2 Gamma((d+1)/2) 2^d / (Gamma(d/2) Omega_d Omega_{d-1}
// Gamma(d + 1/2)).
double psi_total_weight(int d) {
  const double dd = dim(d);
  const double omega_d_minus_1 = 2.0 * std::pow(pi, 0.5 * (dd - 1.0)) / std::tgamma(0.5 * (dd - 1.0));
  return std::pow(pi, dd) * sqrt2 * std::tgamma(0.5 * (dd + 1.0)) * std::pow(2.0, dd) /
         (std::tgamma(0.5 * dd) * omega_d(d) * omega_d_minus_1 * std::tgamma(dd + 0.5));
}

template <class H>
double coll_avg_of_psi_function(H&& h, int d) {
  require_dimension(d);
  const double numerator = integrate(
      [&](double psi) { return h(psi) * psi_marginal_weight(psi, d); }, 0.0, pi);
  const double denominator = integrate([&](double psi) { return psi_marginal_weight(psi, d); }, 0.0, pi);
  return numerator / denominator;
}

// erfcx(x) = e^{x^2} erfc(x) for x >= 0, without overflow (asymptotic series beyond x = 10, where six
// terms are accurate to ~1e-10).
double scaled_erfc(double x) {
  if (x < 10.0) return std::exp(x * x) * std::erfc(x);
  const double inv_2x2 = 1.0 / (2.0 * x * x);
  double term = 1.0, sum = 1.0;
  for (int k = 1; k <= 6; ++k) {
    term *= -static_cast<double>(2 * k - 1) * inv_2x2;
    sum += term;
  }
  return sum / (x * std::sqrt(pi));
}

}  // namespace

// ---- Geometry and equilibrium structure ---------------------------------------------------------

double omega_d(int d) {
  const double dd = dim(d);
  return 2.0 * std::pow(pi, 0.5 * dd) / std::tgamma(0.5 * dd);
}

double number_density(double phi, int d) {
  const double dd = dim(d);
  return phi * dd / (omega_d(d) * std::pow(0.5, dd));
}

double chi_E(double phi, int d) {
  require_dimension(d);
  if (d == 2) return (1.0 - 7.0 * phi / 16.0) / ((1.0 - phi) * (1.0 - phi));
  return (2.0 - phi) / (2.0 * std::pow(1.0 - phi, 3));
}

double Z_elastic_reference(double phi, int d) {
  require_dimension(d);
  if (d == 2) return (1.0 + phi * phi / 8.0) / ((1.0 - phi) * (1.0 - phi));
  return (1.0 + phi + phi * phi - phi * phi * phi) / std::pow(1.0 - phi, 3);
}

// ---- Collision frequency, damping, Enskog reference temperature ----------------------------------

double omega0(double T, double phi, int d) {
  return omega_d(d) * number_density(phi, d) * std::sqrt(T / pi);  // sigma^{d-1} = 1
}

double omegaE(double T, double phi, int d) { return chi_E(phi, d) * omega0(T, phi, d); }

double gamma0(double alpha, int d) { return (1.0 - alpha * alpha) / (2.0 * dim(d)); }

double Gamma_E(double T, double alpha, double phi, int d) {
  return 2.0 * gamma0(alpha, d) * omegaE(T, phi, d) * T;
}

double xi0_squared_for_TE(double TE, double alpha, double phi, int d) {
  return Gamma_E(TE, alpha, phi, d);  // m = 1
}

double Z_E(double alpha, double phi, int d) {
  const double dd = dim(d);
  return 1.0 + std::pow(2.0, dd - 2.0) * (1.0 + alpha) * chi_E(phi, d) * phi;
}

// ---- Sonine coefficient ---------------------------------------------------------------------------

double a2_sonine(double alpha, int d) {
  const double dd = dim(d);
  return 16.0 * (1.0 - alpha) * (1.0 - 2.0 * alpha * alpha) /
         (73.0 + 56.0 * dd - 24.0 * alpha * dd - 105.0 * alpha + 30.0 * (1.0 - alpha) * alpha * alpha);
}

double sonine_S2(double c_squared, int d) {
  const double dd = dim(d);
  return 0.5 * c_squared * c_squared - 0.5 * (dd + 2.0) * c_squared + dd * (dd + 2.0) / 8.0;
}

// ---- Enskog hemisphere moments --------------------------------------------------------------------

double coll_avg_E_gn_cosm(int n, int m, int d) {
  const double dd = dim(d);
  if (n + d + 1 <= 0 || m <= -2)
    throw std::domain_error("kickgas::theory::coll_avg_E_gn_cosm: diverges unless n > -(d+1) and m > -2");
  const double nn = n, mm = m;
  return std::pow(2.0, 0.5 * nn) * std::tgamma(0.5 * (dd + nn + 1.0)) * std::tgamma(0.5 * (mm + 2.0)) /
         std::tgamma(0.5 * (dd + mm + 1.0));
}

// ---- Velocity correlations in terms of B_nm -------------------------------------------------------

double coll_c1_dot_c2_from_B(double B11, double B31, double T_over_TE, int d) {
  const double dd = dim(d);
  return 0.25 * dd - 0.25 * (dd + 1.0) / T_over_TE * B31 / B11;
}

double coll_c1_squared_from_B(double B11, double B31, double T_over_TE, int d) {
  const double dd = dim(d);
  return 0.25 * dd + 0.25 * (dd + 1.0) / T_over_TE * B31 / B11;
}

double coll_c1_dot_c2_over_g_from_B(double B01, double B11, double B21, double T_over_TE, int d) {
  const double dd = dim(d);
  const double prefactor = dd / (4.0 * sqrt2) * std::tgamma(0.5 * dd) / std::tgamma(0.5 * (dd + 1.0));
  return prefactor * std::sqrt(T_over_TE) * B01 / B11 * (1.0 - B21 / (T_over_TE * B01));
}

double coll_c1_dot_c2_over_abs_gn_from_B(double B00, double B11, double B20, double T_over_TE, int d) {
  const double dd = dim(d);
  return 0.25 * dd * std::sqrt(0.5 * pi) * std::sqrt(T_over_TE) * B00 / B11 * (1.0 - B20 / (T_over_TE * B00));
}

double c1_dot_c2_dyn_precollision_from_B(double B00, double B20, double T_over_TE, int d) {
  return 0.25 * dim(d) * (1.0 - B20 / (T_over_TE * B00));
}

double c1_dot_c2_dyn_from_B(double B00, double B20, double B22, double T_over_TE, double alpha, int d) {
  return c1_dot_c2_dyn_precollision_from_B(B00, B20, T_over_TE, d) + 0.25 * (1.0 - alpha) / T_over_TE * B22 / B00;
}

double Z_from_B22(double B22, double T_over_TE, double alpha, double phi, int d) {
  return 1.0 + B22 * (Z_E(alpha, phi, d) - 1.0) / T_over_TE;
}

// ---- Molecular-chaos collisional averages ---------------------------------------------------------

double coll_g_squared(double a2, int d) { return (dim(d) + 1.0) * (1.0 + 0.25 * a2); }

double coll_G_squared(double a2, int d) {
  const double dd = dim(d);
  return 0.25 * dd + (dd + 2.0) * a2 / 16.0;
}

double coll_gn_squared(double a2, int d) {
  require_dimension(d);
  return 2.0 * (1.0 + 0.25 * a2);
}

double coll_gstar_squared(double alpha, double a2, int d) {
  // g*^2 = g^2 - (1 - alpha^2)(g.s)^2 exactly for the collision rule.
  return coll_g_squared(a2, d) - (1.0 - alpha * alpha) * coll_gn_squared(a2, d);
}

double coll_c1_squared(double a2, int d) { return coll_G_squared(a2, d) + 0.25 * coll_g_squared(a2, d); }

double coll_c1_dot_c2(double a2, int d) { return coll_G_squared(a2, d) - 0.25 * coll_g_squared(a2, d); }

double coll_c1star_dot_c2star(double alpha, double a2, int d) {
  // c1*.c2* = c1.c2 + (1 - alpha^2)(g.s)^2/4 exactly for the collision rule.
  return coll_c1_dot_c2(a2, d) + 0.25 * (1.0 - alpha * alpha) * coll_gn_squared(a2, d);
}

double coll_impact_parameter(int d) {
  const double dd = dim(d);
  return (dd - 1.0) / dd;
}

double coll_abs_cos_theta(int d) {
  const double dd = dim(d);
  return std::tgamma(1.5) * std::tgamma(0.5 * (dd + 1.0)) / std::tgamma(0.5 * (dd + 2.0));
}

// Each value is a nested quadrature of a few milliseconds: computed once per dimension.
double coll_cos_psi12(int d) {
  auto value = [](int dd) { return coll_avg_of_psi_function([](double psi) { return std::cos(psi); }, dd); };
  require_dimension(d);
  static const double in_2d = value(2), in_3d = value(3);
  return d == 2 ? in_2d : in_3d;
}

double coll_psi12_degrees(int d) {
  auto value = [](int dd) { return coll_avg_of_psi_function([](double psi) { return psi * 180.0 / pi; }, dd); };
  require_dimension(d);
  static const double in_2d = value(2), in_3d = value(3);
  return d == 2 ? in_2d : in_3d;
}

// ---- Molecular-chaos distributions ----------------------------------------------------------------

double P_relative_speed(double g, double a2, int d) {
  const double dd = dim(d);
  if (g < 0.0) return 0.0;
  const double g2 = g * g;
  const double maxwell = std::pow(g, dd) * std::exp(-0.5 * g2) / (std::pow(2.0, 0.5 * (dd - 1.0)) * std::tgamma(0.5 * (dd + 1.0)));
  return maxwell * (1.0 + a2 / 16.0 * (g2 * g2 - 2.0 * (dd + 2.0) * g2 + dd * (dd + 2.0) + 1.0));
}

double P_cm_speed(double G, double a2, int d) {
  const double dd = dim(d);
  if (G < 0.0) return 0.0;
  const double G2 = G * G;
  const double maxwell = std::pow(2.0, 0.5 * dd + 1.0) / std::tgamma(0.5 * dd) * std::pow(G, dd - 1.0) * std::exp(-2.0 * G2);
  return maxwell * (1.0 + a2 * (G2 * G2 - (dd + 2.0) * (dd - 1.0) / (2.0 * dd) * G2 + (dd * dd - 4.0) / 16.0));
}

double P_colliding_speed(double v, int d) {
  require_dimension(d);
  const double v2 = v * v;
  if (v <= 0.0 || v2 > 1400.0) return 0.0;  // beyond: below 1e-600, and I0, I1 would overflow
  if (d == 2) {
    // e^{-3x} I(x) = e^{-2x} [e^{-x} I(x)]: the bracket stays O(1/sqrt x), so no premature underflow.
    const double x = 0.5 * v2, decay = std::exp(-x);
    return sqrt2 * v * std::exp(-v2) *
           ((1.0 + v2) * decay * std::cyl_bessel_i(0.0, x) + v2 * decay * std::cyl_bessel_i(1.0, x));
  }
  return sqrt2 * std::exp(-v2) * (v2 * std::exp(-v2) / std::sqrt(pi) + (v2 * v + 0.5 * v) * std::erf(v));
}

double P_speed(double c, double a2, int d) {
  const double dd = dim(d);
  if (c < 0.0) return 0.0;
  const double c2 = c * c;
  return omega_d(d) * std::pow(c, dd - 1.0) * std::pow(pi, -0.5 * dd) * std::exp(-c2) * (1.0 + a2 * sonine_S2(c2, d));
}

double P_impact_parameter(double b, int d) {
  const double dd = dim(d);
  if (b < 0.0 || b > 1.0) return 0.0;
  return (dd - 1.0) * std::pow(b, dd - 2.0);
}

double P_psi12(double psi, int d) {
  require_dimension(d);
  if (psi < 0.0 || psi > pi) return 0.0;
  return psi_marginal_weight(psi, d) / psi_total_weight(d);
}

double P_cos_psi12(double x, int d) {
  require_dimension(d);
  if (x <= -1.0 || x >= 1.0) return 0.0;
  const double psi = std::acos(x);
  return P_psi12(psi, d) / std::sin(psi);
}

double P_c1_dot_c2(double y, int d) {
  require_dimension(d);
  const double sqrt_pi = std::sqrt(pi);
  if (d == 2) {
    if (y >= 0.0) return std::exp(-2.0 * y) / sqrt2;
    const double root = std::sqrt(-y);
    return 2.0 * sqrt2 / sqrt_pi * std::exp(2.0 * y) * (root + 0.25 * sqrt_pi * scaled_erfc(2.0 * root));
  }
  if (y <= 0.0) return std::exp(2.0 * y) * (0.75 - 2.0 * y) / sqrt2;
  const double root = std::sqrt(y);
  return std::exp(-2.0 * y) / std::sqrt(2.0 * pi) * (3.0 * root + (1.5 - 4.0 * y) * 0.5 * sqrt_pi * scaled_erfc(2.0 * root));
}

double P_log10_normal_speed(double y) {
  const double x = std::pow(10.0, y);
  if (!(x < 40.0)) return 0.0;  // below 1e-340
  return std::numbers::ln10 * x * x * std::exp(-0.5 * x * x);
}

double P_log10_relative_speed(double y, int d) {
  const double u = std::pow(10.0, y);
  if (!(u < 40.0)) return 0.0;
  const double c = std::pow(2.0, 0.5 * (d - 1)) * std::tgamma(0.5 * (d + 1));
  return std::numbers::ln10 * std::pow(u, d + 1) * std::exp(-0.5 * u * u) / c;
}

double fraction_normal_speed_below(double x) { return x <= 0.0 ? 0.0 : -std::expm1(-0.5 * x * x); }

}  // namespace kickgas::theory
