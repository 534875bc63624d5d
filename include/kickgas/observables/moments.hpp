#pragma once
// "moments": the reduced moments B_nm and b_nm of the precollision pair distribution at contact,
// n, m = 0..4 (eqs. Mnm, a4, a6, a25; docs/observables.md), and the collisional density of
// |v12.n| near 0 that decides whether the m = 0 moments exist.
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
// Heavy tails: every m = 0 moment averages v12^n / |v12.n|, which exists only if the density of
// x = |v12.n| / v_E vanishes at x = 0, and has an infinite variance even under molecular chaos.
// B_n_0 is the plain mean; B_n_0_cut0p1 ... B_n_0_cut0p003 replace 1/|v12.n| below x_c v_E by
// 2/(x_c v_E) (obs::InverseSpeedScan), frac_gn_below_0p1 ... the fractions below each x_c, and
// the histogram P_log10_gn of log10(x) gives the density near 0 from which the verdicts
// (diagnose_heavy_tails) tell converged from divergent. The n = 0, m >= 1 moments average
// |cos|^{m-1} / v12 and need the density of v12 near 0 in the same way: P_log10_g (under
// molecular chaos it vanishes as v12^d, but clusters of nearly equal velocities fill it).
#include <array>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include "kickgas/observables/common.hpp"
#include "kickgas/observables/series_observer.hpp"
#include "kickgas/theory.hpp"

namespace kickgas {

template <int D>
class MomentsObserver : public SeriesObserver<D, MomentsObserver<D>> {
 public:
  static constexpr int kOrders = 5;  // n, m = 0 .. 4
  // P_log10_gn: log10(|v12.n| / v_E) on [-7, 1), 20 bins per decade.
  static constexpr double kLogLo = -7.0, kLogHi = 1.0;
  static constexpr int kLogBins = 160;  // (P_log10_g: the same bins, of log10(v12 / v_E))

  explicit MomentsObserver(const ObserverContext& ctx)
      : ctx_(ctx), tracker_(ctx.model.N), vE_(obs::reference_thermal_speed()), scan_(vE_),
        log_gn_(kLogLo, kLogHi, kLogBins), log_g_(kLogLo, kLogHi, kLogBins) {
    for (int n = 0; n < kOrders; ++n)
      for (int m = 0; m < kOrders; ++m) {
        const std::string nm = std::to_string(n) + "_" + std::to_string(m);
        B_name_[n][m] = "B_" + nm;
        b_name_[n][m] = "b_" + nm;
        enskog_[n][m] = std::pow(vE_, n - 1) * theory::coll_avg_E_gn_cosm(n - 1, m - 1, D);
      }
    for (int n = 0; n < kOrders; ++n) {
      for (int j = 0; j < obs::kCutoffs; ++j) cut_name_[n][j] = B_name_[n][0] + obs::cutoff_suffix(j);
      const std::string note =
          "heavy tail: plain mean of v12^" + std::to_string(n) +
          "/|v12.n|, which diverges unless the density of |v12.n| vanishes at 0; see its verdict and the "
          "cutoff scan " + B_name_[n][0] + "_cut0p1 ... _cut0p003 (docs/observables.md, Heavy tails)";
      this->results_.notes[B_name_[n][0]] = note;
      this->results_.notes[b_name_[n][0]] = note;
    }
    for (int j = 0; j < obs::kCutoffs; ++j)
      frac_name_[j] = std::string("frac_gn_below_") + obs::kCutoffLabels[static_cast<std::size_t>(j)];
    this->results_.notes["P_log10_gn"] =
        "counts of log10(|v12.n| / v_E) per collision, 20 bins per decade on [-7, 1); |v12.n| = 0 in the underflow";
    this->results_.notes["P_log10_g"] =
        "counts of log10(v12 / v_E) per collision, 20 bins per decade on [-7, 1); v12 = 0 in the underflow";
  }
  std::string name() const override { return "moments"; }
  std::unique_ptr<Observer<D>> clone_empty() const override { return std::make_unique<MomentsObserver<D>>(ctx_); }

