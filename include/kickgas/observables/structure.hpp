#pragma once
// "structure": short-scale structure, static (from the static samples) and dynamic (from the
// collisions); docs/observables.md, eqs. g-unc, sumY, a21, g-min-coll, a22, a23.
//
// Static, per batch, over all pairs closer than r_max = 4 at every static sample (cell list, O(N)
// per sample): bins of width 0.02 on [1, 4), r_k = 1 + 0.02 (k + 1/2),
//   g(r_k)      = pairs in bin k / (samples N (N-1)/2 V_k / L^d),  V_k the shell volume
//   g_minus(r)  = 2 x approaching pairs ((v_i - v_j).(r_i - r_j) < 0) / same, g_plus likewise for
//                 receding pairs, so g = (g_minus + g_plus)/2 (eq. sumY)
//   c1c2(r)     = mean of c_i.c_j over the pairs in the bin (eq. a21), c = (v - V)/v0 with V and
//                 T = sum|v - V|^2/(d (N-1)) of the sample
// as per-batch rows in Report.arrays (g_r, g_r_minus, g_r_plus, c1c2_r; 150 values per batch).
// Near contact, for the pairs with r < 1.1, the same g, g_minus, g_plus on two more grids in
// delta = r - 1 (docs/observables.md, "Contact"):
//   g_contact_fine*  50 bins of 0.002 on [0, 0.1) (overlaps by round-off in the first);
//   g_contact_log*   31 bins: delta < 1e-7 (with the overlaps), then log10(delta) uniform on
//                    [-7, -1) with 5 bins per decade;
// the log grid's pair counts also as merged histograms of log10(delta) (contact_pairs_log, and
// contact_pairs_log_minus for the approaching pairs; underflow = delta < 1e-7) with the sample
// count per batch in the series static_samples, so the verdicts see exact integer counts. Series:
//   Y, Y_minus, Y_plus  least-squares quadratic in delta through the 50 fine bins, at delta = 0
//   Y_fit_systematic    the same fit through the first 15 fine bins (delta < 0.03) minus Y
//   c1c2_contact        fit(g c1c2)/fit(g), both through the 50 fine bins
//   n_contact_1emM      mean number of neighbours with delta < 10^-M, M = 6..1: 2 pairs/(samples N)
// Their error bars are the spread of the per-batch values. Whether g has a finite contact value
// at all is decided from the merged data (obs::fit_contact_exponent, src/diagnose_contact.cpp).
// Pairs are counted through their nearest image only, so in a box with L < 2 r_max the profile
// beyond r = L/2 is incomplete.
//
// Dynamic, per batch, from the collisions (g_n = |g.n|, reduced with the running T as in
// "collisional"; w = 1/g_n):
//   chi_minus       = (2 omega / (Omega_d n)) <1/|v12.n|>_coll         (eq. g-min-coll; = chi_E B_0_0)
//   c1c2_dyn_minus  = <c1.c2 w>_coll / <w>_coll                        (eq. a23, first line)
//   c1c2_dyn        = c1c2_dyn_minus + ((1 - alpha)/4) <g_n>_coll / <w>_coll   (eq. a22, derived in
//                     docs/observables.md from flux continuity, eq. fluxcont)
// plain means of heavy-tailed averages, each with its cutoff scan NAME_cut0p1 ... NAME_cut0p003
// (1/|v12.n| replaced by 2/x_c below x_c, obs::InverseSpeedScan; see moments.hpp).
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "kickgas/bytes.hpp"
#include "kickgas/exact_sum.hpp"
#include "kickgas/observables/common.hpp"
#include "kickgas/observables/series_observer.hpp"
#include "kickgas/theory.hpp"

