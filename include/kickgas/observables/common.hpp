#pragma once
// Pieces shared by the optional observers (docs/observables.md): what an observer knows about the
// run, the exact instantaneous temperature that reduces velocities, and the cutoff scan of the
// averages of 1/|v12.n| (the heavy-tailed ones).
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "kickgas/observer.hpp"
#include "kickgas/params.hpp"

namespace kickgas {

// Everything an observer may know about the run it observes.
struct ObserverContext {
  ModelParams model;
  DerivedUnits units;
  std::vector<double> snapshot_times;  // trajectory: frames at these times after the production start (time units)
  double trajectory_interval = 0.0;    // trajectory: frames every this many time units (0: none)
};

namespace obs {

// Reference temperature T_E = 1 in kickgas units (sigma = m = 1). At alpha = 1 there is no T_E;
// the initial (and conserved) temperature 1 takes its place, so B_nm = b_nm there.
inline constexpr double kReferenceTemperature = 1.0;

// v_E = sqrt(2 T_E / m).
inline double reference_thermal_speed() { return std::sqrt(2.0 * kReferenceTemperature); }

// Cutoffs x_c of the scan of the averages of 1/|v12.n|, in units of v_E, descending, and the
// suffixes of the series that use them (NAME_cut0p1 ...) and of the fractions below them
// (frac_gn_below_0p1 ...). docs/observables.md, "Heavy tails".
inline constexpr int kCutoffs = 4;
inline constexpr std::array<double, kCutoffs> kNormalSpeedCutoffs{0.1, 0.03, 0.01, 0.003};
inline constexpr std::array<const char*, kCutoffs> kCutoffLabels{"0p1", "0p03", "0p01", "0p003"};

inline std::string cutoff_suffix(int j) { return std::string("_cut") + kCutoffLabels[static_cast<std::size_t>(j)]; }

// Sums over a batch's collisions of A_k / x, x = |v12.n| > 0 (any units), for K quantities A_k,
// and the same sums with 1/x replaced by 2/x_c below each cutoff x_c of the scan. The
// replacement keeps the mean when the flux-weighted density of x is linear near 0 (p(x) ~ c x
// gives E[1/x; x < x_c] = c x_c = 2 P(x < x_c)/x_c) and makes the variance finite.
// Collisions are kept in bands between consecutive cutoffs (per band: the sums of A_k / x and of
// A_k), so a collision costs one comparison when x is above the largest cutoff and every variant
// is a sum of band totals at the end of the batch.
template <std::size_t K>
class InverseSpeedScan {
 public:
  static constexpr int kPlain = -1;  // variant: the plain 1/x

  // unit: v_E in the units of x.
  explicit InverseSpeedScan(double unit) {
    for (int j = 0; j < kCutoffs; ++j) {
      cut_[static_cast<std::size_t>(j)] = kNormalSpeedCutoffs[static_cast<std::size_t>(j)] * unit;
      two_over_cut_[static_cast<std::size_t>(j)] = 2.0 / cut_[static_cast<std::size_t>(j)];
    }
  }
  void clear() {
    for (auto& b : inverse_) b.fill(0.0);
    for (auto& b : plain_) b.fill(0.0);
    count_.fill(0);
  }
  void add(double x, const std::array<double, K>& a) {
    std::size_t band = 0;  // 0: x >= cut_0; b: cut_b <= x < cut_{b-1}; kCutoffs: x < the smallest
    while (band < static_cast<std::size_t>(kCutoffs) && x < cut_[band]) ++band;
    const double inv = 1.0 / x;
    for (std::size_t k = 0; k < K; ++k) {
      inverse_[band][k] += a[k] * inv;
      plain_[band][k] += a[k];
    }
    ++count_[band];
  }
  // Sum of A_k w(x): w = 1/x (variant kPlain), or regularised at cutoff j (variant j).
  double sum(int variant, std::size_t k) const {
    double s = 0.0;
    for (int b = 0; b <= kCutoffs; ++b) {
      const auto u = static_cast<std::size_t>(b);
      s += (variant == kPlain || b <= variant) ? inverse_[u][k] : two_over_cut_[static_cast<std::size_t>(variant)] * plain_[u][k];
    }
    return s;
  }
  // Collisions with x below cutoff j.
  std::uint64_t below(int j) const {
    std::uint64_t n = 0;
    for (int b = j + 1; b <= kCutoffs; ++b) n += count_[static_cast<std::size_t>(b)];
    return n;
  }

 private:
  std::array<double, kCutoffs> cut_{}, two_over_cut_{};
  std::array<std::array<double, K>, kCutoffs + 1> inverse_{}, plain_{};
  std::array<std::uint64_t, kCutoffs + 1> count_{};
};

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
