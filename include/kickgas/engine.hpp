#pragma once
// The event-driven engine for randomly driven inelastic hard spheres (D = 2: disks).
//
// Time is cut into windows that end at the next synchronous kick, the next static sample, or
// after max_window (to rebase the clocks). At the start of a window every particle clock is
// synchronised and only events that happen before the window ends are predicted: with frequent
// kicks this is the whole saving, because a kick invalidates every prediction anyway.
// Events are collisions, cell crossings and Poisson kicks, in one binary heap with lazy
// invalidation by per-particle counters. At the window end all particles are drifted to the
// end, wrapped into the box, and clocks are rebased to zero, so times and positions keep full
// precision however long the run.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "kickgas/cell_grid.hpp"
#include "kickgas/collision.hpp"
#include "kickgas/collision_policy.hpp"
#include "kickgas/kinematics.hpp"
#include "kickgas/observer.hpp"
#include "kickgas/rng.hpp"
#include "kickgas/vec.hpp"

namespace kickgas {

enum class DriveMode { None, Synchronous, Poisson };

struct EngineConfig {
  double box_length = 0.0;
  double alpha = 1.0;
  DriveMode drive = DriveMode::None;
  double kick_interval = 0.0;      // synchronous: time between kicks
  double noise_strength_sq = 0.0;  // xi0^2: velocity variance per component per unit time
  bool subtract_mean_kick = true;  // synchronous: remove the mean kick (total momentum stays 0)
  double poisson_rate = 0.0;       // Poisson: kicks per particle per unit time
  double sample_interval = 0.0;    // time between static samples (0: none)
  double min_cell_side = 1.0;      // cells are at least this wide (>= sigma); see docs/performance.md
  double max_cells_per_particle = 2.0;  // caps the cell count at low density
  double max_window = 100.0;       // longest window (clock rebasing) when nothing else ends one
  int collapse_burst_limit = 20000;    // watchdog: collisions within collapse_time_span...
  double collapse_time_span = 1e-9;    // ...of simulated time means inelastic collapse
  std::string label;               // names the run in error messages (alpha, phi, replica)
};

class InelasticCollapse : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

template <int D>
class Engine {
 public:
  Engine(const EngineConfig& config, std::vector<Vec<D>> positions, std::vector<Vec<D>> velocities,
         const StreamKey& key, CollisionPolicy<D>* policy = nullptr)
      : cfg_(config),
        policy_(policy),
        pos_(std::move(positions)),
        vel_(std::move(velocities)),
        clock_(pos_.size(), 0.0),
        count_(pos_.size(), 0),
        box_(config.box_length),
        inv_box_(1.0 / config.box_length),
        kick_stream_(key, StreamPurpose::SynchronousKicks),
        poisson_time_stream_(key, StreamPurpose::PoissonKickTimes),
        poisson_value_stream_(key, StreamPurpose::PoissonKickValues) {
    const int n = size();
    if (n < 2) throw std::invalid_argument("engine needs at least 2 particles");
    // Only one periodic image of a particle may be within reach: L > 2 sigma.
    if (box_ <= 2.02)
      throw std::invalid_argument("box side L = " + std::to_string(box_) +
                                  " sigma is too small (need L > 2.02 sigma): raise N or lower phi");
    grid_.configure(box_, std::max(cfg_.min_cell_side, 1.0) * (1.0 + 1e-12),
                    std::max(27.0, cfg_.max_cells_per_particle * n));
    grid_.build(pos_);
    time_to_kick_ = cfg_.drive == DriveMode::Synchronous ? cfg_.kick_interval : kNever;
    time_to_sample_ = cfg_.sample_interval > 0.0 ? cfg_.sample_interval : kNever;
    kick_buffer_.resize(cfg_.drive == DriveMode::Synchronous ? n : 0);
    if (cfg_.drive == DriveMode::Poisson) {
      next_poisson_kick_.resize(n);
      for (auto& t : next_poisson_kick_) t = poisson_time_stream_.exponential() / cfg_.poisson_rate;
    }
  }

  void add_observer(Observer<D>* obs) { observers_.push_back(obs); }
  void clear_observers() { observers_.clear(); }

  // Runs one prediction window: the event loop of kickgas.
  void advance_window() {
    const double window = begin_window();
    while (!heap_.empty() && heap_.front().time < window) {
      const Event ev = pop_event();
      switch (ev.kind) {
        case EventKind::Collision:
          if (count_[ev.i] == ev.count_i && count_[ev.j] == ev.count_j) collide(ev.i, ev.j, ev.time);
          break;
        case EventKind::CellCrossing:
          if (count_[ev.i] == ev.count_i) cross_cell(ev.i, ev.j, ev.time);
          break;
        case EventKind::PoissonKick:
          poisson_kick(ev.i, ev.time);
          break;
      }
    }
    end_window(window);
  }

