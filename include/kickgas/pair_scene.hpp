#pragma once
// The two-particle scene (`kickgas pair`, docs/pair-scene.md): one inelastic collision of two
// particles in the presence of the noise, followed until a third particle would interrupt. The
// scene models only what the effective two-particle scattering operator needs: the pair, the
// kicks and a clock for the rest of the gas; no box, no cells, no N.
//
// Reduced problem: collisions depend only on the relative coordinate r = r_1 - r_2 and the
// relative velocity g = v_1 - v_2 (the centre of mass moves freely and never matters), so only
// (r, g) is simulated. Independent kicks of variance xi0^2 dt per component on each particle
// kick g with variance 2 xi0^2 dt per component. Units: sigma = m = T_E = 1.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <numbers>

#include "kickgas/collapse_guards.hpp"
#include "kickgas/collision.hpp"
#include "kickgas/kinematics.hpp"
#include "kickgas/params.hpp"
#include "kickgas/rng.hpp"
#include "kickgas/run.hpp"

namespace kickgas {

// What ends a trial: the third particle of the bulk.
enum class PairInterruption {
  Clock,    // an exponential clock at rate 2 * interruption_rate * omega_E (either particle)
  Horizon,  // a fixed time, horizon mean free times 1/omega_E
  Radius,   // the pair's centre distance reaches separation_radius (capped at horizon)
  // Each particle's Enskog collision rate at its own velocity against a Maxwellian bath at T_E,
  // omega_E nu(|v|) with <nu> = 1, times interruption_rate: the scene then follows the centre
  // of mass too, since a pair that has just collided inelastically moves near its centre-of-mass
  // velocity, slower than a typical particle.
  SpeedClock,
};

// nu(u) = <|u e - v3|> / <|v1 - v3|> for v3, v1 Maxwellian at T = 1 (m = 1): the collision rate
// of a particle of speed u relative to the mean rate. nu(0) = 1/sqrt(2) in 2D and 3D.
double relative_collision_rate(double u, int dim);

struct PairSceneParams {
  std::uint64_t trials = 100000;  // per replica
  int batches = 16;               // independent trial batches per replica (error bars)
  PairInterruption interruption = PairInterruption::Clock;
  double interruption_rate = 1.0;  // per particle, in units of omega_E
  double horizon = 1.0;            // mean free times 1/omega_E
  double separation_radius = 2.0;  // sigma
  GuardParams guard;
};

// The scene's units at one (alpha, phi, K): omega_E, the noise and the kicks (derive_units).
struct PairUnits {
  double omega_E = 1.0;
  double xi0_squared = 0.0;    // 0: no kicks at all (alpha = 1, not driven)
  KickScheme scheme = KickScheme::Synchronous;
  double kick_interval = 0.0;  // synchronous: dt = 1 / (K omega_E)
  double kick_rate = 0.0;      // Poisson: K omega_E per particle
};

PairUnits pair_units(const ModelParams& m);

// One trial, in the frame of the first contact: n0 = e_0 is the first contact normal (from
// particle 2 to particle 1), t0 the direction of the incoming tangential relative velocity.
template <int D>
struct PairTrial {
  Vec<D> g_in;              // relative velocity before the first collision (g_in . n0 < 0)
  Vec<D> g_out;             // g_in plus every collisional change: the postcollision state with kicks removed
  Vec<D> g_end;             // relative velocity at the end of the trial, kicks included
  Vec<D> centre = Vec<D>::Zero();  // centre-of-mass velocity at the end (followed by the speed clock only)
  double gn_in = 0.0;       // |g_in . n0|
  double b = 0.0;           // impact parameter |g_in,t| / |g_in| (sigma = 1)
  int collisions = 0;       // of the pair, the first one included
  double energy_loss = 0.0; // kinetic energy lost in all the pair's collisions (m = 1)
  double duration = 0.0;    // time from the first collision to the interruption
  double first_interval = 0.0;  // time from the first to the second collision (if any)
  std::uint64_t kicks = 0;  // kicks of the relative velocity
  double alpha_eff() const { return -g_out[0] / g_in[0]; }
  double alpha_eff_end() const { return -g_end[0] / g_in[0]; }
  // Angle between g_in and g_out, radians.
  double deflection() const {
    const double c = g_in.dot(g_out) / (g_in.norm() * g_out.norm());
    return std::acos(std::clamp(c, -1.0, 1.0));
  }
};

// Runs trials one after the other from its own streams (StreamPurpose::PairScene for the
// scene, the guard's own stream for the guard), so a replica's trials depend only on its key.
template <int D>
class PairScene {
 public:
  PairScene(double alpha, const PairUnits& units, const PairSceneParams& params, const StreamKey& key)
      : alpha_(alpha),
        units_(units),
        params_(params),
        stream_(key, StreamPurpose::PairScene),
        guard_(make_collapse_guard<D>(params.guard, alpha, 2, key)) {
    kick_amplitude_ = units.scheme == KickScheme::Synchronous
                          ? std::sqrt(2.0 * units.xi0_squared * units.kick_interval)
                          : (units.kick_rate > 0 ? std::sqrt(units.xi0_squared / units.kick_rate) : 0.0);
  }