namespace kickgas {

namespace obs {

// Weights a_k with intercept = sum_k a_k y_k for the least-squares polynomial of the given degree
// through the points (x_k, y_k), evaluated at x = 0.
inline std::vector<double> intercept_weights(const std::vector<double>& x, int degree) {
  const int p = degree + 1;
  // Normal equations A c = X^T y with A = X^T X; the intercept is row 0 of A^{-1} X^T.
  std::vector<double> A(static_cast<std::size_t>(p * p), 0.0);
  for (double xk : x)
    for (int i = 0; i < p; ++i)
      for (int j = 0; j < p; ++j) A[static_cast<std::size_t>(i * p + j)] += std::pow(xk, i + j);
  // Solve A e = unit vector 0 (A is symmetric, so e^T X^T is row 0 of A^{-1} X^T).
  std::vector<double> e(static_cast<std::size_t>(p), 0.0);
  e[0] = 1.0;
  for (int col = 0; col < p; ++col) {  // Gauss-Jordan with partial pivoting
    int piv = col;
    for (int r = col + 1; r < p; ++r)
      if (std::abs(A[static_cast<std::size_t>(r * p + col)]) > std::abs(A[static_cast<std::size_t>(piv * p + col)])) piv = r;
    for (int j = 0; j < p; ++j) std::swap(A[static_cast<std::size_t>(col * p + j)], A[static_cast<std::size_t>(piv * p + j)]);
    std::swap(e[static_cast<std::size_t>(col)], e[static_cast<std::size_t>(piv)]);
    const double d = A[static_cast<std::size_t>(col * p + col)];
    for (int j = 0; j < p; ++j) A[static_cast<std::size_t>(col * p + j)] /= d;
    e[static_cast<std::size_t>(col)] /= d;
    for (int r = 0; r < p; ++r) {
      if (r == col) continue;
      const double f = A[static_cast<std::size_t>(r * p + col)];
      for (int j = 0; j < p; ++j) A[static_cast<std::size_t>(r * p + j)] -= f * A[static_cast<std::size_t>(col * p + j)];
      e[static_cast<std::size_t>(r)] -= f * e[static_cast<std::size_t>(col)];
    }
  }
  std::vector<double> w(x.size(), 0.0);
  for (std::size_t k = 0; k < x.size(); ++k)
    for (int i = 0; i < p; ++i) w[k] += e[static_cast<std::size_t>(i)] * std::pow(x[k], i);
  return w;
}

// The logarithmic grid near contact, in delta = r - 1: row 0 holds delta < 1e-7 (and the pairs
// that overlap by round-off), rows 1..30 have log10(delta) uniform on [-7, -1), 5 per decade.
inline constexpr int kContactLogPerDecade = 5, kContactLogBins = 30;
inline constexpr double kContactLogMin = -7.0;  // log10 of the smallest resolved delta

inline int contact_log_row(double delta) {
  if (!(delta >= 1e-7)) return 0;
  const int k = static_cast<int>((std::log10(delta) - kContactLogMin) * kContactLogPerDecade);
  return 1 + std::clamp(k, 0, kContactLogBins - 1);
}
inline std::pair<double, double> contact_log_row_edges(int row) {
  if (row == 0) return {0.0, 1e-7};
  return {std::pow(10.0, kContactLogMin + (row - 1.0) / kContactLogPerDecade),
          std::pow(10.0, kContactLogMin + static_cast<double>(row) / kContactLogPerDecade)};
}
// The histogram of log10(delta) whose bins are rows 1..30 (underflow: row 0).
inline Histogram contact_log_histogram() {
  return Histogram(kContactLogMin, kContactLogMin + static_cast<double>(kContactLogBins) / kContactLogPerDecade,
                   kContactLogBins);
}
// Volume of the shell 1 + a <= r < 1 + b, (Omega_d/d)((1 + b)^d - (1 + a)^d), accurate for a, b ~ 1e-7.
inline double shell_volume(double a, double b, int d) {
  return theory::omega_d(d) / d * (std::expm1(d * std::log1p(b)) - std::expm1(d * std::log1p(a)));
}

// g ~ delta^-gamma near contact: a power law fitted to a point's merged log-grid profile
// (docs/observables.md, "Contact"). The range runs down from delta_hi, at most to delta_min, over
// contiguous bins that each hold at least kContactFitMinPairs pairs (and stay non-empty when any
// one batch is left out); at least one decade is needed. ln g against ln delta (geometric bin
// centres) by least squares weighted with the pair counts; the error bar is the jackknife over
// batches (a pair at contact is seen at successive samples, so the counts are not Poisson), or
// the Poisson one with fewer than 4 batches.
inline constexpr std::uint64_t kContactFitMinPairs = 20;
inline constexpr int kContactLogRow = kContactLogBins + 1;  // row 0 (delta < 1e-7), then the log bins

struct ContactExponent {
  bool resolved = false;  // at least one decade of bins with enough pairs
  double exponent = std::numeric_limits<double>::quiet_NaN();          // gamma
  double stderr_of_exponent = std::numeric_limits<double>::quiet_NaN();
  double delta_lo = std::numeric_limits<double>::quiet_NaN(), delta_hi = std::numeric_limits<double>::quiet_NaN();
  int bins = 0;
  std::uint64_t pairs = 0;  // in the fit range
  std::size_t batches = 0;
  double g_lo = std::numeric_limits<double>::quiet_NaN();  // pooled g in the range's lowest bin
  double g_hi = std::numeric_limits<double>::quiet_NaN();  // and in its highest
};

// What the fit needs from one side's profile rows g_b (g_contact_log{side}, one row per batch) and
// the batches' sample counts S_b (series static_samples), summed over replicas and ranks exactly
// (the ensemble reduction, src/results.cpp): sum_b S_b, sum_b S_b g_bk and max_b S_b g_bk.
struct ContactProfileSums {
  ExactSum samples;
  std::array<ExactSum, kContactLogRow> weighted;
  std::array<double, kContactLogRow> largest;
  std::uint64_t batches = 0;
  bool consistent = true;  // every replica with samples has one row per batch

