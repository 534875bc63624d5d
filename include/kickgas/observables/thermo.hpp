#pragma once
// "thermo": temperature, collision frequency, collisional-virial pressure, energy balance,
// the fourth cumulant a2 and the cost figures. Always on: the summary needs these.
//
// Per batch of duration dt with C collisions (docs/observables.md gives each formula):
//   T      = time average of 2 K_cm / (d (N - 1)), exact between events (K_cm: kinetic energy
//            in the centre-of-mass frame)
//   omega  = 2 C / (N dt)                         (eq. omegadef, per-particle rate)
//   Z      = 1 + sum(|r_ij| J) / (d N T dt)       (eq. press, collisional virial)
//   energy_balance = sum(collisional loss) / (P_inj dt)  (eq. gammadef, B33)
//   a2     = mean over the batch's static samples of <u^4>_s / (d (d + 2) (<u^2>_s / d)^2) - 1,
//            u = v - V (eq. cumul): each sample normalised by its own T_s, as velocity's f(c) and
//            a3, so that temperature fluctuations between samples do not enter. For Gaussian
//            velocities of zero total momentum its expectation is -2 / ((N - 1) d + 2).
#include <cmath>
#include <memory>

#include "kickgas/observables/series_observer.hpp"

namespace kickgas {

struct ThermoReference {
  int N = 0;
  double omega_E = 0.0;         // omega_E(T_E = 1)
  double injected_power = 0.0;  // expected, whole system (0 when not driven)
  bool driven = false;
};

template <int D>
class ThermoObserver : public SeriesObserver<D, ThermoObserver<D>> {
 public:
  explicit ThermoObserver(const ThermoReference& ref) : ref_(ref) {}
  std::string name() const override { return "thermo"; }
  std::unique_ptr<Observer<D>> clone_empty() const override {
    return std::make_unique<ThermoObserver<D>>(ref_);
  }

  void begin_batch(const StateView<D>& s) override {
    kinetic_ = 0.0;
    momentum_.setZero();
    for (const auto& v : s.velocities) {
      kinetic_ += 0.5 * v.squaredNorm();
      momentum_ += v;
    }
    last_time_ = s.time;
    kinetic_time_integral_ = virial_ = dissipated_ = 0.0;
    a2_sum_ = 0.0;
    samples_ = 0;
  }
  void on_collision(const CollisionRecord<D>& c) override {
    integrate_to(c.time);
    const double loss = c.energy_loss();
    kinetic_ -= loss;
    dissipated_ += loss;
    virial_ += c.distance * c.impulse;
  }
  void on_kick(const KickRecord<D>& k) override {
    integrate_to(k.time);
    kinetic_ += k.energy_change;
    momentum_ += k.momentum_change;
  }
  void on_sample(const StateView<D>& s) override {
    const auto n = s.velocities.size();
    if (n == 0) return;
    Vec<D> mean = Vec<D>::Zero();
    for (const auto& v : s.velocities) mean += v;
    mean /= static_cast<double>(n);
    double v2 = 0.0, v4 = 0.0;
    for (const auto& v : s.velocities) {
      const double u2 = (v - mean).squaredNorm();
      v2 += u2;
      v4 += u2 * u2;
    }
    if (v2 <= 0.0) return;
    a2_sum_ += static_cast<double>(n) * v4 * D / ((D + 2.0) * v2 * v2) - 1.0;
    ++samples_;
  }
  void end_batch(const StateView<D>& s, const BatchInfo& b) override {
    integrate_to(s.time);
    const double n = ref_.N;
    const double T = 2.0 * kinetic_time_integral_ / (D * (n - 1.0) * b.duration);
    const double omega = 2.0 * static_cast<double>(b.collisions) / (n * b.duration);
    this->push("T", T);
    this->push("omega", omega);
    if (ref_.driven) {
      this->push("T_over_TE", T);
      this->push("omega_over_omegaE", omega / ref_.omega_E);
      this->push("energy_balance", dissipated_ / (ref_.injected_power * b.duration));
    }
    this->push("omega_over_omegaE_T", omega / (ref_.omega_E * std::sqrt(T)));
    this->push("Z", 1.0 + virial_ / (D * n * T * b.duration));
    if (samples_ > 0) this->push("a2", a2_sum_ / static_cast<double>(samples_));
  }

 private:
  void integrate_to(double t) {
    const double kinetic_cm = kinetic_ - 0.5 * momentum_.squaredNorm() / ref_.N;
    kinetic_time_integral_ += kinetic_cm * (t - last_time_);
    last_time_ = t;
  }

  ThermoReference ref_;
  double kinetic_ = 0.0, last_time_ = 0.0, kinetic_time_integral_ = 0.0;
  Vec<D> momentum_ = Vec<D>::Zero();
  double virial_ = 0.0, dissipated_ = 0.0;
  double a2_sum_ = 0.0;      // sum over samples of that sample's a2
  std::size_t samples_ = 0;  // static samples in the batch
};

}  // namespace kickgas
