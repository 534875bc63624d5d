#pragma once
// Finite-N references for the elastic validation (docs/observables.md, "Finite-N references").
//
// An undriven elastic system of N hard spheres has fixed kinetic energy K and zero total momentum.
// In equilibrium its positions and velocities are independent, so every collisional average is an
// average over the microcanonical velocity distribution of a pair, weighted by |g.n|. The pair
// marginal is p(v1, v2) ~ (K - v1^2/2 - v2^2/2 - |v1 + v2|^2 / (2 (N-2)))^q, q = d(N-3)/2 - 1,
// which differs from the Maxwellian at O(1/N): at N = 1000, <G^2>_coll is 0.25% below d/4 and
// <c1.c2/|g|>_coll is -d/(2N)/<|g|> instead of 0, several standard errors of a long run. These
// functions give the exact finite-N values with the reduction used by the observers,
// c = v / sqrt(2T), T = 2K / (d (N-1)); they tend to theory::coll_* (a2 = 0) as N -> infinity.
//
// With u = g_phys/2 and w = sqrt(N/(N-2)) W_phys the density is ~ (K - u^2 - w^2)^q, whence
//   E[|u|^s |w|^t] = J(s,t)/J(0,0),  J(s,t) = Gamma((s+d)/2) Gamma((t+d)/2) / Gamma((s+t)/2 + d + q + 1) K^{(s+t)/2}
// and the collisional weight |g| adds 1 to s. Angles depend only on the ratio |W|/|g|, whose
// distribution is the Maxwellian one with the centre-of-mass variance scaled by (N-2)/N.
#include <cmath>
#include <numbers>

namespace kickgas::microcanonical {

namespace detail {

inline double log_J(double s, double t, int N, int d) {
  const double q = d * (N - 3.0) / 2.0 - 1.0;
  return std::lgamma((s + d) / 2.0) + std::lgamma((t + d) / 2.0) - std::lgamma((s + t) / 2.0 + d + q + 1.0);
}
// E[|u|^s |w|^t] in units where v0^2 = 2T = 4K/(d(N-1)) is 1, optionally |g|-weighted.
inline double moment(double s, double t, int N, int d, bool weighted) {
  const double w = weighted ? 1.0 : 0.0;
  const double v0_sq_over_K = 4.0 / (d * (N - 1.0));
  return std::exp(log_J(s + w, t, N, d) - log_J(w, 0.0, N, d)) * std::pow(1.0 / v0_sq_over_K, (s + t) / 2.0);
}

}  // namespace detail

// <g^k>_coll (weight |g|; the sigma integral of |g.n| is proportional to |g|).
inline double coll_g_power(double k, int N, int d) { return std::pow(2.0, k) * detail::moment(k, 0.0, N, d, true); }
// <G^2>_coll.
inline double coll_G_squared(int N, int d) { return (N - 2.0) / N * detail::moment(0.0, 2.0, N, d, true); }
// <c1^2>_coll = <G^2> + <g^2>/4 and <c1.c2>_coll = <G^2> - <g^2>/4.
inline double coll_c1_squared(int N, int d) { return coll_G_squared(N, d) + 0.25 * coll_g_power(2.0, N, d); }
inline double coll_c1_dot_c2(int N, int d) { return coll_G_squared(N, d) - 0.25 * coll_g_power(2.0, N, d); }
// Unweighted pair averages: <|g|> and <c1.c2> = -d/(2N) (sum of c = 0, sum of c^2 = d(N-1)/2).
inline double pair_mean_g(int N, int d) { return 2.0 * detail::moment(1.0, 0.0, N, d, false); }
inline double pair_c1_dot_c2(int N, int d) { return -d / (2.0 * N); }
// <c1.c2/|g|>_coll = <c1.c2>/<|g|>, and <c1.c2/|g.n|>_coll = (Omega_d/2)/H_1 <c1.c2>/<|g|> with
// H_1 = pi^{(d-1)/2}/Gamma((d+1)/2) the hemisphere integral of |cos theta|.
inline double coll_c1_dot_c2_over_g(int N, int d) { return pair_c1_dot_c2(N, d) / pair_mean_g(N, d); }
inline double coll_c1_dot_c2_over_abs_gn(int N, int d) {
  const double half_sphere = std::pow(std::numbers::pi, d / 2.0) / std::tgamma(d / 2.0);
  const double H1 = std::pow(std::numbers::pi, (d - 1) / 2.0) / std::tgamma((d + 1) / 2.0);
  return half_sphere / H1 * coll_c1_dot_c2_over_g(N, d);
}
// <h(psi12)>_coll for h = cos or psi in degrees: midpoint rule over rho = |W|/(|g|/2) = sqrt(l) tan(f)
// and the angle beta between W and g, weight sin^{d-1} f cos^d f sin^{d-2} beta, l = (N-2)/N.
// (N = 0 gives the Maxwellian value.)
template <class H>
double coll_angle_average(int N, int d, H h, int points = 1000) {
  const double lambda = N > 0 ? (N - 2.0) / N : 1.0;
  const double df = 0.5 * std::numbers::pi / points, db = std::numbers::pi / points;
  double num = 0.0, den = 0.0;
  for (int a = 0; a < points; ++a) {
    const double f = (a + 0.5) * df;
    const double rho = std::sqrt(lambda) * std::tan(f);
    const double wf = std::pow(std::sin(f), d - 1) * std::pow(std::cos(f), d);
    for (int b = 0; b < points; ++b) {
      const double beta = (b + 0.5) * db;
      const double w = wf * std::pow(std::sin(beta), d - 2);
      const double cb = std::cos(beta);
      const double cos_psi = (rho * rho - 1.0) / std::sqrt((rho * rho + 1.0) * (rho * rho + 1.0) - 4.0 * rho * rho * cb * cb);
      num += w * h(cos_psi);
      den += w;
    }
  }
  return num / den;
}
inline double coll_cos_psi12(int N, int d) {
  return coll_angle_average(N, d, [](double c) { return c; });
}
inline double coll_psi12_degrees(int N, int d) {
  return coll_angle_average(N, d, [](double c) { return std::acos(std::fmax(-1.0, std::fmin(1.0, c))) * 180.0 / std::numbers::pi; });
}

// Single-particle cumulants from static samples, reduced per sample with T_s = 2K/(dN) (as
// "velocity" and thermo do): the marginal ~ (K - N u^2 / (2 (N-1)))^p, p = d(N-2)/2 - 1, gives
// <c^{2j}> = (d N / 4K)^j (2K(N-1)/N)^j Gamma(d/2 + j) Gamma(d(N-1)/2) / (Gamma(d/2) Gamma(d(N-1)/2 + j)).
inline double single_c_power(int j, int N, int d) {
  const double x = d / 2.0, top = d * (N - 1.0) / 2.0;
  return std::pow(d * (N - 1.0) / 2.0, j) *
         std::exp(std::lgamma(x + j) + std::lgamma(top) - std::lgamma(x) - std::lgamma(top + j));
}
inline double a2(int N, int d) { return 4.0 * single_c_power(2, N, d) / (d * (d + 2.0)) - 1.0; }
inline double a3(int N, int d) { return 1.0 + 3.0 * a2(N, d) - 8.0 * single_c_power(3, N, d) / (d * (d + 2.0) * (d + 4.0)); }

}  // namespace kickgas::microcanonical