  ContactProfileSums() { largest.fill(-std::numeric_limits<double>::infinity()); }
  void add(const std::vector<double>& rows, const std::vector<double>& S) {
    if (rows.size() != S.size() * kContactLogRow) {
      consistent = false;
      return;
    }
    batches += S.size();
    for (std::size_t b = 0; b < S.size(); ++b) {
      samples.add(S[b]);
      for (std::size_t k = 0; k < kContactLogRow; ++k) {
        const double term = S[b] * rows[b * kContactLogRow + k];
        weighted[k].add(term);
        largest[k] = std::max(largest[k], term);
      }
    }
  }
  void merge(const ContactProfileSums& o) {
    samples.merge(o.samples);
    for (std::size_t k = 0; k < kContactLogRow; ++k) {
      weighted[k].merge(o.weighted[k]);
      largest[k] = std::max(largest[k], o.largest[k]);
    }
    batches += o.batches;
    consistent = consistent && o.consistent;
  }
  void save(ByteWriter& w) const {
    samples.save(w);
    for (const auto& x : weighted) x.save(w);
    for (double x : largest) w.put(x);
    w.put(batches);
    w.put<std::uint8_t>(consistent ? 1 : 0);
  }
  void load(ByteReader& r) {
    samples.load(r);
    for (auto& x : weighted) x.load(r);
    for (double& x : largest) x = r.get<double>();
    batches = r.get<std::uint64_t>();
    consistent = r.get<std::uint8_t>() != 0;
  }
};

// The jackknife's visit of the batches this process holds: visit(S_b, row_b) for each.
using ContactBatches = std::function<void(const std::function<void(double, const double*)>&)>;
// Adds up exact sums over the processes in place (nothing to do in one process); every process
// calls it at the same points, so the fit below is collective where it is given one that is.
using CombineSums = std::function<void(std::vector<ExactSum>&)>;

// side: "" (all pairs), "_minus" (approaching) or "_plus" (receding); all and minus are the
// histograms contact_pairs_log and contact_pairs_log_minus.
inline ContactExponent fit_contact_exponent(const ContactProfileSums& sums, const Histogram& all,
                                            const Histogram& minus, const std::string& side, double delta_hi,
                                            double delta_min, const ContactBatches& batches,
                                            const CombineSums& combine) {
  ContactExponent out;
  const std::size_t B = sums.batches;
  if (B == 0 || !sums.consistent) return out;
  out.batches = B;
  auto count = [&](int row) -> std::uint64_t {  // pairs in a log row (row >= 1)
    const auto k = static_cast<std::size_t>(row - 1);
    const std::uint64_t a = all.counts.at(k), m = minus.counts.at(k);
    return side == "_minus" ? m : side == "_plus" ? a - m : a;
  };
  const double S_total = sums.samples.value();
  std::array<double, kContactLogRow> sum{};  // sum_b S_b g_b
  for (std::size_t k = 0; k < kContactLogRow; ++k) sum[k] = sums.weighted[k].value();
  // Non-empty with any one batch left out: sum - S_b g_bk > 0 for every b.
  auto usable = [&](int k) {
    if (count(k) < kContactFitMinPairs) return false;
    return B < 4 || sum[static_cast<std::size_t>(k)] > sums.largest[static_cast<std::size_t>(k)];
  };
  const int k_hi = static_cast<int>(std::lround((std::log10(delta_hi) - kContactLogMin) * kContactLogPerDecade));
  const int k_min = 1 + static_cast<int>(std::lround((std::log10(delta_min) - kContactLogMin) * kContactLogPerDecade));
  if (k_hi < 1 || k_hi > kContactLogBins || !usable(k_hi)) return out;
  int k_lo = k_hi;
  while (k_lo > std::max(1, k_min) && usable(k_lo - 1)) --k_lo;
  out.bins = k_hi - k_lo + 1;
  out.delta_lo = contact_log_row_edges(k_lo).first;
  out.delta_hi = contact_log_row_edges(k_hi).second;
  for (int k = k_lo; k <= k_hi; ++k) out.pairs += count(k);
  out.g_lo = sum[static_cast<std::size_t>(k_lo)] / S_total;
  out.g_hi = sum[static_cast<std::size_t>(k_hi)] / S_total;
  if (out.bins < kContactLogPerDecade) return out;
  out.resolved = true;
  // Weighted least-squares slope of ln g against ln delta; returns (slope, Poisson variance).
  auto fit = [&](const std::array<double, kContactLogRow>& g) {
    double W = 0.0, Wx = 0.0, Wy = 0.0;
    for (int k = k_lo; k <= k_hi; ++k) {
      const double w = static_cast<double>(count(k));
      const double x = std::numbers::ln10 * (kContactLogMin + (k - 0.5) / kContactLogPerDecade);
      W += w;
      Wx += w * x;
      Wy += w * std::log(g[static_cast<std::size_t>(k)]);
    }
    const double xm = Wx / W, ym = Wy / W;
    double Sxx = 0.0, Sxy = 0.0;
    for (int k = k_lo; k <= k_hi; ++k) {
      const double w = static_cast<double>(count(k));
      const double x = std::numbers::ln10 * (kContactLogMin + (k - 0.5) / kContactLogPerDecade) - xm;
      Sxx += w * x * x;
      Sxy += w * x * (std::log(g[static_cast<std::size_t>(k)]) - ym);
    }
    return std::pair<double, double>{Sxy / Sxx, 1.0 / Sxx};
  };
  const auto [slope, poisson_var] = fit(sum);  // the overall scale of g does not change the slope
  out.exponent = -slope;
  out.stderr_of_exponent = std::sqrt(poisson_var);
  if (B >= 4) {
    // The jackknife over batches: gamma_b from the profile without batch b; two exact sums over
    // all batches, of gamma_b and then of (gamma_b - mean)^2.
    auto leave_out = [&](double S_b, const double* row) {
      std::array<double, kContactLogRow> loo{};
      for (int k = k_lo; k <= k_hi; ++k)
        loo[static_cast<std::size_t>(k)] = sum[static_cast<std::size_t>(k)] - S_b * row[k];
      return -fit(loo).first;
    };
    std::vector<ExactSum> total(1);
    batches([&](double S_b, const double* row) { total[0].add(leave_out(S_b, row)); });
    combine(total);
    const double mean = total[0].value() / static_cast<double>(B);
    std::vector<ExactSum> squares(1);
    batches([&](double S_b, const double* row) {
      const double d = leave_out(S_b, row) - mean;
      squares[0].add(d * d);
    });
    combine(squares);
    out.stderr_of_exponent = std::sqrt(squares[0].value() * (static_cast<double>(B) - 1.0) / static_cast<double>(B));
  }
  return out;
}

// The same for one report holding all batches (in one process). Reads the arrays
// g_contact_log{side}, the series static_samples and the histograms contact_pairs_log{,_minus}.
inline ContactExponent fit_contact_exponent(const Report& r, const std::string& side, double delta_hi = 1e-2,
                                            double delta_min = 1e-7) {
  const auto rows_it = r.arrays.find("g_contact_log" + side);
  const auto samples_it = r.series.find("static_samples");
  const auto all_it = r.histograms.find("contact_pairs_log");
  const auto minus_it = r.histograms.find("contact_pairs_log_minus");
  if (rows_it == r.arrays.end() || samples_it == r.series.end() || all_it == r.histograms.end() ||
      minus_it == r.histograms.end())
    return {};
  const std::vector<double>& rows = rows_it->second;
  const std::vector<double>& S = samples_it->second;
  ContactProfileSums sums;
  sums.add(rows, S);
  const ContactBatches batches = [&](const std::function<void(double, const double*)>& visit) {
    for (std::size_t b = 0; b < S.size(); ++b) visit(S[b], rows.data() + b * kContactLogRow);
  };
  return fit_contact_exponent(sums, all_it->second, minus_it->second, side, delta_hi, delta_min, batches,
                              [](std::vector<ExactSum>&) {});
}

}  // namespace obs

template <int D>
class StructureObserver : public SeriesObserver<D, StructureObserver<D>> {
 public:
  static constexpr double kRMin = 1.0, kRMax = 4.0, kDr = 0.02;
  static constexpr int kBins = 150;  // (kRMax - kRMin) / kDr
  // Near contact (delta = r - 1 < kContactMax): the fine linear grid and the logarithmic grid.
  static constexpr double kContactMax = 0.1;
  static constexpr double kFineDr = 0.002;
  static constexpr int kFineBins = 50;          // kContactMax / kFineDr
  static constexpr int kFitBins = kFineBins;    // Y: quadratic through delta in [0, 0.1)
  static constexpr int kNarrowFitBins = 15;     // Y_fit_systematic: through delta in [0, 0.03)
  static constexpr int kFitDegree = 2;
  static constexpr int kLogRow = obs::kContactLogBins + 1;  // the bin below 1e-7, then the log bins

