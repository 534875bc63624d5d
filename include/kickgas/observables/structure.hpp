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
// as per-batch rows in Report.arrays (g_r, g_r_minus, g_r_plus, c1c2_r; 150 values per batch), and
// the contact values Y, Y_minus, Y_plus, c1c2_contact (series): a least-squares quadratic in r
// through the first 10 bins (r < 1.2), evaluated at r = 1; c1c2_contact = fit(g c1c2)/fit(g).
// Their error bars are the spread of the per-batch extrapolations. Pairs are counted through their
// nearest image only, so in a box with L < 2 r_max the profile beyond r = L/2 is incomplete.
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
#include <limits>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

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

}  // namespace obs

template <int D>
class StructureObserver : public SeriesObserver<D, StructureObserver<D>> {
 public:
  static constexpr double kRMin = 1.0, kRMax = 4.0, kDr = 0.02;
  static constexpr int kBins = 150;      // (kRMax - kRMin) / kDr
  static constexpr int kFitBins = 10;    // contact fit over r in [1, 1.2)
  static constexpr int kFitDegree = 2;

  explicit StructureObserver(const ObserverContext& ctx)
      : ctx_(ctx), tracker_(ctx.model.N), dyn_scan_(obs::reference_thermal_speed()) {
    std::vector<double> x(kFitBins);
    for (int k = 0; k < kFitBins; ++k) x[static_cast<std::size_t>(k)] = kDr * (k + 0.5);  // r_k - 1
    const auto w = obs::intercept_weights(x, kFitDegree);
    std::copy(w.begin(), w.end(), fit_.begin());
    const std::string rows = "per-batch rows of 150 bins, r_k = 1 + 0.02 (k + 1/2), k = 0..149";
    auto& notes = this->results_.notes;
    notes["g_r"] = "g(r): " + rows;
    notes["g_r_minus"] = "g(r) of approaching pairs, normalised so that g = (g_minus + g_plus)/2: " + rows;
    notes["g_r_plus"] = "g(r) of receding pairs: " + rows;
    notes["c1c2_r"] = "<c1.c2>(r) (eq. a21; NaN for an empty bin): " + rows;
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
      ++all_[b];
      if ((ui - uj).dot(dr) < 0.0) ++minus_[b]; else ++plus_[b];
      c1c2_[b] += ui.dot(uj) * inv_v0_sq;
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
    const double shell = theory::omega_d(D) / D;  // V(r) = shell r^d
    const double pairs = 0.5 * n * (n - 1.0) * static_cast<double>(samples_);
    std::vector<double> g(kBins), gm(kBins), gp(kBins), cc(kBins), h(kBins);
    for (int k = 0; k < kBins; ++k) {
      const double r0 = kRMin + kDr * k, r1 = r0 + kDr;
      const double ideal = pairs * shell * (std::pow(r1, D) - std::pow(r0, D)) / volume;
      const auto u = static_cast<std::size_t>(k);
      g[u] = static_cast<double>(all_[u]) / ideal;
      gm[u] = 2.0 * static_cast<double>(minus_[u]) / ideal;
      gp[u] = 2.0 * static_cast<double>(plus_[u]) / ideal;
      cc[u] = all_[u] > 0 ? c1c2_[u] / static_cast<double>(all_[u]) : std::numeric_limits<double>::quiet_NaN();
      h[u] = c1c2_[u] / ideal;  // g(r) <c1.c2>(r)
    }
    auto& arrays = this->results_.arrays;
    arrays["g_r"].insert(arrays["g_r"].end(), g.begin(), g.end());
    arrays["g_r_minus"].insert(arrays["g_r_minus"].end(), gm.begin(), gm.end());
    arrays["g_r_plus"].insert(arrays["g_r_plus"].end(), gp.begin(), gp.end());
    arrays["c1c2_r"].insert(arrays["c1c2_r"].end(), cc.begin(), cc.end());
    const double Y = contact(g);
    this->push("Y", Y);
    this->push("Y_minus", contact(gm));
    this->push("Y_plus", contact(gp));
    this->push("c1c2_contact", contact(h) / Y);
  }
  double contact(const std::vector<double>& y) const {
    double v = 0.0;
    for (int k = 0; k < kFitBins; ++k) v += fit_[static_cast<std::size_t>(k)] * y[static_cast<std::size_t>(k)];
    return v;
  }

  ObserverContext ctx_;
  obs::KineticTracker<D> tracker_;
  DynScan dyn_scan_;
  std::array<double, kFitBins> fit_{};
  std::array<std::uint64_t, kBins> all_{}, minus_{}, plus_{};
  std::array<double, kBins> c1c2_{};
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
