// Verdicts on the averages of 1/|v12.n| from the collisional density of |v12.n| near 0, and on
// those of 1/v12 from the density of v12 (heavy_tails.hpp; docs/observables.md, "Heavy tails").
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "kickgas/heavy_tails.hpp"
#include "kickgas/observables/common.hpp"
#include "kickgas/results.hpp"
#include "kickgas/verdicts.hpp"

namespace kickgas {

namespace {

// Cells of the fit: [0, e_0) (the underflow) and the bins below x_fit, as edges u = x / x_fit.
struct Cells {
  std::vector<double> upper;        // upper edge of each cell, u in (0, 1]
  std::vector<double> counts;
};

// Log-likelihood of the multinomial counts of the cells when P(u < e) = e^gamma.
double log_likelihood(const Cells& c, double gamma) {
  double L = 0.0, below = 0.0;  // below: e^gamma at the cell's lower edge
  for (std::size_t k = 0; k < c.upper.size(); ++k) {
    const double above = std::pow(c.upper[k], gamma);
    if (c.counts[k] > 0.0) L += c.counts[k] * std::log(std::max(above - below, 1e-300));
    below = above;
  }
  return L;
}

// Fisher information of n counts about gamma: n sum_k q_k'^2 / q_k, q_k the cell probabilities.
double fisher_information(const Cells& c, double gamma, double n) {
  double info = 0.0, below = 0.0, dbelow = 0.0;
  for (std::size_t k = 0; k < c.upper.size(); ++k) {
    const double above = std::pow(c.upper[k], gamma), dabove = above * std::log(c.upper[k]);
    const double q = above - below, dq = dabove - dbelow;
    if (q > 0.0) info += dq * dq / q;
    below = above;
    dbelow = dabove;
  }
  return n * info;
}

}  // namespace

SmallSpeedExponent fit_small_speed_exponent(const Histogram& h) {
  SmallSpeedExponent out;
  out.total = h.total();
  const int bins = static_cast<int>(h.counts.size());
  if (bins == 0) return out;
  const double width = (h.hi - h.lo) / bins;  // in log10(x)
  // The bin whose upper edge is x = 10^-j, or -1 if 10^-j is not a bin edge inside the range.
  auto edge_bin = [&](int j) {
    const double k = (-j - h.lo) / width;
    const long r = std::lround(k);
    return (std::abs(k - static_cast<double>(r)) < 1e-9 && r >= 1 && r <= bins) ? static_cast<int>(r) : -1;
  };
  auto counts_below = [&](int nbins) {
    std::uint64_t s = h.underflow;
    for (int k = 0; k < nbins; ++k) s += h.counts[static_cast<std::size_t>(k)];
    return s;
  };
  int fit_bins = -1;
  for (int j = 6; j >= 1 && fit_bins < 0; --j) {
    const int b = edge_bin(j);
    if (b > 0 && counts_below(b) >= kFitCounts) {
      fit_bins = b;
      out.x_fit = std::pow(10.0, -j);
    }
  }
  if (fit_bins < 0) {
    fit_bins = edge_bin(1);
    out.x_fit = 0.1;
    if (fit_bins < 0) return out;
  }
  out.fit_counts = counts_below(fit_bins);
  if (out.fit_counts < kMinFitCounts) return out;

  Cells cells;
  const double log_fit = std::log10(out.x_fit);
  cells.upper.push_back(std::pow(10.0, h.lo - log_fit));
  cells.counts.push_back(static_cast<double>(h.underflow));
  for (int k = 0; k < fit_bins; ++k) {
    cells.upper.push_back(std::pow(10.0, h.lo + width * (k + 1) - log_fit));
    cells.counts.push_back(static_cast<double>(h.counts[static_cast<std::size_t>(k)]));
  }
  cells.upper.back() = 1.0;
  // gamma = beta + 1 in [1e-3, 30]: a grid in log gamma, then golden-section refinement.
  const double lo = std::log(1e-3), hi = std::log(30.0);
  const int grid = 200;
  int best = 0;
  double best_L = -INFINITY;
  for (int i = 0; i <= grid; ++i) {
    const double L = log_likelihood(cells, std::exp(lo + (hi - lo) * i / grid));
    if (L > best_L) { best_L = L; best = i; }
  }
  double a = lo + (hi - lo) * std::max(best - 1, 0) / grid, b = lo + (hi - lo) * std::min(best + 1, grid) / grid;
  const double r = 0.5 * (std::sqrt(5.0) - 1.0);
  double x1 = b - r * (b - a), x2 = a + r * (b - a);
  double f1 = log_likelihood(cells, std::exp(x1)), f2 = log_likelihood(cells, std::exp(x2));
  for (int it = 0; it < 100; ++it) {
    if (f1 > f2) {  // the maximum is in [a, x2]
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = b - r * (b - a);
      f1 = log_likelihood(cells, std::exp(x1));
    } else {  // in [x1, b]
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + r * (b - a);
      f2 = log_likelihood(cells, std::exp(x2));
    }
  }
  const double gamma = std::exp(0.5 * (a + b));
  out.beta = gamma - 1.0;
  out.beta_stderr = 1.0 / std::sqrt(fisher_information(cells, gamma, static_cast<double>(out.fit_counts)));
  out.fitted = true;
  return out;
}

namespace {

std::string shortest(double v) { return format_number("%g", v); }

// The verdict on an average of 1/x (x = |v12.n| or v12) from the fitted exponent (docs/observables.md, "Heavy
// tails"): undetermined with fewer than kMinFitCounts collisions below 0.1 v_E or an error of beta
// above kMaxBetaStderr; converged if beta > 0 by more than 2 SE; divergent otherwise (at beta = 0
// the average diverges logarithmically, so a beta not shown to be positive is not a converged
// one). The error bar of a converged average is meaningful when beta >= 1 within 2 SE (the
// variance of 1/x is then finite, or log-divergent as under molecular chaos); below that the
// variance is infinite.
Verdict judge(const SmallSpeedExponent& f, const std::string& x) {
  const double z = kVerdictStandardErrors;
  if (!f.fitted)
    return {"undetermined",
            "only " + std::to_string(f.fit_counts) + " of " + std::to_string(f.total) +
                " collisions have " + x + " < 0.1 v_E (need " + std::to_string(kMinFitCounts) +
                ") to find the density near 0 that decides whether the average exists",
            false};
  const std::string fit = "density of " + x + " ~ " + x + "^beta near 0, beta = " + format_fixed(f.beta, 3) + " +- " +
                          format_fixed(f.beta_stderr, 3) + " (fit below " + shortest(f.x_fit) + " v_E, " +
                          std::to_string(f.fit_counts) + " of " + std::to_string(f.total) + " collisions)";
  if (f.beta_stderr > kMaxBetaStderr)
    return {"undetermined", fit + ": too uncertain to tell beta = 0 (divergent) from 1 (molecular chaos)", false};
  if (f.beta - z * f.beta_stderr > 0.0) {
    if (f.beta + z * f.beta_stderr >= 1.0)
      return {"converged",
              fit + ": the average exists (beta > 0 by more than 2 SE) and 1/" + x + " has at most a log-divergent "
                    "variance (beta >= 1 within 2 SE), so the batch error bar stands",
              true};
    return {"infinite variance",
            fit + ": the average exists (beta > 0 by more than 2 SE) but 1/" + x + " has an infinite variance "
                  "(beta < 1 by more than 2 SE): the plain mean converges slowly and its batch error bar is not "
                  "a standard error",
            false};
  }
  return {"divergent",
          fit + ": the average diverges (beta is not above 0 by 2 SE); the plain mean grows with the run length "
                "and its error bar is not one" +
              std::string(x == "|v12.n|" ? "; the _cut values are finite but depend on the cutoff" : ""),
          false};
}

}  // namespace

namespace {

// The averages of |cos|^{m-1} / v12 (B_0_m, b_0_m, m >= 1) from the density of v12 near 0: the
// same thresholds, since |cos| <= 1 makes 1/v12's conditions sufficient (and for m = 1 exact).
// Under molecular chaos the density vanishes as v12^d (beta = d); where clusters make collisions
// at tiny relative speed common it can fall below 1, and the batch error bar then understates the
// scatter of the runs.
void diagnose_inverse_speed(const PointResult& point, Verdicts& out) {
  std::vector<std::string> averages;
  for (int m = 1; m < 5; ++m)
    for (const char* B : {"B_0_", "b_0_"}) averages.push_back(B + std::to_string(m));
  std::erase_if(averages, [&](const std::string& n) { return !has_series(point, n); });
  const auto h = point.merged.histograms.find("P_log10_g");
  if (averages.empty() || h == point.merged.histograms.end()) return;  // (files from before it)
  // Only a tail shown to be heavy takes the error bar away: under molecular chaos few collisions
  // come below 0.1 v_E (a fraction 3e-4 in 2D), too few to fit, and that scarcity is itself the
  // thin tail (unlike |v12.n|, whose chaos density, beta = 1, sits on the threshold).
  const Verdict v = judge(fit_small_speed_exponent(h->second), "v12");
  if (v.stderr_meaningful || v.status == "undetermined") return;
  for (const auto& name : averages) add_verdict(out, name, v);
}

}  // namespace

void diagnose_heavy_tails(const PointResult& point, Verdicts& out) {
  diagnose_inverse_speed(point, out);
  std::vector<std::string> averages;  // the averages of 1/|v12.n| that the point has
  for (int n = 0; n < 5; ++n)
    for (const char* B : {"B_", "b_"}) averages.push_back(B + std::to_string(n) + "_0");
  for (const char* name : {"chi_minus", "c1c2_dyn_minus", "c1c2_dyn", "c1c2_over_gcos_coll"}) averages.emplace_back(name);
  std::erase_if(averages, [&](const std::string& n) { return !has_series(point, n); });
  if (averages.empty()) return;

  const auto h = point.merged.histograms.find("P_log10_gn");
  if (h == point.merged.histograms.end()) {
    for (const auto& name : averages)
      add_verdict(out, name,
                  {"undetermined",
                   "the density of |v12.n| near 0, which decides whether this average exists, was not recorded "
                   "(histogram P_log10_gn of the observable moments)",
                   false});
    return;
  }
  const SmallSpeedExponent fit = fit_small_speed_exponent(h->second);
  const Verdict v = judge(fit, "|v12.n|");
  for (const auto& name : averages) add_verdict(out, name, v);
  if (v.status != "divergent" && v.status != "infinite variance") return;
  // The replacement 2/x_c below x_c is exact for a density linear near 0 (beta = 1) only.
  for (const auto& name : averages)
    for (int j = 0; j < obs::kCutoffs; ++j) {
      const std::string cut = name + obs::cutoff_suffix(j);
      if (!has_series(point, cut)) continue;
      add_verdict(out, cut,
                  {"cutoff-dependent",
                   "the value with 1/|v12.n| replaced by 2/x_c below x_c = " +
                       shortest(obs::kNormalSpeedCutoffs[static_cast<std::size_t>(j)]) +
                       " v_E: finite, with a meaningful error bar, but not the average, since the density near 0 "
                       "is not linear (beta = " + format_fixed(fit.beta, 3) + " +- " + format_fixed(fit.beta_stderr, 3) + ")",
                   true});
    }
}

}  // namespace kickgas