  explicit StructureObserver(const ObserverContext& ctx)
      : ctx_(ctx), tracker_(ctx.model.N), dyn_scan_(obs::reference_thermal_speed()) {
    std::vector<double> x(kFitBins);
    for (int k = 0; k < kFitBins; ++k) x[static_cast<std::size_t>(k)] = kFineDr * (k + 0.5);  // delta_k
    const auto w = obs::intercept_weights(x, kFitDegree);
    std::copy(w.begin(), w.end(), fit_.begin());
    x.resize(kNarrowFitBins);
    const auto wn = obs::intercept_weights(x, kFitDegree);
    std::copy(wn.begin(), wn.end(), fit_narrow_.begin());
    const std::string rows = "per-batch rows of 150 bins, r_k = 1 + 0.02 (k + 1/2), k = 0..149";
    const std::string fine = "per-batch rows of 50 bins, r_k = 1 + 0.002 (k + 1/2), k = 0..49 (round-off overlaps in k = 0)";
    const std::string log_rows =
        "per-batch rows of 31 values in delta = r - 1: [0, 1e-7) (with round-off overlaps), then "
        "[10^(-7 + (k-1)/5), 10^(-7 + k/5)) for k = 1..30";
    auto& notes = this->results_.notes;
    notes["g_r"] = "g(r): " + rows;
    notes["g_r_minus"] = "g(r) of approaching pairs, normalised so that g = (g_minus + g_plus)/2: " + rows;
    notes["g_r_plus"] = "g(r) of receding pairs: " + rows;
    notes["c1c2_r"] = "<c1.c2>(r) (eq. a21; NaN for an empty bin): " + rows;
    for (const std::string side : {"", "_minus", "_plus"}) {
      const std::string what = side.empty() ? "g" : side == "_minus" ? "g_minus (approaching pairs)" : "g_plus (receding pairs)";
      notes["g_contact_fine" + side] = what + " near contact: " + fine;
      notes["g_contact_log" + side] = what + " near contact, logarithmic grid: " + log_rows;
    }
    notes["contact_pairs_log"] =
        "pair counts in log10(r - 1), 30 bins on [-7, -1), underflow = r - 1 < 1e-7; normalisation: "
        "the sum of static_samples, N and L (docs/observables.md, Contact)";
    notes["contact_pairs_log_minus"] = "as contact_pairs_log, approaching pairs only";
    notes["static_samples"] = "static samples in the batch (the normalisation of the contact histograms)";
    this->results_.histograms["contact_pairs_log"] = obs::contact_log_histogram();
    this->results_.histograms["contact_pairs_log_minus"] = obs::contact_log_histogram();
    for (const char* name : {"chi_minus", "c1c2_dyn_minus", "c1c2_dyn"})
      notes[name] = std::string("heavy tail: plain mean, weighted by 1/|g.n|, whose average diverges unless the "
                                "density of |g.n| vanishes at 0; see its verdict and the cutoff scan ") +
                    name + "_cut0p1 ... _cut0p003 (docs/observables.md, Heavy tails)";
  }
  std::string name() const override { return "structure"; }
  std::unique_ptr<Observer<D>> clone_empty() const override { return std::make_unique<StructureObserver<D>>(ctx_); }

