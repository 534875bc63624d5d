#pragma once
// "velocity": the single-particle velocity distribution, from the static samples.
//
//   f_c  histogram of |c| on [0, 8), 200 bins, c = (v - V) / v0 with V the centre-of-mass velocity
//        and v0 = sqrt(2 T_s), T_s = sum |v - V|^2 / (d N) of that sample (so <c^2> = d/2 in every
//        sample). f(c) = counts / (total Omega_d c^{d-1} dc) (docs/observables.md).
//   a3   sixth-order Sonine coefficient, a3 = <S3(c^2)> / N3 = 1 + 3 a2 - 8 <c^6> / (d (d+2) (d+4)),
//        from the batch's pooled moments exactly as thermo's a2 (eq. cumul, one order higher).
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
    v2_ = v4_ = v6_ = 0.0;
    values_ = 0;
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
    for (const auto& v : s.velocities) {
      const double u2 = (v - mean).squaredNorm();
      v2_ += u2;
      v4_ += u2 * u2;
      v6_ += u2 * u2 * u2;
      hist.add(std::sqrt(u2 * to_c2));
    }
    values_ += n;
  }
  void end_batch(const StateView<D>&, const BatchInfo&) override {
    if (values_ == 0) return;
    const double m = static_cast<double>(values_);
    const double v2 = v2_ / m, v4 = v4_ / m, v6 = v6_ / m;
    const double a2 = v4 / (D * (D + 2.0) * (v2 / D) * (v2 / D)) - 1.0;
    this->push("a3", 1.0 + 3.0 * a2 - D * D * v6 / ((D + 2.0) * (D + 4.0) * v2 * v2 * v2));
  }

 private:
  double v2_ = 0.0, v4_ = 0.0, v6_ = 0.0;
  std::size_t values_ = 0;
};

}  // namespace kickgas