  void begin_batch(const StateView<D>& s) override {
    tracker_.begin(s);
    for (auto& row : sums_) row.fill(0.0);
    scan_.clear();
    collisions_ = 0;
  }
  void on_collision(const CollisionRecord<D>& c) override {
    const Vec<D> v12 = c.vi_before - c.vj_before;
    const double g2 = v12.squaredNorm(), g = std::sqrt(g2);
    const double gn = std::abs(v12.dot(c.normal));
    const double cs = gn / g;
    const std::array<double, kOrders> gp{1.0 / g, 1.0, g, g2, g2 * g};  // v12^{n-1}
    const std::array<double, kOrders> cp{0.0, 1.0, cs, cs * cs, cs * cs * cs};  // |cos|^{m-1}, m >= 1
    for (int n = 0; n < kOrders; ++n)
      for (int m = 1; m < kOrders; ++m) sums_[n][m] += gp[n] * cp[m];
    scan_.add(gn, {1.0, g, g2, g2 * g, g2 * g2});  // v12^n / |v12.n|: the m = 0 moments
    log_gn_.add(std::log10(gn / vE_));
    log_g_.add(std::log10(g / vE_));
    ++collisions_;
    tracker_.collision(c);
  }
  void on_kick(const KickRecord<D>& k) override { tracker_.kick(k); }
  void end_batch(const StateView<D>& s, const BatchInfo& b) override {
    tracker_.finish(s.time);
    if (collisions_ == 0 || b.duration <= 0.0) return;
    const double C = static_cast<double>(collisions_);
    const double omega_ratio = obs::collision_frequency(C, ctx_.model.N, b.duration) / ctx_.units.omega_E;
    const double t_ratio = obs::kReferenceTemperature / tracker_.mean_temperature();  // T_E / T
    for (int n = 0; n < kOrders; ++n) {
      const auto u = static_cast<std::size_t>(n);
      for (int m = 0; m < kOrders; ++m) {
        const double sum = m == 0 ? scan_.sum(Scan::kPlain, u) : sums_[n][m];
        const double B = omega_ratio * sum / C / enskog_[n][m];
        this->push(B_name_[n][m], B);
        this->push(b_name_[n][m], std::pow(t_ratio, 0.5 * n) * B);
      }
      for (int j = 0; j < obs::kCutoffs; ++j)
        this->push(cut_name_[n][j], omega_ratio * scan_.sum(j, u) / C / enskog_[n][0]);
    }
    for (int j = 0; j < obs::kCutoffs; ++j) this->push(frac_name_[j], static_cast<double>(scan_.below(j)) / C);
  }
  void report(Report& out) const override {
    Report r = this->results_;
    r.histograms["P_log10_gn"] = log_gn_;
    r.histograms["P_log10_g"] = log_g_;
    out.merge(r);
  }
  void merge(const Observer<D>& other) override {
    Base::merge(other);
    const auto& o = static_cast<const MomentsObserver<D>&>(other);  // kind checked by the base
    log_gn_.merge(o.log_gn_);
    log_g_.merge(o.log_g_);
  }
  // The histograms accumulate over batches, so a checkpoint carries them.
  void save_state(ByteWriter& out) const override {
    Base::save_state(out);
    for (const Histogram* h : {&log_gn_, &log_g_}) {
      out.put_vector(h->counts);
      out.put(h->underflow);
      out.put(h->overflow);
    }
  }
  void load_state(ByteReader& in) override {
    Base::load_state(in);
    for (Histogram* h : {&log_gn_, &log_g_}) {
      auto counts = in.get_vector<std::uint64_t>();
      if (counts.size() != h->counts.size()) throw std::runtime_error("moments: checkpoint histogram size");
      h->counts = std::move(counts);
      h->underflow = in.get<std::uint64_t>();
      h->overflow = in.get<std::uint64_t>();
    }
  }

 private:
  using Base = SeriesObserver<D, MomentsObserver<D>>;
  using Scan = obs::InverseSpeedScan<kOrders>;

  ObserverContext ctx_;
  obs::KineticTracker<D> tracker_;
  double vE_;
  Scan scan_;                // sum v12^n / |v12.n| and its regularised variants (m = 0)
  Histogram log_gn_;         // P_log10_gn, over all batches
  Histogram log_g_;          // P_log10_g, over all batches
  std::array<std::array<std::string, kOrders>, kOrders> B_name_, b_name_;
  std::array<std::array<std::string, obs::kCutoffs>, kOrders> cut_name_;
  std::array<std::string, obs::kCutoffs> frac_name_;
  std::array<std::array<double, kOrders>, kOrders> enskog_{};
  std::array<std::array<double, kOrders>, kOrders> sums_{};  // sum v12^{n-1} |cos|^{m-1}, m >= 1
  std::uint64_t collisions_ = 0;
};

}  // namespace kickgas
