#pragma once
// "moments": the reduced moments B_nm and b_nm of the precollision pair distribution at contact,
// n, m = 0..4 (eqs. Mnm, a4, a6, a25; docs/observables.md).
//
// Per batch with C collisions in dt, omega = 2 C / (N dt), and v12 = |v_i - v_j|,
// |cos theta| = |v12.n| / v12 of each collision (physical units, so no temperature is needed):
//   B_n_m = (omega / omega_E) <v12^{n-1} |cos|^{m-1}>_coll / (v_E^{n-1} <g^{n-1} |cos|^{m-1}>^E_coll)
//   b_n_m = (T_E / T)^{n/2} B_n_m,   T the batch's time-averaged temperature
// with <...>^E from theory::coll_avg_E_gn_cosm and omega_E, v_E = sqrt(2 T_E) at T_E = 1.
// Exact identities: B_1_1 = omega / omega_E, B_3_3 = Gamma / Gamma_E(T_E) (= (1 - 1/N) times
// thermo's energy_balance with the mean kick removed), B_2_2 = p_ex / p_ex,E(T_E), and
// chi_minus = chi_E B_0_0.
//
// Heavy tails: every m = 0 moment averages g^n / |g.n| (g^{n-1}/|cos theta| = g^n/|g_n|), whose
// variance is infinite (log-divergent) even under molecular chaos, so batch error bars of the raw
// mean mean little. B_n_0 uses the regularised 1/|g_n| (obs::regularised_inverse, cutoff
// 0.1 v_E); the raw estimate is B_n_0_raw. frac_gn_below_cut is the fraction of collisions below
// the cutoff.
#include <array>
#include <cmath>
#include <memory>
#include <string>

#include "kickgas/observables/common.hpp"
#include "kickgas/observables/series_observer.hpp"
#include "kickgas/theory.hpp"

namespace kickgas {

template <int D>
class MomentsObserver : public SeriesObserver<D, MomentsObserver<D>> {
 public:
  static constexpr int kOrders = 5;  // n, m = 0 .. 4

  explicit MomentsObserver(const ObserverContext& ctx)
      : ctx_(ctx), tracker_(ctx.model.N), cut_(obs::kNormalSpeedCutoff * obs::reference_thermal_speed()) {
    const double vE = obs::reference_thermal_speed();
    for (int n = 0; n < kOrders; ++n)
      for (int m = 0; m < kOrders; ++m) {
        const std::string nm = std::to_string(n) + "_" + std::to_string(m);
        B_name_[n][m] = "B_" + nm;
        b_name_[n][m] = "b_" + nm;
        enskog_[n][m] = std::pow(vE, n - 1) * theory::coll_avg_E_gn_cosm(n - 1, m - 1, D);
      }
    for (int n = 0; n < kOrders; ++n) {
      raw_name_[n] = B_name_[n][0] + "_raw";
      this->results_.notes[B_name_[n][0]] =
          "heavy tail: the average of v12^" + std::to_string(n) +
          "/|v12.n| has infinite variance even under molecular chaos; main value replaces 1/|v12.n| "
          "below 0.1 v_E by 2/(0.1 v_E) (flux-weighted density linear near 0), raw mean in " +
          raw_name_[n] + " (docs/observables.md, Heavy tails)";
      this->results_.notes[raw_name_[n]] = "raw mean of a heavy-tailed average: error bar unreliable";
    }
  }
  std::string name() const override { return "moments"; }
  std::unique_ptr<Observer<D>> clone_empty() const override { return std::make_unique<MomentsObserver<D>>(ctx_); }

  void begin_batch(const StateView<D>& s) override {
    tracker_.begin(s);
    for (auto& row : sums_) row.fill(0.0);
    regularised_.fill(0.0);
    collisions_ = below_cut_ = 0;
  }
  void on_collision(const CollisionRecord<D>& c) override {
    const Vec<D> v12 = c.vi_before - c.vj_before;
    const double g2 = v12.squaredNorm(), g = std::sqrt(g2);
    const double gn = std::abs(v12.dot(c.normal));
    const double cs = gn / g;
    const std::array<double, kOrders> gp{1.0 / g, 1.0, g, g2, g2 * g};          // v12^{n-1}
    const std::array<double, kOrders> cp{1.0 / cs, 1.0, cs, cs * cs, cs * cs * cs};  // |cos|^{m-1}
    for (int n = 0; n < kOrders; ++n)
      for (int m = 0; m < kOrders; ++m) sums_[n][m] += gp[n] * cp[m];
    const double w = obs::regularised_inverse(gn, cut_);
    const std::array<double, kOrders> gq{1.0, g, g2, g2 * g, g2 * g2};  // v12^n
    for (int n = 0; n < kOrders; ++n) regularised_[n] += gq[n] * w;
    ++collisions_;
    if (gn < cut_) ++below_cut_;
    tracker_.collision(c);
  }
  void on_kick(const KickRecord<D>& k) override { tracker_.kick(k); }
  void end_batch(const StateView<D>& s, const BatchInfo& b) override {
    tracker_.finish(s.time);
    if (collisions_ == 0 || b.duration <= 0.0) return;
    const double C = static_cast<double>(collisions_);
    const double omega_ratio = obs::collision_frequency(C, ctx_.model.N, b.duration) / ctx_.units.omega_E;
    const double t_ratio = obs::kReferenceTemperature / tracker_.mean_temperature();  // T_E / T
    for (int n = 0; n < kOrders; ++n)
      for (int m = 0; m < kOrders; ++m) {
        const double avg = (m == 0 ? regularised_[n] : sums_[n][m]) / C;
        const double B = omega_ratio * avg / enskog_[n][m];
        this->push(B_name_[n][m], B);
        this->push(b_name_[n][m], std::pow(t_ratio, 0.5 * n) * B);
      }
    for (int n = 0; n < kOrders; ++n) this->push(raw_name_[n], omega_ratio * sums_[n][0] / C / enskog_[n][0]);
    this->push("frac_gn_below_cut", static_cast<double>(below_cut_) / C);
  }

 private:
  ObserverContext ctx_;
  obs::KineticTracker<D> tracker_;
  double cut_;
  std::array<std::array<std::string, kOrders>, kOrders> B_name_, b_name_;
  std::array<std::string, kOrders> raw_name_;
  std::array<std::array<double, kOrders>, kOrders> enskog_{};
  std::array<std::array<double, kOrders>, kOrders> sums_{};  // sum v12^{n-1} |cos|^{m-1}
  std::array<double, kOrders> regularised_{};                // sum v12^n w(|v12.n|)
  std::uint64_t collisions_ = 0, below_cut_ = 0;
};

}  // namespace kickgas