  void begin_batch(const StateView<D>& s) override {
    tracker_.begin(s);
    all_.fill(0);
    minus_.fill(0);
    plus_.fill(0);
    c1c2_.fill(0.0);
    near_ = NearContact{};
    samples_ = 0;
    dyn_scan_.clear();
    gn_sum_ = 0.0;
    collisions_ = 0;
  }

  void on_sample(const StateView<D>& s) override {
    const int n = static_cast<int>(s.positions.size());
    if (n < 2) return;
    Vec<D> V = Vec<D>::Zero();
    for (const auto& v : s.velocities) V += v;
    V /= static_cast<double>(n);
    double sum2 = 0.0;
    for (const auto& v : s.velocities) sum2 += (v - V).squaredNorm();
    const double inv_v0_sq = D * (n - 1.0) / (2.0 * sum2);  // 1 / (2 T)
    const double L = s.box_length, half = 0.5 * L;
    // dr = r_i - r_j (an image of it closer than L/2 when it matters), u the CM-frame velocities.
    auto visit = [&](const Vec<D>& dr, const Vec<D>& ui, const Vec<D>& uj) {
      const double r2 = dr.squaredNorm();
      if (r2 >= kRMax * kRMax) return;
      const double r = std::sqrt(r2);
      const int bin = std::clamp(static_cast<int>((r - kRMin) / kDr), 0, kBins - 1);  // r < 1: round-off
      const auto b = static_cast<std::size_t>(bin);
      const bool approaching = (ui - uj).dot(dr) < 0.0;
      const double c1c2 = ui.dot(uj) * inv_v0_sq;
      ++all_[b];
      if (approaching) ++minus_[b]; else ++plus_[b];
      c1c2_[b] += c1c2;
      if (r < kRMin + kContactMax) near_.add(r - kRMin, approaching, c1c2);
    };
    // Velocities in the centre-of-mass frame, sorted by cell (contiguous for the pair loops).
    const int cells = static_cast<int>(std::floor(L / kRMax));
    sort_into_cells(s, V, cells < 3 ? 1 : cells);
    if (cells < 3) {
      for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j) {
          Vec<D> dr = pos_[i] - pos_[j];
          for (int k = 0; k < D; ++k) {  // minimum image (positions are in [0, L))
            if (dr[k] > half) dr[k] -= L;
            else if (dr[k] < -half) dr[k] += L;
          }
          visit(dr, vel_[i], vel_[j]);
        }
    } else {
      for_each_close_pair(cells, L, visit);
    }
    ++samples_;
  }