  int size() const { return static_cast<int>(pos_.size()); }
  double time() const { return elapsed_; }
  std::uint64_t collisions() const { return collisions_; }
  std::uint64_t kicks() const { return kicks_; }
  std::uint64_t windows() const { return windows_; }
  std::uint64_t cell_crossings() const { return crossings_; }
  double box_length() const { return box_; }
  StateView<D> state() const { return {elapsed_, box_, pos_, vel_}; }
  std::span<const Vec<D>> positions() const { return pos_; }
  std::span<const Vec<D>> velocities() const { return vel_; }
  std::size_t memory_bytes() const {
    return pos_.capacity() * sizeof(Vec<D>) * 2 + clock_.capacity() * sizeof(double) +
           count_.capacity() * sizeof(std::uint32_t) + heap_.capacity() * sizeof(Event) +
           kick_buffer_.capacity() * sizeof(Vec<D>) + next_poisson_kick_.capacity() * sizeof(double) +
           grid_.memory_bytes();
  }

 private:
  enum class EventKind : std::uint8_t { Collision, CellCrossing, PoissonKick };
  struct Event {
    double time;  // relative to the window start
    int i;
    int j;        // collision: partner (j > i); crossing: 2 k + (dir > 0), dimension k
    std::uint32_t count_i, count_j;
    EventKind kind;
  };
  // Min-heap order; ties broken by kind and particles so the order never depends on the heap.
  static bool later(const Event& a, const Event& b) {
    if (a.time != b.time) return a.time > b.time;
    if (a.kind != b.kind) return a.kind > b.kind;
    if (a.i != b.i) return a.i > b.i;
    return a.j > b.j;
  }
  void push_event(const Event& e) {
    heap_.push_back(e);
    std::push_heap(heap_.begin(), heap_.end(), later);
  }
  Event pop_event() {
    std::pop_heap(heap_.begin(), heap_.end(), later);
    const Event e = heap_.back();
    heap_.pop_back();
    return e;
  }

  double begin_window() {
    const double window = std::min({time_to_kick_, time_to_sample_, cfg_.max_window});
    window_ = window;
    heap_.clear();
    grid_.for_each_pair(pos_, vel_, [&](int i, const Vec<D>& ri, const Vec<D>& vi, int j,
                                        const Vec<D>& rj, const Vec<D>& vj) {
      const double t = pair_contact_time(ri, rj, vi - vj, window);
      if (t < window) {
        const int a = std::min(i, j), b = std::max(i, j);
        heap_.push_back({t, a, b, count_[a], count_[b], EventKind::Collision});
      }
    });
    if (!grid_.single_cell())
      for (int i = 0; i < size(); ++i) add_crossing_event(i, 0.0, /*use_heap=*/false);
    if (cfg_.drive == DriveMode::Poisson)
      for (int i = 0; i < size(); ++i)
        if (next_poisson_kick_[i] < window)
          heap_.push_back({next_poisson_kick_[i], i, 0, 0, 0, EventKind::PoissonKick});
    std::make_heap(heap_.begin(), heap_.end(), later);
    ++windows_;
    return window;
  }

  // Contact time of a pair whose positions are given at the same instant, or kNever if it is
  // not before `horizon`.
  double pair_contact_time(const Vec<D>& ri, const Vec<D>& rj, const Vec<D>& dv, double horizon) const {
    Vec<D> dr = ri - rj;
    const double half = 0.5 * box_;
    for (int k = 0; k < D; ++k) {
      while (dr[k] > half) dr[k] -= box_;
      while (dr[k] < -half) dr[k] += box_;
    }
    const double b = dr.dot(dv);
    if (b >= 0.0) return kNever;
    // |dr + dv t|^2 >= |dr|^2 + 2 b t, so contact needs t >= (|dr|^2 - 1) / (-2 b).
    if (dr.squaredNorm() - 1.0 > -2.0 * b * horizon) return kNever;
    return contact_time<D>(dr, dv, 1.0);
  }

