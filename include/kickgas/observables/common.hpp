#pragma once
#include <vector>
// Pieces shared by the optional observers (docs/observables.md): what an observer knows about the
// run, the exact instantaneous temperature that reduces velocities, and the regularised inverse
// of the normal relative speed used for the heavy-tailed averages.
#include <cmath>

#include "kickgas/observer.hpp"
#include "kickgas/params.hpp"

namespace kickgas {

// Everything an observer may know about the run it observes.
struct ObserverContext {
  ModelParams model;
  DerivedUnits units;
  std::vector<double> snapshot_times;  // snapshot: times after the production start (time units)
};

namespace obs {

// Reference temperature T_E = 1 in kickgas units (sigma = m = 1). At alpha = 1 there is no T_E;
// the initial (and conserved) temperature 1 takes its place, so B_nm = b_nm there.
inline constexpr double kReferenceTemperature = 1.0;

// v_E = sqrt(2 T_E / m).
inline double reference_thermal_speed() { return std::sqrt(2.0 * kReferenceTemperature); }

// Cutoff g_c of the regularised 1/|g.n|, in units of v_E (docs/observables.md, "Heavy tails").
inline constexpr double kNormalSpeedCutoff = 0.1;

// Regularised inverse of x = |v12.n| >= 0: 1/x above the cutoff, 2/cut below it. The flux-weighted
// density of x is linear near 0 (p(x) ~ c x), so E[1/x; x < cut] = c cut = 2 P(x < cut) / cut:
// the replacement keeps the mean (bias O(cut^3) for a smooth even density at contact) and makes
// the variance finite (the raw 1/x has a log-divergent second moment).
inline double regularised_inverse(double x, double cut) { return x >= cut ? 1.0 / x : 2.0 / cut; }

// The largest double below 1: values equal to a histogram's upper edge (b = 1, cos psi = 1) go to
// the last bin instead of the overflow.
inline constexpr double kBelowOne = 1.0 - 1.0 / 9007199254740992.0;  // 1 - 2^-53

// Exact kinetic energy and momentum of the system between two instants: set from the state at
// begin(), then updated by every collision (its energy loss) and kick (its energy and momentum
// change). Gives the instantaneous temperature T(t) = 2 K_cm(t) / (d (N - 1)) (K_cm: kinetic
// energy in the centre-of-mass frame; the same definition as thermo's T) and its time average.
template <int D>
class KineticTracker {
 public:
  explicit KineticTracker(int particles) : n_(static_cast<double>(particles)) {}

  void begin(const StateView<D>& s) {
    kinetic_ = 0.0;
    momentum_.setZero();
    for (const auto& v : s.velocities) {
      kinetic_ += 0.5 * v.squaredNorm();
      momentum_ += v;
    }
    start_ = last_ = s.time;
    integral_ = 0.0;
  }
  // Call after the observer has read the pre-collision temperature.
  void collision(const CollisionRecord<D>& c) {
    integrate_to(c.time);
    kinetic_ -= c.energy_loss();
  }
  void kick(const KickRecord<D>& k) {
    integrate_to(k.time);
    kinetic_ += k.energy_change;
    momentum_ += k.momentum_change;
  }
  void finish(double t) { integrate_to(t); }

  double temperature() const { return 2.0 * kinetic_cm() / (D * (n_ - 1.0)); }
  // 1 / v0 with v0 = sqrt(2 T(t)).
  double inverse_thermal_speed() const { return 1.0 / std::sqrt(2.0 * temperature()); }
  // Centre-of-mass velocity P / N: reduced velocities are measured in this frame.
  Vec<D> mean_velocity() const { return momentum_ / n_; }
  // Time average of T(t) from begin() to the last finish() (or event).
  double mean_temperature() const {
    const double span = last_ - start_;
    return span > 0.0 ? 2.0 * integral_ / (D * (n_ - 1.0) * span) : temperature();
  }

 private:
  double kinetic_cm() const { return kinetic_ - 0.5 * momentum_.squaredNorm() / n_; }
  void integrate_to(double t) {
    integral_ += kinetic_cm() * (t - last_);
    last_ = t;
  }

  double n_;
  double kinetic_ = 0.0, start_ = 0.0, last_ = 0.0, integral_ = 0.0;
  Vec<D> momentum_ = Vec<D>::Zero();
};

// Collision frequency per particle from C pair collisions in dt, omega = 2 C / (N dt) (eq. omegadef).
inline double collision_frequency(double collisions, int particles, double duration) {
  return 2.0 * collisions / (static_cast<double>(particles) * duration);
}

}  // namespace obs
}  // namespace kickgas