  void on_collision(const CollisionRecord<D>& c) override {
    const double s = tracker_.inverse_thermal_speed();
    const Vec<D> V = tracker_.mean_velocity();
    const double c1c2 = (c.vi_before - V).dot(c.vj_before - V) * s * s;
    const double gn_phys = std::abs((c.vi_before - c.vj_before).dot(c.normal));
    // The scan weights 1/|v12.n|; the reduced 1/g_n is v0/|v12.n|.
    dyn_scan_.add(gn_phys, {1.0, 1.0 / s, c1c2 / s});
    gn_sum_ += gn_phys * s;
    ++collisions_;
    tracker_.collision(c);
  }
  void on_kick(const KickRecord<D>& k) override { tracker_.kick(k); }

  void end_batch(const StateView<D>& s, const BatchInfo& b) override {
    tracker_.finish(s.time);
    if (samples_ > 0) push_static(s.box_length);
    if (collisions_ > 0 && b.duration > 0.0) {
      const double C = static_cast<double>(collisions_);
      const double omega = obs::collision_frequency(C, ctx_.model.N, b.duration);
      const double pre = 2.0 * omega / (theory::omega_d(D) * ctx_.units.number_density);
      const double post = 0.25 * (1.0 - ctx_.model.alpha);
      for (int v = DynScan::kPlain; v < obs::kCutoffs; ++v) {
        const std::string suffix = v == DynScan::kPlain ? "" : obs::cutoff_suffix(v);
        const double w = dyn_scan_.sum(v, kW), minus = dyn_scan_.sum(v, kC1c2W) / w;
        this->push("chi_minus" + suffix, pre * dyn_scan_.sum(v, kWPhys) / C);
        this->push("c1c2_dyn_minus" + suffix, minus);
        this->push("c1c2_dyn" + suffix, minus + post * gn_sum_ / w);
      }
    }
  }

 private:
  using DynScan = obs::InverseSpeedScan<3>;
  enum Dyn : std::size_t { kWPhys, kW, kC1c2W };  // the scan's sums: 1/|v12.n|, w, c1.c2 w

  // Counting sort of the particles into cells^D cells (positions wrapped into [0, L)).
  void sort_into_cells(const StateView<D>& s, const Vec<D>& V, int cells) {
    const std::size_t n = s.positions.size();
    int total = 1;
    for (int k = 0; k < D; ++k) total *= cells;
    const double L = s.box_length, scale = cells / L;
    cell_of_.resize(n);
    start_.assign(static_cast<std::size_t>(total) + 1, 0);
    for (std::size_t i = 0; i < n; ++i) {
      int idx = 0;
      for (int k = D - 1; k >= 0; --k) {
        const double x = s.positions[i][k] - L * std::floor(s.positions[i][k] / L);
        idx = idx * cells + std::clamp(static_cast<int>(x * scale), 0, cells - 1);
      }
      cell_of_[i] = idx;
      ++start_[static_cast<std::size_t>(idx) + 1];
    }
    for (int c = 0; c < total; ++c) start_[static_cast<std::size_t>(c) + 1] += start_[static_cast<std::size_t>(c)];
    pos_.resize(n);
    vel_.resize(n);
    fill_ = start_;
    for (std::size_t i = 0; i < n; ++i) {
      const auto at = static_cast<std::size_t>(fill_[static_cast<std::size_t>(cell_of_[i])]++);
      Vec<D> x = s.positions[i];
      for (int k = 0; k < D; ++k) x[k] -= L * std::floor(x[k] / L);
      pos_[at] = x;
      vel_[at] = s.velocities[i] - V;
    }
  }