  // on_collision(k, g before, g after, time since the previous collision) is called at the k-th
  // collision of the trial (k = 0: the first); returns the trial.
  template <class OnCollision>
  PairTrial<D> run_trial(OnCollision&& on_collision) {
    PairTrial<D> tr;
    draw_first_collision(tr);
    double end = interruption_time();
    // The speed clock: centre-of-mass velocity G (variance 1/2 per component at T_E), the
    // remaining integrated hazard, and the hazard of the present velocities.
    const bool speed_clock = params_.interruption == PairInterruption::SpeedClock;
    Vec<D> centre = Vec<D>::Zero();
    double remaining = 0.0, hazard = 0.0, clock_time = 0.0;
    if (speed_clock) {
      for (int k = 0; k < D; ++k) centre[k] = std::sqrt(0.5) * stream_.normal();
      remaining = stream_.exponential();
    }
    const bool kicked = units_.xi0_squared > 0.0;
    double next_kick = kNever;
    if (kicked)
      next_kick = units_.scheme == KickScheme::Synchronous ? stream_.uniform() * units_.kick_interval
                                                           : next_poisson_kick();
    Vec<D> r = Vec<D>::Zero();
    r[0] = 1.0;
    Vec<D> g = tr.g_in;
    Vec<D> collisional = Vec<D>::Zero();
    double t = 0.0, last_collision = 0.0;
    bool may_touch = collide(tr, r, g, collisional, t, last_collision, on_collision);
    // After every change of velocity: the hazard so far is spent, the new one sets the end.
    const auto reset_clock = [&] {
      if (!speed_clock) return;
      remaining -= hazard * (t - clock_time);
      clock_time = t;
      hazard = params_.interruption_rate * units_.omega_E *
               (relative_collision_rate((centre + 0.5 * g).norm(), D) +
                relative_collision_rate((centre - 0.5 * g).norm(), D));
      end = t + std::max(remaining, 0.0) / hazard;
    };
    reset_clock();
    const double radius_squared = params_.separation_radius * params_.separation_radius;
    while (true) {
      double next = std::min(next_kick, end);
      const double contact = may_touch ? t + contact_time<D>(r, g, 1.0) : kNever;
      double exit = kNever;
      if (params_.interruption == PairInterruption::Radius) exit = t + exit_time(r, g, radius_squared);
      if (contact <= next && contact <= exit) {
        r += g * (contact - t);
        t = contact;
        may_touch = collide(tr, r, g, collisional, t, last_collision, on_collision);
        reset_clock();
        continue;
      }
      if (exit < next) {
        t = exit;
        break;
      }
      if (next_kick >= end) {
        t = end;
        break;
      }
      r += g * (next_kick - t);
      t = next_kick;
      if (speed_clock) {
        kick_both(g, centre);
      } else {
        Vec<D> dv;
        stream_.fill_normal(dv.data(), D, kick_amplitude_);
        g += dv;
      }
      ++tr.kicks;
      may_touch = true;
      next_kick = units_.scheme == KickScheme::Synchronous ? next_kick + units_.kick_interval
                                                           : t + next_poisson_kick();
      reset_clock();
    }
    tr.duration = t;
    tr.g_out = tr.g_in + collisional;
    tr.g_end = g;
    tr.centre = centre;
    return tr;
  }

  PairTrial<D> run_trial() {
    return run_trial([](int, const Vec<D>&, const Vec<D>&, double) {});
  }

 private:
  // The collision kernel of the bulk at T_E = 1: two independent Maxwellian velocities give g
  // with variance 2 per component, weighted by Theta(-g.n) |g.n|. Along n0, |g_n| has the
  // density (|g_n| / 2) exp(-g_n^2 / 4) (Rayleigh, <g_n^2> = 4); the tangential components stay
  // Gaussian of variance 2. Isotropy makes the frame arbitrary, so n0 = e_0.
  void draw_first_collision(PairTrial<D>& tr) {
    tr.g_in[0] = -std::sqrt(-4.0 * std::log(stream_.uniform()));
    for (int k = 1; k < D; ++k) tr.g_in[k] = std::numbers::sqrt2 * stream_.normal();
    tr.gn_in = -tr.g_in[0];
    tr.b = tr.g_in.template tail<D - 1>().norm() / tr.g_in.norm();
  }

