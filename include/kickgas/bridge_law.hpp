#pragma once
// The law of a block of synchronous kicks, as the bridge engine (bridge_engine.hpp) samples it.
//
// Per component, a block of n kick intervals of length dt has n independent kicks k_j ~ N(0, s^2),
// kick j at the block's vertex j + 1 (the last one at its end). The noise velocity W and its
// integral S at the block's vertices follow from the start and the block's summary
//   A = sum_j k_j,   B = sum_j (n - 1 - j) k_j:   W_n = W_0 + A,   S_n = S_0 + n dt W_0 + dt B.
// The two halves' summaries X_L, X_R (h = n/2 intervals each) are independent with the same law,
// and the parent's is (A, B) = (A_L + A_R, B_L + h A_L + B_R); so given the parent's summary the
// left half's is Gaussian, (A_L, B_L) = G (A, B) + L z with z two standard normals: an exact
// conditional (Gaussian-bridge) sample of the block's midpoint, whatever was drawn elsewhere.
//
// Deviation of S from its chord at vertex m: dev_m = dt g_m . k with g_mj = (m - 1 - j)_+ - (m/n)(n - 1 - j)
// (W_0 cancels). Given (A, B) the kicks have mean lambda + mu (w_j - wbar) (w_j = n - 1 - j,
// lambda = A/n, mu = (B - wbar A)/S_ww), so dev_m has mean dt (lambda g_m.1 + mu g_m.w~) and a
// variance that does not depend on (A, B). The bound
//   |dev_m| <= dt (|lambda| max_m |g_m.1| + |mu| max_m |g_m.w~|) + r
// holds at every vertex of the block at once with probability at least 1 - p (r from the
// chi-square tail of D components, a union over the n - 1 interior vertices); between vertices
// the path is linear, so it holds on the whole block. docs/architecture.md, "The bridge engine".
#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <vector>
#ifdef __SSE2__
#include <emmintrin.h>
#endif

namespace kickgas {

struct BridgeLevel {
  int n = 1;                          // kick intervals of a block at this level (2^level)
  std::array<double, 4> child_gain{};  // G (row major): the left half's mean from (A, B)
  std::array<double, 4> child_root{};  // L (lower triangular): its conditional spread
  std::array<double, 4> summary_root{};  // Cholesky factor of Cov(A, B): a fresh block's summary
  double wbar = 0.0, sww = 0.0;       // mean and sum of squares about it of w_j = n - 1 - j
  double mean_one = 0.0;              // max_m |g_m . 1| = n^2 / 8
  double mean_trend = 0.0;            // max_m |g_m . w~|
  double spread = 0.0;                // r: the fluctuation radius at the level's failure probability
  // The bound's factors, with dt in them: 1 / dt, dt max|g.1| / n (of |A|) and
  // dt max|g.w~| / S_ww (of |B - wbar A|).
  double inv_dt = 0.0, bound_one = 0.0, bound_trend = 0.0;
};

namespace bridge_detail {

// Cov(A, B) of a block of h intervals, per unit kick variance.
inline std::array<double, 4> summary_covariance(double h) {
  const double ab = h * (h - 1.0) / 2.0, bb = (h - 1.0) * h * (2.0 * h - 1.0) / 6.0;
  return {h, ab, ab, bb};
}
inline std::array<double, 4> multiply(const std::array<double, 4>& x, const std::array<double, 4>& y) {
  return {x[0] * y[0] + x[1] * y[2], x[0] * y[1] + x[1] * y[3], x[2] * y[0] + x[3] * y[2], x[2] * y[1] + x[3] * y[3]};
}
inline std::array<double, 4> transpose(const std::array<double, 4>& x) { return {x[0], x[2], x[1], x[3]}; }
inline std::array<double, 4> cholesky(const std::array<double, 4>& c) {
  const double l00 = std::sqrt(std::max(c[0], 0.0));
  const double l10 = l00 > 0.0 ? c[2] / l00 : 0.0;
  return {l00, 0.0, l10, std::sqrt(std::max(c[3] - l10 * l10, 0.0))};
}

// The q with P(chi^2_D > q) = p.
inline double chi_square_quantile(int dim, double p) {
  if (dim == 2) return -2.0 * std::log(p);
  const auto tail = [dim](double q) {
    if (dim == 1) return std::erfc(std::sqrt(0.5 * q));
    return std::erfc(std::sqrt(0.5 * q)) + std::sqrt(2.0 * q / M_PI) * std::exp(-0.5 * q);  // dim 3
  };
  double lo = 0.0, hi = 1.0;
  while (tail(hi) > p) hi *= 2.0;
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (lo + hi);
    (tail(mid) > p ? lo : hi) = mid;
  }
  return hi;
}

// Both square roots in one instruction where there is one (the same correctly rounded values).
inline std::array<double, 2> square_roots(double x, double y) {
#ifdef __SSE2__
  const __m128d r = _mm_sqrt_pd(_mm_set_pd(y, x));
  return {_mm_cvtsd_f64(r), _mm_cvtsd_f64(_mm_unpackhi_pd(r, r))};
#else
  return {std::sqrt(x), std::sqrt(y)};
#endif
}

}  // namespace bridge_detail