  // Visits every pair once whose cells are neighbours (cells >= 3 per side, each at least r_max
  // wide, so every pair closer than r_max is among them): the cell itself (pairs j > i) and the
  // half of the 3^d - 1 neighbour offsets whose last non-zero component is positive. A neighbour
  // across the box edge is seen through the periodic image shifted by one box length, so the
  // pair loop needs no minimum-image test.
  template <class Visit>
  void for_each_close_pair(int cells, double L, Visit&& visit) {
    if (cells != table_cells_ || L != table_box_) build_neighbour_table(cells, L);
    const int total = static_cast<int>(start_.size()) - 1;
    const std::size_t per_cell = neighbours_.size() / static_cast<std::size_t>(total);
    for (int c = 0; c < total; ++c) {
      const int b0 = start_[static_cast<std::size_t>(c)], b1 = start_[static_cast<std::size_t>(c) + 1];
      if (b0 == b1) continue;
      for (int i = b0; i < b1; ++i)
        for (int j = i + 1; j < b1; ++j) visit(Vec<D>(pos_[i] - pos_[j]), vel_[i], vel_[j]);
      for (std::size_t o = 0; o < per_cell; ++o) {
        const Neighbour& nb = neighbours_[static_cast<std::size_t>(c) * per_cell + o];
        const int e0 = start_[static_cast<std::size_t>(nb.cell)], e1 = start_[static_cast<std::size_t>(nb.cell) + 1];
        for (int i = b0; i < b1; ++i) {
          const Vec<D> ri = pos_[i] - nb.shift;
          for (int j = e0; j < e1; ++j) visit(Vec<D>(ri - pos_[j]), vel_[i], vel_[j]);
        }
      }
    }
  }

  // For every cell, its (3^d - 1)/2 half-shell neighbours and the image shift of each.
  void build_neighbour_table(int cells, double L) {
    int total = 1, offsets = 1;
    for (int k = 0; k < D; ++k) {
      total *= cells;
      offsets *= 3;
    }
    neighbours_.clear();
    std::array<int, D> cell{}, off{};
    for (int c = 0; c < total; ++c) {
      int rest = c;
      for (int k = 0; k < D; ++k) {
        cell[k] = rest % cells;
        rest /= cells;
      }
      for (int o = 0; o < offsets; ++o) {
        int r = o, last_nonzero = 0;
        for (int k = 0; k < D; ++k) {
          off[k] = r % 3 - 1;
          r /= 3;
          if (off[k] != 0) last_nonzero = off[k];
        }
        if (last_nonzero <= 0) continue;  // the cell itself, or the mirror offset's turn
        Neighbour nb{0, Vec<D>::Zero()};  // r_j + shift is the image of r_j next to cell c
        for (int k = D - 1; k >= 0; --k) {
          const int x = cell[k] + off[k];
          if (x < 0) nb.shift[k] = -L;
          if (x >= cells) nb.shift[k] = L;
          nb.cell = nb.cell * cells + (x + cells) % cells;
        }
        neighbours_.push_back(nb);
      }
    }
    table_cells_ = cells;
    table_box_ = L;
  }