  // The time at which i leaves its cell, if before the window ends.
  void add_crossing_event(int i, double now, bool use_heap) {
    const auto& cell = grid_.unwrapped_cell(i);
    const double side = grid_.side();
    double best = window_ - now;
    int code = -1;
    for (int k = 0; k < D; ++k) {
      const double v = vel_[i][k];
      const double x = pos_[i][k] + v * (now - clock_[i]);
      const double lower = cell[k] * side;
      // Distance to the wall ahead; most particles cannot reach it before the window ends,
      // so the division is only done for those that can.
      const double gap = v > 0.0 ? lower + side - x : x - lower;
      const double speed = std::abs(v);
      if (gap < speed * best) {
        best = std::max(0.0, gap / speed);
        code = 2 * k + (v > 0.0 ? 1 : 0);
      }
    }
    if (code < 0) return;
    const Event e{now + best, i, code, count_[i], 0, EventKind::CellCrossing};
    if (use_heap) push_event(e); else heap_.push_back(e);
  }

  void cross_cell(int i, int code, double t) {
    const int k = code / 2, dir = (code % 2) ? 1 : -1;
    grid_.move(i, k, dir);
    ++crossings_;
    const Vec<D> ri = pos_[i] + vel_[i] * (t - clock_[i]);
    grid_.for_each_new_neighbour(i, k, dir, [&](int j) { predict_pair(i, ri, j, t); });
    add_crossing_event(i, t, /*use_heap=*/true);
  }

  void end_window(double end) {
    for (int i = 0; i < size(); ++i) {
      pos_[i] += vel_[i] * (end - clock_[i]);
      clock_[i] = 0.0;
      for (int k = 0; k < D; ++k) {
        double& x = pos_[i][k];
        if (x >= 0.0 && x < box_) continue;
        const double images = std::floor(x * inv_box_);
        x -= images * box_;
        if (x >= box_) x -= box_;  // round-off can leave x == L
        grid_.rebase(i, k, -static_cast<int>(images));
      }
    }
    if (cfg_.drive == DriveMode::Poisson)
      for (auto& t : next_poisson_kick_) t -= end;
    advance_clock(end);
    time_to_kick_ -= end;
    time_to_sample_ -= end;
    if (time_to_sample_ <= 0.0) {
      time_to_sample_ = cfg_.sample_interval;
      const StateView<D> view = state();
      for (auto* o : observers_) o->on_sample(view);
    }
    if (time_to_kick_ <= 0.0) {
      time_to_kick_ = cfg_.kick_interval;
      synchronous_kick();
    }
  }

  // Kahan summation keeps the global clock exact to round-off over 1e9 windows.
  void advance_clock(double dt) {
    const double y = dt - clock_error_;
    const double t = elapsed_ + y;
    clock_error_ = (t - elapsed_) - y;
    elapsed_ = t;
  }

  void drift(int i, double t) {
    pos_[i] += vel_[i] * (t - clock_[i]);
    clock_[i] = t;
  }

  void collide(int i, int j, double t) {
    drift(i, t);
    drift(j, t);
    const Vec<D> dr = minimum_image<D>(pos_[i] - pos_[j], box_, inv_box_);
    const double distance = dr.norm();
    const Vec<D> normal = dr / distance;
    CollisionRecord<D> rec;
    rec.index = collisions_;
    rec.time = elapsed_ + t;
    rec.i = i;
    rec.j = j;
    rec.distance = distance;
    rec.normal = normal;
    rec.vi_before = vel_[i];
    rec.vj_before = vel_[j];
    rec.restitution = policy_ ? policy_->restitution(rec) : cfg_.alpha;
    rec.impulse = apply_restitution<D>(vel_[i], vel_[j], normal, rec.restitution);
    if (policy_) policy_->after_collision(rec, vel_[i], vel_[j]);
    rec.vi_after = vel_[i];
    rec.vj_after = vel_[j];
    ++count_[i];
    ++count_[j];
    ++collisions_;
    watchdog(i, j, t);
    for (auto* o : observers_) o->on_collision(rec);
    predict(i, t, j);
    predict(j, t, i);
  }

  // Predicts i's collisions before the window ends. The partner it has just left is skipped:
  // after a collision the pair separates (g.n = alpha |g.n| >= 0, exactly 0 at alpha = 0), so
  // re-testing it could only produce a spurious zero-time re-collision from round-off.
  void predict(int i, double now, int skip) {
    const Vec<D> ri = pos_[i] + vel_[i] * (now - clock_[i]);
    grid_.for_each_neighbour(i, [&](int j) {
      if (j != skip) predict_pair(i, ri, j, now);
    });
    if (!grid_.single_cell()) add_crossing_event(i, now, /*use_heap=*/true);
  }

