// Contact values (docs/observables.md, "Contact"): Y, Y_minus, Y_plus, Y_fit_systematic and
// c1c2_contact extrapolate g(r) (and g <c1.c2>) to r = sigma, which means something only where g
// has a plateau at contact. Near contact g is fitted as a power law of delta = r - sigma on the
// merged logarithmic grid (obs::fit_contact_exponent, over the bins with enough pairs below
// delta = 0.01):
//   * exponent significantly above kFlatExponent (3 SE): "divergent", the error bar is not one
//     (the value is set by the bin width); the reason quotes the exponent, its error and range;
//   * |exponent| + 3 SE below kFlatExponent: "converged", with the fit-range systematic
//     (Y_fit_systematic: the fit through delta < 0.03 minus the one through delta < 0.1);
//   * otherwise, or with fewer than a decade of bins with enough pairs: "unresolved".
// A profile that rises over the whole range but has an exponent below kNearExponent (3 SE) over
// its lowest two resolved decades is a "narrow plateau": the contact value exists (about g in the
// lowest bins) but the rise toward it lies below the fine grid's 0.002 sigma bins, so the fitted
// value misses it.
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>

#include "kickgas/observables/structure.hpp"
#include "kickgas/results.hpp"
#include "kickgas/statistics.hpp"
#include "kickgas/verdicts.hpp"

namespace kickgas {

namespace {

constexpr double kSigmas = 3.0;
// Largest local exponent still called a plateau: g changes by less than 12 % per decade.
constexpr double kFlatExponent = 0.05;
constexpr double kDeltaMax = 1e-2;  // the fit's upper end: beyond it g(r) has its regular shape
constexpr double kLowDecades = 2.0;  // the "lowest decades" of a narrow plateau
// Largest exponent over those two decades (3 SE) that still counts as levelling off: they hold
// few pairs, and a divergence is far steeper (0.24 +- 0.005 at alpha = 0, docs/observables.md).
constexpr double kNearExponent = 0.1;

std::string describe(const obs::ContactExponent& e) {
  return "local exponent " + format_number("%.3f", e.exponent) + " +- " + format_number("%.2g", e.stderr_of_exponent) + " over " +
         format_number("%.2g", e.delta_lo) + " <= r - sigma < " + format_number("%.2g", e.delta_hi) + " (" +
         std::to_string(e.pairs) + " pairs, g from " + format_number("%.3g", e.g_lo) + " to " + format_number("%.3g", e.g_hi) + ")";
}

bool flat(const obs::ContactExponent& e) {
  return e.resolved && std::abs(e.exponent) + kSigmas * e.stderr_of_exponent < kFlatExponent;
}

// The fit of one side through delta_hi: the one the reduction prepared, or, where one process holds
// every row, the fit of the merged report.
obs::ContactExponent contact_fit(const PointResult& point, const std::string& side, double delta_hi) {
  if (auto it = point.contact_fits.find({side, delta_hi}); it != point.contact_fits.end()) return it->second;
  return obs::fit_contact_exponent(point.merged, side, delta_hi);
}

// The upper end of the second fit, through the lowest two decades of the first (when it spans
// more than three).
std::optional<double> low_fit_delta_hi(const obs::ContactExponent& e) {
  if (!(e.delta_hi / e.delta_lo > std::pow(10.0, kLowDecades + 1.0))) return std::nullopt;
  return e.delta_lo * std::pow(10.0, kLowDecades);
}

// The verdict on the contact value of one side's profile ("", "_minus", "_plus").
Verdict judge(const PointResult& point, const std::string& side, const std::string& systematic) {
  const obs::ContactExponent e = contact_fit(point, side, kDeltaMax);
  const std::string profile = "g_contact_log" + side;
  if (!e.resolved)
    return {"unresolved",
            profile + ": fewer than a decade of bins with " + std::to_string(obs::kContactFitMinPairs) +
                " pairs below r - sigma = 0.01, so a plateau at contact cannot be told from a power law "
                "(sample more often: --sample-interval)",
            false};
  if (e.exponent - kSigmas * e.stderr_of_exponent > kFlatExponent) {
    std::string low;
    if (const auto low_hi = low_fit_delta_hi(e)) {
      const obs::ContactExponent l = contact_fit(point, side, *low_hi);
      if (l.resolved && l.exponent + kSigmas * l.stderr_of_exponent < kNearExponent)
        return {"narrow plateau",
                profile + " rises toward contact (" + describe(e) + ") but is flat below r - sigma = " +
                    format_number("%.2g", l.delta_hi) + " (" + describe(l) + "): the contact value is about " +
                    format_number("%.3g", l.g_lo) + ", beyond the reach of the fit through the 0.002 sigma bins",
                false};
      if (l.resolved) low = "; nearest contact, " + describe(l);
    }
    return {"divergent",
            profile + " grows without a plateau toward contact, g ~ (r - sigma)^-gamma: " + describe(e) + low +
                "; the extrapolated value is set by the bin width (n_contact_* stay finite)",
            false};
  }
  if (flat(e))
    return {"converged", profile + " is flat at contact: " + describe(e) + systematic, true};
  return {"unresolved",
          profile + ": " + describe(e) + " is neither below " + format_number("%.2f", kFlatExponent) +
              " nor significantly above it (3 SE)",
          false};
}

}  // namespace

void prepare_contact_fits(PointResult& point, const std::map<std::string, obs::ContactProfileSums>& sums,
                          const std::function<obs::ContactBatches(const std::string&)>& batches,
                          const obs::CombineSums& combine) {
  const auto all = point.merged.histograms.find("contact_pairs_log");
  const auto minus = point.merged.histograms.find("contact_pairs_log_minus");
  if (all == point.merged.histograms.end() || minus == point.merged.histograms.end()) return;
  for (const auto& [side, s] : sums) {
    const obs::ContactBatches visit = batches(side);
    const auto fit = [&](double delta_hi) {
      point.contact_fits[{side, delta_hi}] =
          obs::fit_contact_exponent(s, all->second, minus->second, side, delta_hi, 1e-7, visit, combine);
      return point.contact_fits[{side, delta_hi}];
    };
    const obs::ContactExponent e = fit(kDeltaMax);
    if (!e.resolved) continue;
    if (const auto low_hi = low_fit_delta_hi(e)) fit(*low_hi);
  }
}

void diagnose_contact(const PointResult& point, Verdicts& out) {
  if (!point.array_widths.count("g_contact_log") && !point.merged.arrays.count("g_contact_log")) return;
  std::string systematic;
  if (has_series(point, "Y_fit_systematic")) {
    const Estimate s = point_estimates(point).at("Y_fit_systematic");
    systematic = "; fit-range systematic (fit through r - sigma < 0.03 minus through < 0.1) " + format_number("%.3g", s.mean) +
                 " +- " + format_number("%.2g", s.stderr_of_mean);
  }
  const Verdict all = judge(point, "", systematic);
  for (const char* name : {"Y", "Y_fit_systematic", "c1c2_contact"})
    if (has_series(point, name)) add_verdict(out, name, all);
  if (has_series(point, "Y_minus")) add_verdict(out, "Y_minus", judge(point, "_minus", ""));
  if (has_series(point, "Y_plus")) add_verdict(out, "Y_plus", judge(point, "_plus", ""));
}

}  // namespace kickgas