  void push_static(double L) {
    const double n = ctx_.model.N;
    const double volume = std::pow(L, D);
    const double pairs = 0.5 * n * (n - 1.0) * static_cast<double>(samples_);
    // Ideal-gas pairs in the shell delta in [a, b): pairs V_shell / L^d.
    auto ideal = [&](double a, double b) { return pairs * obs::shell_volume(a, b, D) / volume; };
    std::vector<double> g(kBins), gm(kBins), gp(kBins), cc(kBins);
    for (int k = 0; k < kBins; ++k) {
      const double id = ideal(kDr * k, kDr * (k + 1));
      const auto u = static_cast<std::size_t>(k);
      g[u] = static_cast<double>(all_[u]) / id;
      gm[u] = 2.0 * static_cast<double>(minus_[u]) / id;
      gp[u] = 2.0 * static_cast<double>(plus_[u]) / id;
      cc[u] = all_[u] > 0 ? c1c2_[u] / static_cast<double>(all_[u]) : std::numeric_limits<double>::quiet_NaN();
    }
    append("g_r", g);
    append("g_r_minus", gm);
    append("g_r_plus", gp);
    append("c1c2_r", cc);

    std::vector<double> fg(kFineBins), fgm(kFineBins), fgp(kFineBins), fh(kFineBins);
    for (int k = 0; k < kFineBins; ++k) {
      const double id = ideal(kFineDr * k, kFineDr * (k + 1));
      const auto u = static_cast<std::size_t>(k);
      fg[u] = static_cast<double>(near_.fine_all[u]) / id;
      fgm[u] = 2.0 * static_cast<double>(near_.fine_minus[u]) / id;
      fgp[u] = 2.0 * static_cast<double>(near_.fine_all[u] - near_.fine_minus[u]) / id;
      fh[u] = near_.fine_c1c2[u] / id;  // g(r) <c1.c2>(r)
    }
    append("g_contact_fine", fg);
    append("g_contact_fine_minus", fgm);
    append("g_contact_fine_plus", fgp);

    std::vector<double> lg(kLogRow), lgm(kLogRow), lgp(kLogRow);
    for (int k = 0; k < kLogRow; ++k) {
      const auto [a, b] = obs::contact_log_row_edges(k);
      const double id = ideal(a, b);
      const auto u = static_cast<std::size_t>(k);
      lg[u] = static_cast<double>(near_.log_all[u]) / id;
      lgm[u] = 2.0 * static_cast<double>(near_.log_minus[u]) / id;
      lgp[u] = 2.0 * static_cast<double>(near_.log_all[u] - near_.log_minus[u]) / id;
    }
    append("g_contact_log", lg);
    append("g_contact_log_minus", lgm);
    append("g_contact_log_plus", lgp);
    add_log_counts("contact_pairs_log", near_.log_all);
    add_log_counts("contact_pairs_log_minus", near_.log_minus);
    this->push("static_samples", static_cast<double>(samples_));

    const double Y = contact(fit_, fg);
    this->push("Y", Y);
    this->push("Y_fit_systematic", contact(fit_narrow_, fg) - Y);
    this->push("Y_minus", contact(fit_, fgm));
    this->push("Y_plus", contact(fit_, fgp));
    this->push("c1c2_contact", contact(fit_, fh) / Y);

    // n(delta) at delta = 10^-M: the rows up to that decade's upper edge.
    std::uint64_t within = near_.log_all[0];
    int row = 1;
    for (int M = 6; M >= 1; --M) {
      for (; row <= (7 - M) * obs::kContactLogPerDecade; ++row) within += near_.log_all[static_cast<std::size_t>(row)];
      this->push("n_contact_1em" + std::to_string(M), 2.0 * static_cast<double>(within) / (n * static_cast<double>(samples_)));
    }
  }
  void append(const std::string& name, const std::vector<double>& row) {
    auto& a = this->results_.arrays[name];
    a.insert(a.end(), row.begin(), row.end());
  }
  // The log rows 1..30 are the histogram's bins, row 0 its underflow.
  void add_log_counts(const std::string& name, const std::array<std::uint64_t, kLogRow>& rows) {
    Histogram& h = this->results_.histograms[name];
    h.underflow += rows[0];
    for (int k = 1; k < kLogRow; ++k) h.counts[static_cast<std::size_t>(k - 1)] += rows[static_cast<std::size_t>(k)];
  }
  template <std::size_t M>
  static double contact(const std::array<double, M>& weights, const std::vector<double>& y) {
    double v = 0.0;
    for (std::size_t k = 0; k < M; ++k) v += weights[k] * y[k];
    return v;
  }

  // Per-batch counts of the pairs with delta = r - 1 < kContactMax (fine and log grids).
  struct NearContact {
    std::array<std::uint64_t, kFineBins> fine_all{}, fine_minus{};
    std::array<double, kFineBins> fine_c1c2{};
    std::array<std::uint64_t, kLogRow> log_all{}, log_minus{};
    void add(double delta, bool approaching, double c1c2) {
      const auto f = static_cast<std::size_t>(std::clamp(static_cast<int>(delta / kFineDr), 0, kFineBins - 1));
      const auto l = static_cast<std::size_t>(obs::contact_log_row(delta));
      ++fine_all[f];
      ++log_all[l];
      if (approaching) {
        ++fine_minus[f];
        ++log_minus[l];
      }
      fine_c1c2[f] += c1c2;
    }
  };

  ObserverContext ctx_;
  obs::KineticTracker<D> tracker_;
  DynScan dyn_scan_;
  std::array<double, kFitBins> fit_{};
  std::array<double, kNarrowFitBins> fit_narrow_{};
  std::array<std::uint64_t, kBins> all_{}, minus_{}, plus_{};
  std::array<double, kBins> c1c2_{};
  NearContact near_;
  std::uint64_t samples_ = 0;
  double gn_sum_ = 0.0;  // sum of the reduced g_n
  std::uint64_t collisions_ = 0;
  // Cell sort of the static sample and the neighbour table, reused between samples.
  struct Neighbour {
    int cell;
    Vec<D> shift;
  };
  std::vector<Neighbour> neighbours_;
  int table_cells_ = 0;
  double table_box_ = 0.0;
  std::vector<int> cell_of_, start_, fill_;
  std::vector<Vec<D>> pos_, vel_;  // positions in [0, L) and CM-frame velocities, in cell order
};

}  // namespace kickgas