  void predict_pair(int i, const Vec<D>& ri, int j, double now) {
    const Vec<D> rj = pos_[j] + vel_[j] * (now - clock_[j]);
    const double t = now + pair_contact_time(ri, rj, vel_[i] - vel_[j], window_ - now);
    if (t < window_) {
      const int a = std::min(i, j), b = std::max(i, j);
      push_event({t, a, b, count_[a], count_[b], EventKind::Collision});
    }
  }

  void synchronous_kick() {
    const double amplitude = std::sqrt(cfg_.noise_strength_sq * cfg_.kick_interval);
    Vec<D> mean = Vec<D>::Zero();
    for (auto& dv : kick_buffer_) {
      for (int k = 0; k < D; ++k) dv[k] = amplitude * kick_stream_.normal();
      mean += dv;
    }
    mean /= size();
    KickRecord<D> rec{elapsed_, 0.0, Vec<D>::Zero()};
    for (int i = 0; i < size(); ++i) {
      Vec<D> dv = kick_buffer_[i];
      if (cfg_.subtract_mean_kick) dv -= mean;
      rec.energy_change += vel_[i].dot(dv) + 0.5 * dv.squaredNorm();
      rec.momentum_change += dv;
      vel_[i] += dv;
    }
    ++kicks_;
    for (auto* o : observers_) o->on_kick(rec);
  }

  void poisson_kick(int i, double t) {
    drift(i, t);
    const double amplitude = std::sqrt(cfg_.noise_strength_sq / cfg_.poisson_rate);
    Vec<D> dv;
    for (int k = 0; k < D; ++k) dv[k] = amplitude * poisson_value_stream_.normal();
    KickRecord<D> rec{elapsed_ + t, vel_[i].dot(dv) + 0.5 * dv.squaredNorm(), dv};
    vel_[i] += dv;
    ++count_[i];
    ++poisson_kicks_;
    if (poisson_kicks_ % static_cast<std::uint64_t>(size()) == 0) ++kicks_;
    next_poisson_kick_[i] = t + poisson_time_stream_.exponential() / cfg_.poisson_rate;
    if (next_poisson_kick_[i] < window_)
      push_event({next_poisson_kick_[i], i, 0, 0, 0, EventKind::PoissonKick});
    for (auto* o : observers_) o->on_kick(rec);
    predict(i, t, -1);
  }

  // Turns an endless burst of collisions in a vanishing time (inelastic collapse) into an error.
  void watchdog(int i, int j, double t) {
    const double now = elapsed_ + t;
    if (now - burst_start_time_ > cfg_.collapse_time_span) {
      burst_start_time_ = now;
      burst_count_ = 0;
      burst_particles_.clear();
      return;
    }
    ++burst_count_;
    if (burst_particles_.size() < 64) {
      for (int p : {i, j})
        if (std::find(burst_particles_.begin(), burst_particles_.end(), p) == burst_particles_.end())
          burst_particles_.push_back(p);
    }
    if (burst_count_ >= cfg_.collapse_burst_limit) {
      std::ostringstream msg;
      std::sort(burst_particles_.begin(), burst_particles_.end());
      msg << "inelastic collapse (" << cfg_.label << "): " << burst_count_
          << " collisions within " << cfg_.collapse_time_span << " time units at t = " << now
          << ", among particles";
      for (int p : burst_particles_) msg << ' ' << p;
      msg << ". Use a collapse guard (--collapse-guard) or a larger alpha.";
      throw InelasticCollapse(msg.str());
    }
  }

  EngineConfig cfg_;
  CollisionPolicy<D>* policy_;
  std::vector<Vec<D>> pos_, vel_;
  std::vector<double> clock_;  // each particle's local time, relative to the window start
  std::vector<std::uint32_t> count_;
  std::vector<Event> heap_;
  std::vector<Vec<D>> kick_buffer_;
  std::vector<double> next_poisson_kick_;
  std::vector<Observer<D>*> observers_;
  CellGrid<D> grid_;
  double box_, inv_box_;
  double window_ = 0.0;
  double time_to_kick_ = kNever, time_to_sample_ = kNever;
  double elapsed_ = 0.0, clock_error_ = 0.0;
  std::uint64_t collisions_ = 0, kicks_ = 0, poisson_kicks_ = 0, windows_ = 0, crossings_ = 0;
  double burst_start_time_ = -1.0;
  int burst_count_ = 0;
  std::vector<int> burst_particles_;
  RandomStream kick_stream_, poisson_time_stream_, poisson_value_stream_;
};

}  // namespace kickgas