  double interruption_time() {
    switch (params_.interruption) {
      case PairInterruption::Clock:
        return stream_.exponential() / (2.0 * params_.interruption_rate * units_.omega_E);
      case PairInterruption::Horizon:
      case PairInterruption::Radius: return params_.horizon / units_.omega_E;
      case PairInterruption::SpeedClock: return kNever;  // set by the hazard in run_trial
    }
    return kNever;
  }

  // Kicks of both particles when the centre of mass is followed: synchronous, each particle
  // gets its own kick of variance xi0^2 dt; Poisson, one of the two (equally likely) gets one.
  void kick_both(Vec<D>& g, Vec<D>& centre) {
    Vec<D> d1, d2;
    if (units_.scheme == KickScheme::Synchronous) {
      const double amplitude = std::sqrt(units_.xi0_squared * units_.kick_interval);
      stream_.fill_normal(d1.data(), D, amplitude);
      stream_.fill_normal(d2.data(), D, amplitude);
    } else {
      Vec<D> d;
      stream_.fill_normal(d.data(), D, kick_amplitude_);
      const bool first = stream_.uniform() < 0.5;
      d1 = first ? d : Vec<D>::Zero();
      d2 = first ? Vec<D>::Zero() : d;
    }
    g += d1 - d2;
    centre += 0.5 * (d1 + d2);
  }

  // Kicks of g arrive where either particle is kicked: rate 2 K omega_E.
  double next_poisson_kick() { return stream_.exponential() / (2.0 * units_.kick_rate); }

  // Time until |r + g s| = R from inside (the positive root), or kNever if g = 0.
  static double exit_time(const Vec<D>& r, const Vec<D>& g, double radius_squared) {
    const double v2 = g.squaredNorm();
    if (v2 == 0.0) return kNever;
    const double b = r.dot(g);
    const double c = r.squaredNorm() - radius_squared;
    if (c >= 0.0) return 0.0;
    return (-b + std::sqrt(b * b - v2 * c)) / v2;
  }

  // One collision at contact r: restitution (or the guard's), then the guard's change.
  // Returns whether the pair must be tested for contact before the next kick: a pair that
  // separates or slides cannot touch again until g changes (the engine's rule, with its
  // tolerance), but a guard's rotation can turn it back into contact.
  template <class OnCollision>
  bool collide(PairTrial<D>& tr, const Vec<D>& r, Vec<D>& g, Vec<D>& collisional, double t, double& last,
               OnCollision& on_collision) {
    CollisionRecord<D> rec;
    rec.index = static_cast<std::uint64_t>(tr.collisions);
    rec.time = t;
    rec.i = 0;
    rec.j = 1;
    rec.distance = r.norm();
    rec.normal = r / rec.distance;
    rec.vi_before = 0.5 * g;
    rec.vj_before = -0.5 * g;
    Vec<D> vi = rec.vi_before, vj = rec.vj_before;
    rec.restitution = guard_ ? guard_->restitution(rec) : alpha_;
    rec.impulse = apply_restitution<D>(vi, vj, rec.normal, rec.restitution);
    if (guard_) guard_->after_collision(rec, vi, vj);
    const Vec<D> before = g;
    g = vi - vj;
    collisional += g - before;
    tr.energy_loss += 0.5 * (rec.vi_before.squaredNorm() + rec.vj_before.squaredNorm() - vi.squaredNorm() -
                             vj.squaredNorm());
    if (tr.collisions == 1) tr.first_interval = t;
    ++tr.collisions;
    on_collision(tr.collisions - 1, before, g, t - last);
    last = t;
    return g.dot(rec.normal) < -1e-10 * g.norm();
  }

  double alpha_;
  PairUnits units_;
  PairSceneParams params_;
  RandomStream stream_;
  std::unique_ptr<CollapseGuard<D>> guard_;
  double kick_amplitude_ = 0.0;
};

// The binning of the scene's tables (docs/pair-scene.md): incoming |g_n| in [0, gn_max) and b
// in [0, 1); outgoing g_out . n0 in [-out_max, out_max) and g_out . t0 in [-out_max, out_max).
struct PairTableBins {
  static constexpr int gn = 8, b = 5, out = 24;
  static constexpr double gn_max = 4.0, out_max = 4.0;
};

// One replica of the scene: params.trials trials in params.batches batches, as a ReplicaOutcome
// whose Report has one value per batch in every series (docs/observables.md, "pair scene"),
// the integer histograms P(n), the recollision intervals and the effective kernel, and the
// per-batch table of alpha_eff over (|g_n|, b).
ReplicaOutcome run_pair_replica(const ModelParams& model, const PairSceneParams& params, const StreamKey& key);

}  // namespace kickgas