// The tables of levels 0..max_level for kicks of spread `sigma` per component every dt, in `dim`
// dimensions. A block's bound fails with probability at most block_failure.
inline std::vector<BridgeLevel> bridge_levels(int max_level, double sigma, double dt, int dim, double block_failure) {
  using namespace bridge_detail;
  if (!(sigma > 0.0) || !(dt > 0.0) || !(block_failure > 0.0 && block_failure < 1.0))
    throw std::invalid_argument("bridge_levels: sigma, dt > 0 and 0 < failure < 1 needed");
  std::vector<BridgeLevel> levels(max_level + 1);
  const double s2 = sigma * sigma;
  for (int l = 0; l <= max_level; ++l) {
    BridgeLevel& b = levels[l];
    const double n = std::ldexp(1.0, l);
    b.n = static_cast<int>(n);
    auto cov = summary_covariance(n);
    for (double& c : cov) c *= s2;
    b.summary_root = cholesky(cov);
    b.wbar = (n - 1.0) / 2.0;
    b.sww = n * (n * n - 1.0) / 12.0;
    if (l == 0) continue;  // one interval: the path is linear, nothing to refine or bound
    const double h = n / 2.0;
    auto c = summary_covariance(h);
    for (double& x : c) x *= s2;
    const std::array<double, 4> m{1.0, 0.0, h, 1.0};
    const auto cmt = multiply(c, transpose(m));
    auto cy = multiply(m, cmt);
    for (int k = 0; k < 4; ++k) cy[k] += c[k];
    const double det = cy[0] * cy[3] - cy[1] * cy[2];
    const std::array<double, 4> inv{cy[3] / det, -cy[1] / det, -cy[2] / det, cy[0] / det};
    b.child_gain = multiply(cmt, inv);
    auto cond = multiply(b.child_gain, transpose(cmt));  // G (C M^T)^T = G M C
    for (int k = 0; k < 4; ++k) cond[k] = c[k] - cond[k];
    cond[1] = cond[2] = 0.5 * (cond[1] + cond[2]);
    b.child_root = cholesky(cond);
    // The mean and fluctuation of dev_m over the interior vertices m (closed forms of the sums
    // over j, in units of dt and dt s).
    double worst_var = 0.0;
    const double sb = n * (n - 1.0) / 2.0, sb2 = (n - 1.0) * n * (2.0 * n - 1.0) / 6.0;
    for (int mi = 1; mi < b.n; ++mi) {
      const double mm = mi, r = mm / n;
      const double sa = (mm - 1.0) * mm / 2.0, sa2 = (mm - 1.0) * mm * (2.0 * mm - 1.0) / 6.0;
      const double sab = (n - mm) * (mm - 1.0) * mm / 2.0 + sa2;
      const double g2 = sa2 - 2.0 * r * sab + r * r * sb2;
      const double g1 = sa - r * sb;
      const double gw = (sab - b.wbar * sa) - r * b.sww;
      b.mean_one = std::max(b.mean_one, std::abs(g1));
      b.mean_trend = std::max(b.mean_trend, std::abs(gw));
      worst_var = std::max(worst_var, g2 - g1 * g1 / n - (b.sww > 0.0 ? gw * gw / b.sww : 0.0));
    }
    const double q = b.n > 2 ? chi_square_quantile(dim, block_failure / (b.n - 1.0)) : 0.0;
    b.spread = b.n > 2 ? dt * sigma * std::sqrt(std::max(worst_var, 0.0) * q) : 0.0;
    b.inv_dt = 1.0 / dt;
    b.bound_one = dt * b.mean_one / n;
    b.bound_trend = dt * b.mean_trend / b.sww;
  }
  return levels;
}

// Per component: the midpoint (W, S) of a block of the given level (n intervals of dt), from
// the block's ends and two standard normals, as a sample of its law given the ends.
inline std::array<double, 2> bridge_midpoint(const BridgeLevel& level, double dt, double wa, double sa, double wb,
                                             double sb, double z0, double z1) {
  const double h = level.n / 2;
  const double A = wb - wa, B = (sb - sa) / dt - level.n * wa;
  const auto& g = level.child_gain;
  const auto& c = level.child_root;
  const double AL = g[0] * A + g[1] * B + c[0] * z0;
  const double BL = g[2] * A + g[3] * B + c[2] * z0 + c[3] * z1;
  return {wa + AL, sa + h * dt * wa + dt * BL};
}

// The bound on an undrawn block's distance from its chord, from its ends (vectors of D
// components; the header's formula, with the dt of the level's table).
template <class V>
double bridge_bound(const BridgeLevel& level, const V& wa, const V& sa, const V& wb, const V& sb) {
  if (level.n == 1) return 0.0;
  const V A = wb - wa;
  const V B = (sb - sa) * level.inv_dt - static_cast<double>(level.n) * wa;
  const V trend = B - level.wbar * A;
  const auto [a, t] = bridge_detail::square_roots(A.squaredNorm(), trend.squaredNorm());
  return a * level.bound_one + t * level.bound_trend + level.spread;
}

}  // namespace kickgas
