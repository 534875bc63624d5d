#pragma once
// The collisional density of x = |v12.n| / v_E near x = 0, which decides whether the averages of
// 1/|v12.n| (B_n_0, b_n_0, chi_minus, c1c2_dyn*, c1c2_over_gcos_coll) exist: for a flux-weighted
// density p(x) ~ x^beta near 0, <1/x> is finite iff beta > 0, and 1/x has a finite variance iff
// beta > 1 (log-divergent at beta = 1, molecular chaos). docs/observables.md, "Heavy tails".
#include <cstdint>
#include <string>

#include "kickgas/observer.hpp"

namespace kickgas {

// Power-law fit of the cumulative fraction F(x) = P(|v12.n| < x v_E) ~ x^(beta+1) below x_fit.
struct SmallSpeedExponent {
  std::uint64_t total = 0;       // collisions in the histogram
  std::uint64_t fit_counts = 0;  // collisions below x_fit (underflow included)
  double x_fit = 0.0;            // upper end of the fit, units of v_E (a decade edge)
  double beta = 0.0;             // p(x) ~ x^beta
  double beta_stderr = 0.0;
  bool fitted = false;           // false: fewer than kMinFitCounts below 0.1 v_E
};

// Maximum-likelihood fit (multinomial counts of the log10(x) bins below x_fit and the underflow,
// cell probabilities from F(x) ~ x^gamma, gamma = beta + 1), standard error from the Fisher
// information. x_fit is the smallest decade edge 10^-j (j = 1..6) with at least kFitCounts
// collisions below it (0.1 if none has), so the fit is as close to x = 0 as the counts allow.
// `h` is the histogram of log10(x) (P_log10_gn), uniform bins with an integer number per decade.
SmallSpeedExponent fit_small_speed_exponent(const Histogram& h);

// The verdict rule (diagnose_heavy_tails, docs/observables.md "Heavy tails").
inline constexpr std::uint64_t kFitCounts = 400;     // SE(beta) ~ (beta + 1)/20 at this many
inline constexpr std::uint64_t kMinFitCounts = 100;  // fewer below 0.1 v_E: undetermined
inline constexpr double kMaxBetaStderr = 0.25;       // larger: undetermined
inline constexpr double kVerdictStandardErrors = 2.0;

}  // namespace kickgas
