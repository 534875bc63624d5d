#pragma once
// "velocity": the single-particle velocity distribution, from the static samples.
//
//   f_c  histogram of |c| on [0, 8), 200 bins, c = (v - V) / v0 with V the centre-of-mass velocity
//        and v0 = sqrt(2 T_s), T_s = sum |v - V|^2 / (d N) of that sample (so <c^2> = d/2 in every
//        sample). f(c) = counts / (total Omega_d c^{d-1} dc) (docs/observables.md).
//   a3   sixth-order Sonine coefficient, a3 = <S3(c^2)> / N3 = 1 + 3 a2 - 8 <c^6> / (d (d+2) (d+4)),
//        per static sample (c reduced by that sample's T_s, a2 that sample's, as thermo's), and
//        averaged over the batch's samples (eq. cumul, one order higher).
// thermo already reports a2 and T; this observer does not repeat them.
#include <cmath>
#include <memory>

#include "kickgas/observables/common.hpp"
#include "kickgas/observables/series_observer.hpp"

namespace kickgas {

template <int D>
class VelocityObserver : public SeriesObserver<D, VelocityObserver<D>> {
 public:
  static constexpr double kSpeedMax = 8.0;
  static constexpr int kSpeedBins = 200;

  VelocityObserver() {
    this->results_.histograms["f_c"] = Histogram(0.0, kSpeedMax, kSpeedBins);
    this->results_.notes["f_c"] =
        "histogram of the reduced speed |c| over all particles of every static sample; "
        "f(c) = counts / (total * Omega_d * c^(d-1) * dc)";
  }
  std::string name() const override { return "velocity"; }
  std::unique_ptr<Observer<D>> clone_empty() const override { return std::make_unique<VelocityObserver<D>>(); }

  void begin_batch(const StateView<D>&) override {
    a3_sum_ = 0.0;
    samples_ = 0;
  }
  void on_sample(const StateView<D>& s) override {
    const auto n = s.velocities.size();
    if (n == 0) return;
    Vec<D> mean = Vec<D>::Zero();
    for (const auto& v : s.velocities) mean += v;
    mean /= static_cast<double>(n);
    double sum2 = 0.0;
    for (const auto& v : s.velocities) sum2 += (v - mean).squaredNorm();
    if (sum2 <= 0.0) return;
    // c^2 = u^2 / (2 T_s), T_s = sum2 / (d N).
    const double to_c2 = D * static_cast<double>(n) / (2.0 * sum2);
    Histogram& hist = this->results_.histograms["f_c"];
    double v4 = 0.0, v6 = 0.0;
    for (const auto& v : s.velocities) {
      const double u2 = (v - mean).squaredNorm();
      v4 += u2 * u2;
      v6 += u2 * u2 * u2;
      hist.add(std::sqrt(u2 * to_c2));
    }
    const double m = static_cast<double>(n), m2 = sum2 / m, m4 = v4 / m, m6 = v6 / m;
    const double a2 = m4 / (D * (D + 2.0) * (m2 / D) * (m2 / D)) - 1.0;
    a3_sum_ += 1.0 + 3.0 * a2 - D * D * m6 / ((D + 2.0) * (D + 4.0) * m2 * m2 * m2);
    ++samples_;
  }
  void end_batch(const StateView<D>&, const BatchInfo&) override {
    if (samples_ > 0) this->push("a3", a3_sum_ / static_cast<double>(samples_));
  }

 private:
  double a3_sum_ = 0.0;      // sum over samples of that sample's a3
  std::size_t samples_ = 0;  // static samples in the batch
};

}  // namespace kickgas
