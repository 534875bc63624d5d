#pragma once
// The event-driven engine for randomly driven inelastic hard spheres (D = 2: disks).
//
// Time is cut into windows that end at the next synchronous kick, after max_window (to rebase
// the clocks), or at the collision that completes a batch; static samples are taken inside a
// window, from extrapolated positions. At the start of a window every particle clock is
// synchronised and only events that happen before the window ends are predicted: with frequent
// kicks this is the whole saving, because a kick invalidates every prediction anyway.
// Each particle holds its next collision (partner and the partner's collision counter, for
// lazy invalidation), its next cell crossing and its next Poisson kick; a calendar queue
// (calendar_queue.hpp) keeps the particles ordered by the earliest of the three. At the window
// end all particles are drifted to the end, wrapped into the box, and clocks are rebased to
// zero, so times and positions keep full precision however long the run.
//
// Memory order is not identity. Particle p (its label: the index in the initial state, in every
// record, view and snapshot) lives in memory slot s, label_[s] = p; between windows the slots
// are renumbered along a Morton curve of the particles' cells (renumber), so that what an event
// touches (the particle, its neighbours, their cells) sits together in memory. Every choice
// that could depend on the numbering is made by label: ties in the queue and between partners,
// which particle of a pair is i, the synchronous kick a particle gets. So a renumbering
// changes no trajectory; only sums over all particles (a kick's energy and momentum) are added
// in slot order and differ by round-off, and checkpoints keep the slot order for that.
#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "kickgas/bulk_normals.hpp"
#include "kickgas/cell_grid.hpp"
#include "kickgas/collision.hpp"
#include "kickgas/collision_policy.hpp"
#include "kickgas/drift_kick.hpp"
#include "kickgas/huge_pages.hpp"
#include "kickgas/prefetch.hpp"
#include "kickgas/calendar_queue.hpp"
#include "kickgas/kinematics.hpp"
#include "kickgas/observer.hpp"
#include "kickgas/pair_list.hpp"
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
  double max_cells_per_particle = 4.0;  // caps the cell count at low density
  double max_window = 100.0;       // longest window (clock rebasing) when nothing else ends one
  // Synchronous kicks: the window-start sweep tests the pairs of a Verlet list with this skin
  // (pair_list.hpp) instead of every pair in adjacent cells. 0: cells only.
  double pair_list_skin = 0.0;
  // Locality: renumber the particles in memory along a Morton curve of their cells every
  // sort_interval collisions per particle (0: never), with at least sort_min_particles particles
  // (below that the engine's arrays fit in the caches; docs/performance.md).
  double sort_interval = 2.0;
  int sort_min_particles = 16384;
  // Large systems: from large_system_min_particles particles on (0: the measured default,
  // kLargeSystem2D disks or kLargeSystem3D spheres) the ladder queue, and with read_ahead the
  // prefetching of the next events' lines (Engine::read_ahead). Below, the engine's arrays are
  // in the caches, and the read-ahead cost more than it saved (docs/performance.md, "Large
  // systems"). Hints only: trajectories do not depend on either (false: for the test).
  int large_system_min_particles = 0;
  bool read_ahead = true;
  static constexpr int kLargeSystem2D = 1 << 17, kLargeSystem3D = 1 << 18;
  int collapse_burst_limit = 20000;    // watchdog: collisions within collapse_time_span...
  double collapse_time_span = 1e-9;    // ...of simulated time means inelastic collapse
  std::string label;               // names the run in error messages (alpha, phi, replica)
  // Bridge engine: each pair test's "no contact" may be wrong with at most this probability.
  double bridge_epsilon = 1e-12;
};

class InelasticCollapse : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// t += dt with Kahan's compensation in `error`: the global clock stays exact to round-off over
// 1e9 windows.
inline void advance_compensated(double& t, double& error, double dt) {
  const double y = dt - error;
  const double sum = t + y;
  error = (sum - t) - y;
  t = sum;
}

// The collapse watchdog of both engines: counts collisions that follow each other within
// collapse_time_span of simulated time, and turns a burst of collapse_burst_limit of them (an
// inelastic collapse, which would never end) into an error naming the particles.
struct BurstWatch {
  double start_time = -1.0;
  int count = 0;
  std::vector<int> particles;  // the burst's first 64 particles (labels)

  void note(int i, int j, double now, const EngineConfig& cfg) {
    if (now - start_time > cfg.collapse_time_span) {
      start_time = now;
      count = 0;
      particles.clear();
      return;
    }
    ++count;
    if (particles.size() < 64) {
      for (int p : {i, j})
        if (std::find(particles.begin(), particles.end(), p) == particles.end()) particles.push_back(p);
    }
    if (count >= cfg.collapse_burst_limit) {
      std::ostringstream msg;
      std::sort(particles.begin(), particles.end());
      msg << "inelastic collapse (" << cfg.label << "): " << count << " collisions within " << cfg.collapse_time_span
          << " time units at t = " << now << ", among particles";
      for (int p : particles) msg << ' ' << p;
      msg << ". Use a collapse guard (--collapse-guard) or a larger alpha.";
      throw InelasticCollapse(msg.str());
    }
  }
};

template <int D>
class Engine {
 public:
  Engine(const EngineConfig& config, std::vector<Vec<D>> positions, std::vector<Vec<D>> velocities,
         const StreamKey& key, CollisionPolicy<D>* policy = nullptr)
      : cfg_(config),
        policy_(policy),
        label_(identity_labels(positions.size())),
        particles_(to_particles(positions, velocities, label_)),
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
    if constexpr (D == 2) {
      marks_.assign(n + 1, Marks{});
    } else {
      events_.assign(n + 1, Events{});
    }
    const int large_from = cfg_.large_system_min_particles > 0 ? cfg_.large_system_min_particles
                           : D == 2 ? EngineConfig::kLargeSystem2D : EngineConfig::kLargeSystem3D;
    queue_.reset(n, n >= large_from);
    grid_.configure(box_, std::max(cfg_.min_cell_side, 1.0) * (1.0 + 1e-12),
                    std::max(27.0, cfg_.max_cells_per_particle * n));
    grid_.build(size(), [&](int i) -> const Vec<D>& { return particles_[i].x; });
    // With fewer than 5 cells per side, a pair can stay in each other's stencil while the
    // nearest periodic image changes: then several images are tested (see contact_over_images).
    small_box_ = grid_.cells_per_side() < 5;
    // The pair list pays when a window's typical free flight, sqrt(2 T_E) dt (T_E = 1), is
    // well inside the skin (measured crossover: K ~ 40 kicks per mean free time at phi = 0.2).
    if (cfg_.drive == DriveMode::Synchronous && cfg_.pair_list_skin > 0.0 && !small_box_ &&
        std::sqrt(2.0) * cfg_.kick_interval <= cfg_.pair_list_skin / 20.0 && 1.0 + cfg_.pair_list_skin < 0.25 * box_)
      pair_list_.set_skin(cfg_.pair_list_skin);
    // Windows prepared by the drift pass before (end_window) pay once a window's flights are
    // small enough against the skin for the budgets to last many windows (measured, 2D,
    // phi = 0.2: 1.3 times faster at K = 1000, break-even at K = 300 (skin / 136), 1.1 times
    // slower at K = 180 (skin / 82); 3D, phi = 0.2: 1.3 times faster at K = 100 (skin / 167)).
    prepare_windows_ = pair_list_.skin() > 0.0 && std::sqrt(2.0) * cfg_.kick_interval <= pair_list_.skin() / kPrepareFlights;
    time_to_kick_ = cfg_.drive == DriveMode::Synchronous ? cfg_.kick_interval : kNever;
    // With synchronous kicks the velocity distribution jumps at every kick, so a sample taken
    // at a kick would see one side of the jump. Samples are therefore shifted by half a kick
    // interval: when the sample interval is a whole number of kick intervals (the default: one
    // mean free time, K kicks) every sample falls midway between two kicks, which is the
    // cycle average to first order in dt. A sample that still falls on a kick (to within
    // 1e-9 dt, e.g. an interval of 1.5 dt) sees the velocities just before it, whatever the
    // round-off of the two clocks (end_window).
    const bool synchronous = cfg_.drive == DriveMode::Synchronous;
    time_to_sample_ = cfg_.sample_interval > 0.0 ? cfg_.sample_interval + (synchronous ? 0.5 * cfg_.kick_interval : 0.0) : kNever;
    kick_buffer_.resize(synchronous ? n : 0);
    next_kick_.assign(cfg_.drive == DriveMode::Poisson ? n : 0, kNever);
    poisson_ = cfg_.drive == DriveMode::Poisson;
    short_windows_ = synchronous;
    if (cfg_.drive == DriveMode::Poisson)
      for (auto& t : next_kick_) t = poisson_time_stream_.exponential() / cfg_.poisson_rate;
    // (Small boxes sum the kinetic energy in slot order to size a window: not renumbered.)
    sort_every_ = cfg_.sort_interval > 0.0 && n >= cfg_.sort_min_particles && !small_box_ && !grid_.single_cell()
                      ? std::max<std::uint64_t>(1, static_cast<std::uint64_t>(cfg_.sort_interval * n)) : 0;
    if (sort_every_ > 0) renumber();
    read_ahead_ = cfg_.read_ahead && queue_.ladder() != nullptr && !small_box_ && !grid_.single_cell();
  }

  void add_observer(Observer<D>* obs) { observers_.push_back(obs); }
  void clear_observers() { observers_.clear(); }

  // Runs one window: the event loop of kickgas. The window ends early, at a collision, once
  // the engine has counted `stop_at` collisions (batch ends fall on a window end).
  void advance_window(std::uint64_t stop_at = std::numeric_limits<std::uint64_t>::max()) {
    release_views();  // (what state() handed out is valid until here)
    const double window = begin_window();
    double end = window;
    if (read_ahead_) ahead_day_.fill(std::numeric_limits<std::int64_t>::min());
    while (true) {
      const double until = std::min(window, time_to_sample_);  // a static sample comes first
      while (queue_.top_key() < until) {  // (infinite when empty)
        if (read_ahead_) [[unlikely]] read_ahead();  // (large systems)
        const int i = queue_.top();
        const double t = queue_.top_key();
        if (poisson_ && t == next_kick_[i]) {
          poisson_kick(i, t);
        } else if (t == events(i).cross_time) {
          cross_cell(i, t);
        } else if (count(events(i).partner) != events(i).partner_count) {
          predict(i, t, -1, false);  // the partner has collided since: this prediction is stale
        } else {
          collide(i, events(i).partner, t);
          if (collisions_ >= stop_at) {
            end = t;
            goto done;
          }
        }
      }
      if (!(time_to_sample_ < window)) break;
      sample_inside(time_to_sample_);
      time_to_sample_ += cfg_.sample_interval;
    }
  done:
    end_window(end);
  }

  int size() const { return static_cast<int>(particles_.size()) - 1; }  // (without the sentinel)
  double time() const { return elapsed_; }
  std::uint64_t collisions() const { return collisions_; }
  std::uint64_t kicks() const { return kicks_; }
  std::uint64_t windows() const { return windows_; }
  std::uint64_t cell_crossings() const { return crossings_; }
  bool uses_pair_list() const { return pair_list_.skin() > 0.0; }
  std::uint64_t pair_list_builds() const { return pair_list_.builds(); }
  std::uint64_t renumberings() const { return renumberings_; }
  bool reads_ahead() const { return read_ahead_; }  // (see read_ahead)
  // The label of the particle in each memory slot (identity until the first renumbering).
  std::span<const int> slot_labels() const { return {label_.data(), static_cast<std::size_t>(size())}; }
  double box_length() const { return box_; }
  // Between windows (every clock is 0): the positions and velocities as contiguous arrays, valid
  // until the next window.
  StateView<D> state() const {
    refresh_views();
    return {elapsed_, box_, pos_view_, vel_view_};
  }
  std::span<const Vec<D>> positions() const {
    refresh_views();
    return pos_view_;
  }
  std::span<const Vec<D>> velocities() const {
    refresh_views();
    return vel_view_;
  }
  // What the engine holds now (the views only while they are held: see release_views).
  std::size_t memory_bytes() const {
    const std::size_t n = particles_.capacity();
    return n * (sizeof(Particle) + sizeof(int)) + marks_.capacity() * sizeof(Marks) +
           events_.capacity() * sizeof(Events) + next_kick_.capacity() * sizeof(double) +
           (pos_view_.capacity() + vel_view_.capacity() + kick_buffer_.capacity()) * sizeof(Vec<D>) +
           queue_.memory_bytes() + grid_.memory_bytes() +
           pair_list_.memory_bytes() + (outliers_.capacity() + candidates_.capacity()) * sizeof(int) +
           (outlier_budget_.capacity() + cross_budget_.capacity() + pair_budget_.capacity()) * sizeof(double) +
           due_.capacity() * sizeof(int);
  }

  // Everything needed to continue the run exactly, taken between windows (all clocks are 0).
  // Per-particle arrays are in label order; slot_labels keeps the memory order (see the top).
  struct Snapshot {
    std::vector<Vec<D>> positions, velocities;
    std::vector<double> next_kick;
    double elapsed, clock_error, time_to_kick, time_to_sample, burst_start_time;
    std::uint64_t collisions, kicks, poisson_kicks, windows, crossings;
    int burst_count;
    std::vector<int> burst_particles;
    BulkNormalStream::State kick_stream;
    RandomStream::State poisson_time_stream, poisson_value_stream;
    std::vector<Vec<D>> pair_list_origins;  // empty: no pair list built
    std::vector<int> slot_labels;           // label_ (empty: identity)
    std::uint64_t sorted_at = 0;            // collisions at the last renumbering
    // Every field once, in the order checkpoints store them (write_snapshot in serialize.hpp).
    template <class Self, class Visit>
    static void fields(Self& s, Visit&& f) {
      f(s.positions), f(s.velocities), f(s.next_kick);
      f(s.elapsed), f(s.clock_error), f(s.time_to_kick), f(s.time_to_sample), f(s.burst_start_time);
      f(s.collisions), f(s.kicks), f(s.poisson_kicks), f(s.windows), f(s.crossings);
      f(s.burst_count), f(s.burst_particles);
      f(s.kick_stream), f(s.poisson_time_stream), f(s.poisson_value_stream);
      f(s.pair_list_origins), f(s.slot_labels), f(s.sorted_at);
    }
  };
  Snapshot snapshot() const {
    refresh_views();
    bool identity = true;
    for (int i = 0; i < size(); ++i) identity = identity && label_[i] == i;
    return {{pos_view_.begin(), pos_view_.end()}, {vel_view_.begin(), vel_view_.end()}, to_labels(next_kick_),
            elapsed_, clock_error_, time_to_kick_, time_to_sample_,
            burst_.start_time, collisions_, kicks_, poisson_kicks_, windows_, crossings_,
            burst_.count, burst_.particles, kick_stream_.state(), poisson_time_stream_.state(),
            poisson_value_stream_.state(), to_labels(pair_list_.origins()),
            identity ? std::vector<int>{} : std::vector<int>(label_.begin(), label_.end() - 1), sorted_at_};
  }
  void restore(const Snapshot& s) {
    prepared_ = false;  // (the next window is found from the restored state alone)
    if (s.slot_labels.empty()) {
      label_ = identity_labels(s.positions.size());
    } else {
      label_.assign(s.slot_labels.begin(), s.slot_labels.end());
      label_.push_back(static_cast<int>(s.slot_labels.size()));  // the sentinel's
    }
    sorted_at_ = s.sorted_at;
    particles_ = to_particles(s.positions, s.velocities, label_);
    if constexpr (D == 3) events_.assign(particles_.size(), Events{});
    views_stale_ = true;
    next_kick_ = to_slots(s.next_kick);
    elapsed_ = s.elapsed;
    clock_error_ = s.clock_error;
    time_to_kick_ = s.time_to_kick;
    time_to_sample_ = s.time_to_sample;
    burst_.start_time = s.burst_start_time;
    collisions_ = s.collisions;
    kicks_ = s.kicks;
    poisson_kicks_ = s.poisson_kicks;
    windows_ = s.windows;
    crossings_ = s.crossings;
    burst_.count = s.burst_count;
    burst_.particles = s.burst_particles;
    kick_stream_.restore(s.kick_stream);
    poisson_time_stream_.restore(s.poisson_time_stream);
    poisson_value_stream_.restore(s.poisson_value_stream);
    if (s.pair_list_origins.empty() || pair_list_.skin() <= 0.0) pair_list_.clear();
    else pair_list_.build(to_slots(s.pair_list_origins), box_);
    grid_.build(size(), [&](int i) -> const Vec<D>& { return particles_[i].x; });
  }

 private:
  double begin_window() {
    if (renumber_due()) renumber();
    // (Static samples do not end a window: they are taken inside it, see sample_inside.)
    double window = std::min(time_to_kick_, cfg_.max_window);
    if (small_box_) {
      // No particle can be faster than sqrt(2 K) (m = 1) until the next kick: collisions do not
      // create kinetic energy. Capping the window so relative displacements stay below L/2 makes
      // the 3^D nearest images the only ones within reach.
      double kinetic = 0.0;
      for (const auto& p : particles_) kinetic += 0.5 * p.v.squaredNorm();
      const double vmax = std::sqrt(2.0 * kinetic) + 1e-300;
      window = std::min(window, box_ / (4.0 * vmax));
    }
    window_ = window;
    // (Every collision time is kNever here: set so by the constructor, restore and the drift
    // pass of end_window. The partner needs no reset: it is only read where the time is finite.)
    if (prepared_) {
      // The drift pass has found this window's cell crossings and outliers (end_window): only
      // the particles with an event in the window go into the queue.
      assert(window == prepared_window_);
      prepared_ = false;
      test_listed_pairs<true>(window, far_outlier_ || outliers_.size() > static_cast<std::size_t>(size()) / 32);
      queue_.rebuild_listed(candidates_.data(), static_cast<int>(candidates_.size()),
                            [&](int i) { return next_event_time(i); }, window, label_.data());
      ++windows_;
      return window;
    }
    budgets_valid_ = false;  // (this window's tests set none)
    window_speed_ = 0.0;
    if (pair_list_.skin() > 0.0) sweep_pair_list(window); else sweep_cells(window);
    const bool cells = !grid_.single_cell();
    queue_.rebuild(size(), [&](int i) {
      events(i).cross_time = kNever;
      if (cells) find_crossing(i);
      return next_event_time(i);
    }, window, label_.data());
    ++windows_;
    return window;
  }
  bool renumber_due() const { return sort_every_ > 0 && collisions_ - sorted_at_ >= sort_every_; }

  // Every pair in the same or adjacent cells, once (half stencil).
  void sweep_cells(double window) {
    // One loop per contact test, so the test is not chosen again for every pair.
    if (small_box_) sweep_cells_with([&](const Vec<D>& dr, const Vec<D>& dv) { return contact_over_images(dr, dv, window); });
    else sweep_cells_with([&](const Vec<D>& dr, const Vec<D>& dv) { return approaching_contact<D>(dr, dv, window); });
  }
  template <class Contact>
  void sweep_cells_with(Contact&& contact) {
    grid_.for_each_pair([&](int i) -> const Vec<D>& { return particles_[i].x; },
                        [&](int i) -> const Vec<D>& { return particles_[i].v; }, box_,
                        [&](int i, int j, const Vec<D>& dr, const Vec<D>& dv) {
      const double t = contact(dr, dv);
      if (t < window_) {
        offer_collision(i, j, t);
        offer_collision(j, i, t);
      }
    });
  }

  // The listed pairs, and every pair in adjacent cells of an outlier (see pair_list.hpp).
  void sweep_pair_list(double window) {
    outliers_.clear();
    bool rebuild = !pair_list_.built();
    if (!rebuild) {
      const auto& origin = pair_list_.origins();
      // Locals, so the compiler need not reload them after every push_back.
      const OutlierTest test = outlier_test(window);
      const int n = size();
      const Particle* const particle = particles_.data();
      const Vec<D>* const from = origin.data();
      for (int i = 0; i < n; ++i) rebuild = test(particle[i].x, particle[i].v, from[i], i, outliers_) || rebuild;
      rebuild = rebuild || outliers_.size() > static_cast<std::size_t>(size()) / 32;
    }
    test_listed_pairs<false>(window, rebuild);
  }
  // The outlier test of one particle (see pair_list.hpp): pushes i to `outliers` if its reach,
  // the displacement since the build plus the window's free flight, is at least skin / 2, and
  // returns whether it has gone so far that the list must be rebuilt.
  struct OutlierTest {
    double box, inv_box, half_skin2, window2, far2;
    bool operator()(const Vec<D>& x, const Vec<D>& v, const Vec<D>& origin, int i, std::vector<int>& outliers) const {
      const Vec<D> d = minimum_image<D>(x - origin, box, inv_box);
      const double d2 = d.squaredNorm(), flight2 = v.squaredNorm() * window2;
      // |d| + |v| w >= h (h = skin / 2) without a square root, as: |v| w >= h, or else
      // |d|^2 >= (h - |v| w)^2, i.e. l = h^2 + v^2 w^2 - d^2 <= 2 h |v| w, i.e. l <= 0 or
      // l^2 <= 4 h^2 v^2 w^2. One branch, rarely taken: a quick test first (and a square root
      // after it) went either way at random once the particles had moved from their origins.
      const double l = half_skin2 + flight2 - d2;
      if (static_cast<int>(flight2 >= half_skin2) | static_cast<int>(l <= 0.0) |
          static_cast<int>(l * l <= 4.0 * half_skin2 * flight2)) [[unlikely]] {
        outliers.push_back(i);
        return d2 > far2;
      }
      return false;
    }
  };
  OutlierTest outlier_test(double window) const {
    const double half_skin = 0.5 * pair_list_.skin();
    // The displacement since the build is read as a minimum image, which is unambiguous only
    // below L/2: a particle that has gone L/4 forces a rebuild (it moves far less per window).
    return {box_, inv_box_, half_skin * half_skin, window * window, box_ * box_ / 16.0};
  }
  // Tests the listed pairs and the outliers' neighbours (outliers_), after rebuilding the list
  // (and finding the outliers again) if `rebuild`. Every particle of a pair that may touch in
  // the window goes into candidates_. With Budgets (a prepared window), a listed pair is tested
  // only once the displacement bound has caught up with its budget (see moved_bound_).
  template <bool Budgets>
  void test_listed_pairs(double window, bool rebuild) {
    const double half_skin = 0.5 * pair_list_.skin();
    if (rebuild) {
      pair_list_.build(size(), [&](int i) -> const Vec<D>& { return particles_[i].x; }, box_);
      outliers_.clear();
      for (int i = 0; i < size(); ++i)
        if (particles_[i].v.squaredNorm() * window * window >= half_skin * half_skin) outliers_.push_back(i);
      if constexpr (Budgets) {
        pair_budget_.assign(pair_list_.pairs().size(), -kNever);
        // (every particle is at its origin: |d| = 0)
        std::fill(outlier_budget_.begin(), outlier_budget_.end(), moved_bound_ + half_skin - kBudgetMargin);
      }
    }
    auto test = [&](int i, int j) {
      const Vec<D> dr = minimum_image<D>(particles_[i].x - particles_[j].x, box_, inv_box_);
      const double t = approaching_contact<D>(dr, particles_[i].v - particles_[j].v, window);
      if (t < window) {
        offer_collision(i, j, t);
        offer_collision(j, i, t);
        candidates_.push_back(i);
        candidates_.push_back(j);
      }
      return dr;
    };
    const auto& pairs = pair_list_.pairs();
    if constexpr (Budgets) {
      // The pair cannot touch before the bound on the two displacements since the test that set
      // the budget, plus this window's flights, covers half the gap then: bound_next <
      // bound_then + (|dr| - 1) / 2.
      const double bound = moved_bound_, bound_next = next_bound_;
      double* const budget = pair_budget_.data();
      for (const int p : due_tests(budget, pairs.size(), bound_next))
        budget[p] = bound + 0.5 * (test(pairs[p][0], pairs[p][1]).norm() - 1.0) - kBudgetMargin;
    } else {
      for (const auto& [i, j] : pairs) test(i, j);
    }
    for (const int i : outliers_) grid_.for_each_neighbour(i, [&](int j) { test(i, j); });
  }

  void offer_collision(int i, int j, double t) {
    // Ties go to the lower partner label, so the choice never depends on the scan or memory order.
    auto& e = events(i);
    if (t < e.coll_time || (t == e.coll_time && label_[j] < label_[e.partner])) {
      e.coll_time = t;
      e.partner = j;
      e.partner_count = count(j);
    }
  }

  double next_event_time(int i) const {
    const double t = std::min(events(i).coll_time, events(i).cross_time);
    return poisson_ ? std::min(t, next_kick_[i]) : t;
  }
  void reschedule(int i) { queue_.update(i, next_event_time(i), window_); }


  // The earliest contact with any of the 3^D images around the minimum image (small boxes).
  double contact_over_images(const Vec<D>& dr, const Vec<D>& dv, double horizon) const {
    double best = kNever;
    std::array<int, D> shift;
    shift.fill(-1);
    while (true) {
      Vec<D> d = dr;
      for (int k = 0; k < D; ++k) d[k] += shift[k] * box_;
      best = std::min(best, approaching_contact<D>(d, dv, horizon));
      int k = 0;
      while (k < D && shift[k] == 1) shift[k++] = -1;
      if (k == D) break;
      ++shift[k];
    }
    return best;
  }

  // The contact time of i and j, computed from the later of their two clocks: a function of
  // the two particles' states only, never of when or why the prediction is made, so cell
  // bookkeeping (and checkpoint restarts) cannot change a trajectory by a single bit.
  // The periodic image is the nearest one now (time `now`), not at that clock: a particle that
  // has only crossed cells since its last collision keeps its old clock, and over a long free
  // flight the pair's nearest image can change (the image then would miss the collision).
  // While the pair is in adjacent cells the image now is the same whenever `now` falls.
  double predicted_contact(int i, int j, double now) const {
    const Particle& a = particles_[i];
    const Particle& b = particles_[j];
    const double tref = std::max(a.clock, b.clock);
    const Vec<D> ri = a.x + a.v * (tref - a.clock);
    const Vec<D> rj = b.x + b.v * (tref - b.clock);
    const Vec<D> dv = a.v - b.v;
    const Vec<D> d = ri - rj;
    return contact_after(tref, d - image_shift<D>(d + dv * (now - tref), box_, inv_box_), dv);
  }
  // The same when i's clock is `now` (>= j's): tref = now, i needs no drift and the image of
  // the separation now is its minimum image, the same operations with the zero terms left out.
  double predicted_contact_from(int i, int j, double now) const {
    const Particle& a = particles_[i];
    const Particle& b = particles_[j];
    const Vec<D> d = a.x - (b.x + b.v * (now - b.clock));
    const Vec<D> dv = a.v - b.v;
    return contact_after(now, minimum_image<D>(d, box_, inv_box_), dv);
  }
  // The contact time for separation dr and relative velocity dv at time tref, if before the
  // window ends.
  double contact_after(double tref, const Vec<D>& dr, const Vec<D>& dv) const {
    const double horizon = window_ - tref;
    return tref + (small_box_ ? contact_over_images(dr, dv, horizon) : approaching_contact<D>(dr, dv, horizon));
  }

  // Re-predicts i's next collision with every neighbour but `skip` (see collide) and, if its
  // velocity has changed (`moved`), its next cell crossing; reschedules it.
  // AtNow: i's clock is `now` (it has just collided or been kicked), so the later clock of a
  // pair is always i's and the general formula reduces to predicted_contact_from(i, ...).
  template <bool AtNow = false>
  void predict(int i, double now, int skip, bool moved = true) {
    events(i).coll_time = kNever;
    events(i).partner = -1;
    grid_.for_each_neighbour(i, [&](int j) {
      const double t = AtNow ? predicted_contact_from(i, j, now) : predicted_contact(i, j, now);
      // One branch, almost never taken, rather than a test for the skipped partner first
      // (which comes once, at a random place in the loop).
      if (static_cast<int>(t < window_) & static_cast<int>(j != skip)) offer_collision(i, j, t);
    });
    if (moved && !grid_.single_cell()) find_crossing(i);
    reschedule(i);
  }

  // The time at which i leaves its cell, if before the window ends (from i's own clock).
  void find_crossing(int i) {
    const auto& cell = grid_.unwrapped_cell(i);
    const double side = grid_.side();
    const Particle& p = particles_[i];
    double best = window_ - p.clock;
    int code = -1;
#if defined(__SSE2__)
    if constexpr (D == 2) {
      // Most particles reach no wall before the window ends. This tests both walls at once,
      // with the loop's operations in packed form, so that common case costs a dozen
      // instructions. It is exact: the loop's best only shrinks, so if no wall passes with the
      // first best, none passes in the loop either.
      const __m128d v = _mm_loadu_pd(p.v.data());
      const __m128d ahead = _mm_sub_pd(
          _mm_mul_pd(_mm_add_pd(_mm_cvtepi32_pd(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(cell.data()))),
                                _mm_and_pd(_mm_cmpgt_pd(v, _mm_setzero_pd()), _mm_set1_pd(1.0))),
                     _mm_set1_pd(side)),
          _mm_loadu_pd(p.x.data()));
      const __m128d v2 = _mm_mul_pd(v, v);
      const __m128d reached = _mm_cmplt_pd(_mm_mul_pd(ahead, v), _mm_mul_pd(v2, _mm_set1_pd(best)));
      const int mask = _mm_movemask_pd(reached);
      if (short_windows_ && mask == 0) {  // (with long windows the branch would go either way)
        events(i).cross_time = kNever;
        cross_code(i) = -1;
        return;
      }
      // Otherwise the loop below, step by step, with selects instead of its two branches (which
      // go either way at random): both divisions at once, max(t, 0) as std::max(0.0, t).
      const __m128d t = _mm_max_pd(_mm_div_pd(ahead, v), _mm_setzero_pd());
      const __m128d up = _mm_cmpgt_pd(v, _mm_setzero_pd());
      const auto select = [](__m128d m, __m128d a, __m128d b) { return _mm_or_pd(_mm_and_pd(m, a), _mm_andnot_pd(m, b)); };
      const __m128d best0 = _mm_set_sd(best);
      const __m128d best1 = select(reached, t, best0);  // lane 0: after the first wall
      const __m128d hi = _mm_unpackhi_pd(ahead, ahead), v_hi = _mm_unpackhi_pd(v, v), v2_hi = _mm_unpackhi_pd(v2, v2);
      const __m128d reached1 = _mm_cmplt_sd(_mm_mul_sd(hi, v_hi), _mm_mul_sd(v2_hi, best1));
      const double cross = _mm_cvtsd_f64(select(reached1, _mm_unpackhi_pd(t, t), best1));
      // The codes by arithmetic (as ?: they became branches): -1, or 2k + (1 if v_k > 0).
      const int up_mask = _mm_movemask_pd(up);
      const int first = -(mask & 1), second = -(_mm_movemask_pd(reached1) & 1);  // all ones if reached
      const int code0 = (up_mask & 1) | ~first;
      code = (second & (2 + ((up_mask >> 1) & 1))) | (~second & code0);
      events(i).cross_time = code < 0 ? kNever : p.clock + cross;
      cross_code(i) = code;
      return;
    }
#endif
    for (int k = 0; k < D; ++k) {
      const double v = p.v[k];
      // The wall ahead, without a branch on the sign of v (it would mispredict half the time).
      const double wall = (cell[k] + static_cast<double>(v > 0.0)) * side;
      const double ahead = wall - p.x[k];  // same sign as v, up to round-off
      // Most particles cannot reach the wall before the window ends: (ahead / v) < best
      // tested without a division.
      if (ahead * v < v * v * best) {
        best = std::max(0.0, ahead / v);
        code = 2 * k + static_cast<int>(v > 0.0);
      }
    }
    events(i).cross_time = code < 0 ? kNever : p.clock + best;
    cross_code(i) = code;
  }

  void cross_cell(int i, double t) {
    const int k = cross_code(i) / 2, dir = (cross_code(i) % 2) ? 1 : -1;
    grid_.move(i, k, dir);
    if (budgets_valid_) cross_budget_[i] = -kNever;  // (another cell, other walls)
    ++crossings_;
    grid_.for_each_new_neighbour(i, k, dir, [&](int j) {
      const double tc = predicted_contact(i, j, t);
      if (tc < window_) {
        offer_collision(i, j, tc);
        // j may now have i as its earliest partner
        if (tc < events(j).coll_time || (tc == events(j).coll_time && label_[i] < label_[events(j).partner])) {
          offer_collision(j, i, tc);
          reschedule(j);
        }
      }
    });
    find_crossing(i);
    if (events(i).cross_time <= t) events(i).cross_time = t;  // round-off: never schedule into the past
    reschedule(i);
  }

  void end_window(double end) {
    // No particle moved further in this window than its largest speed (at the start or after a
    // collision) times its length.
    moved_bound_ += end * std::max(window_speed_, std::sqrt(collision_speed2_)) * (1.0 + 1e-12);
    collision_speed2_ = 0.0;
    if (moved_bound_ > 1024.0) {  // (the budgets keep their precision)
      moved_bound_ = 0.0;
      budgets_valid_ = false;
    }
    time_to_kick_ -= end;
    time_to_sample_ -= end;
    // A sample this close after a kick is taken before it (see the constructor).
    const double tolerance = cfg_.drive == DriveMode::Synchronous ? 1e-9 * cfg_.kick_interval : 0.0;
    const bool sample = time_to_sample_ <= tolerance, kick = time_to_kick_ <= 0.0;
    // A kick with no sample before it is applied in the same pass over the particles as the
    // drift (the same arithmetic, one pass less).
    const bool kick_in_drift = kick && !sample;
    // The kick's sums, in locals: in the record (whose address the observers get) every
    // particle's addition went through memory, a store-to-load chain that set the loop's pace.
    KickSums sums;
    Vec<D> mean_kick = Vec<D>::Zero();
    if (kick_in_drift) mean_kick = draw_kicks(!vector_kicks());
    // With the kick in the pass and prepared windows in use (prepare_windows_), the pass also
    // prepares the next window (drift_pass, begin_window): its outliers and cell crossings. The
    // queue must be empty (the window was not cut short by a batch end), and no renumbering due.
    prepared_ = kick_in_drift && prepare_windows_ && pair_list_.built() && !small_box_ && queue_.empty() &&
                !grid_.single_cell() && !renumber_due();
    if (prepared_) drift_pass<true, true>(end, mean_kick, sums);
    else if (kick_in_drift) drift_pass<true, false>(end, mean_kick, sums);
    else drift_pass<false, false>(end, mean_kick, sums);
    views_stale_ = true;
    if (cfg_.drive == DriveMode::Poisson)
      for (auto& t : next_kick_) t -= end;
    advance_compensated(elapsed_, clock_error_, end);
    if (sample) {
      time_to_sample_ = cfg_.sample_interval;
      const StateView<D> view = state();
      for (auto* o : observers_) o->on_sample(view);
    }
    if (kick) {
      time_to_kick_ = cfg_.kick_interval;
      if (!kick_in_drift) {
        mean_kick = draw_kicks();
        for (int i = 0; i < size(); ++i) apply_kick(particles_[i].v, kick_buffer_[label_[i]] - mean_kick, sums);
      }
      const KickRecord<D> kick_record{elapsed_, sums.energy, sums.momentum};
      ++kicks_;
      views_stale_ = true;
      for (auto* o : observers_) o->on_kick(kick_record);
    }
  }

  // A static sample at time t of the window: the positions at t, wrapped into the box, without
  // touching the particles (ending the window for it would cost a restart of every prediction).
  [[gnu::noinline]] void sample_inside(double t) {
    const auto n = static_cast<std::size_t>(size());
    pos_view_.resize(n);
    vel_view_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Particle& p = particles_[i];
      const Vec<D> x = wrapped_into_box<D>(p.x + p.v * (t - p.clock), box_, inv_box_);
      pos_view_[label_[i]] = x;
      vel_view_[label_[i]] = p.v;
    }
    views_stale_ = true;  // they hold the sample, not the particles
    const StateView<D> view{elapsed_ + t, box_, pos_view_, vel_view_};
    for (auto* o : observers_) o->on_sample(view);
    release_views();
  }

  void drift(int i, double t) {
    Particle& p = particles_[i];
    p.x += p.v * (t - p.clock);
    p.clock = t;
  }

  void collide(int i, int j, double t) {
    drift(i, t);
    drift(j, t);
    Vec<D>& vi = particles_[i].v;
    Vec<D>& vj = particles_[j].v;
    const Vec<D> dr = minimum_image<D>(particles_[i].x - particles_[j].x, box_, inv_box_);
    const CollisionRecord<D> rec =
        collide_pair<D>(collisions_, elapsed_ + t, label_[i], label_[j], dr, vi, vj, cfg_.alpha, policy_);
    const Vec<D>& normal = rec.normal;
    collision_speed2_ = std::max(collision_speed2_, std::max(vi.squaredNorm(), vj.squaredNorm()));
    ++count(i);
    ++count(j);
    ++collisions_;
    burst_.note(label_[i], label_[j], elapsed_ + t, cfg_);
    for (auto* o : observers_) o->on_collision(rec);
    // A pair that separates (or slides, g.n = 0 at alpha = 0) cannot touch again before one of
    // them changes velocity: skipping it avoids a spurious zero-time re-collision from round-off.
    // A guard's rotation can turn the pair back into contact: then it must be tested.
    // (Round-off leaves g.n ~ -1e-16 |g| at alpha = 0: that counts as sliding, not approaching.)
    const Vec<D> g = vi - vj;
    const bool separating = g.dot(normal) >= -1e-10 * g.norm();
    predict<true>(i, t, separating ? j : -1);
    predict<true>(j, t, separating ? i : -1);
  }

  // The synchronous kick: every particle gets xi0 sqrt(dt) eta per component, by default with
  // the mean kick removed so the total momentum stays zero. draw_kicks fills kick_buffer_ and
  // returns the mean to subtract (zero if it is kept, and without with_mean: the vector pass
  // sums it, see drift_kick_disks); particle p gets kick_buffer_[p], whatever
  // its slot. apply_kick adds one particle's kick and
  // its energy and momentum to the sums.
  Vec<D> draw_kicks(bool with_mean = true) {
    const double amplitude = std::sqrt(cfg_.noise_strength_sq * cfg_.kick_interval);
    static_assert(sizeof(Vec<D>) == D * sizeof(double), "kick_buffer_ is read as N * D doubles");
    kick_stream_.fill_normal(kick_buffer_.data()->data(), kick_buffer_.size() * D, amplitude);
    Vec<D> mean = Vec<D>::Zero();
    if (!cfg_.subtract_mean_kick || !with_mean) return mean;
    for (const auto& dv : kick_buffer_) mean += dv;
    return mean / size();
  }
  struct KickSums {
    double energy = 0.0;
    Vec<D> momentum = Vec<D>::Zero();
  };
  static void apply_kick(Vec<D>& v, const Vec<D>& dv, KickSums& sums) {
    sums.energy += v.dot(dv) + 0.5 * dv.squaredNorm();
    sums.momentum += dv;
    v += dv;
  }

  // Drifts every particle to the window end, wraps it into the box, rebases its clock and, with
  // Kick, adds its kick (kick_buffer_ - mean_kick; for disks where vector_kicks() drift_kick_disks
  // does all that, mean included, with the same numbers). With Prepare (kick_in_drift of end_window),
  // also the next window's cell crossing and outlier test (outliers_, far_outlier_), and the
  // particles that cross a cell wall in it go into candidates_.
  template <bool Kick, bool Prepare>
  void drift_pass(double end, const Vec<D>& mean_kick, KickSums& kick_sums) {
    // Locals, so the compiler need not reload them after every store through a particle (the
    // sums through the reference would be a store-to-load chain from each particle to the next).
    const double box = box_, inv_box = inv_box_;
    KickSums sums;
    const int n = size();
    Particle* const particle = particles_.data();
    const Vec<D>* const kicks = kick_buffer_.data();
    const int* const label = label_.data();
    [[maybe_unused]] const Vec<D>* const origin = pair_list_.origins().data();
    [[maybe_unused]] double next_window = 0.0;
    bool far = false;
    double speed2 = 0.0;
    if constexpr (Prepare) {
      next_window = std::min(cfg_.kick_interval, cfg_.max_window);  // (begin_window's choice)
      prepared_window_ = next_window;
      window_ = next_window;  // (find_crossing reads it)
      outliers_.clear();
      candidates_.clear();
      if (!budgets_valid_) {
        outlier_budget_.assign(static_cast<std::size_t>(n), -kNever);
        cross_budget_.assign(static_cast<std::size_t>(n), -kNever);
        pair_budget_.assign(pair_list_.pairs().size(), -kNever);
        budgets_valid_ = true;
      }
    }
    const bool vector = Kick && vector_kicks();
    if (vector) drift_kick_disks<Prepare>(end, sums, speed2);
    for (int i = 0; i < (vector ? 0 : n); ++i) {
      Particle& p = particle[i];
      p.x += p.v * (end - p.clock);
      p.clock = 0.0;
      events(i).coll_time = kNever;  // for the next window (saves begin_window a pass)
      for (int k = 0; k < D; ++k) {
        if (p.x[k] >= 0.0 && p.x[k] < box) [[likely]] continue;
        wrap<Prepare>(i, k);
      }
      if constexpr (Kick) {
        // (The kicks are in label order: a gather once renumbered, prefetched ahead.)
        __builtin_prefetch(kicks + label[std::min(i + 16, n)]);
        apply_kick(p.v, kicks[label[i]] - mean_kick, sums);
      }
      if constexpr (Prepare) {
        speed2 = std::max(speed2, p.v.squaredNorm());
        events(i).cross_time = kNever;  // (found below for the particles a wall may be within reach of)
      }
    }
    if constexpr (Prepare) {
      // The tests of the next window, in two more passes rather than in the first (there the
      // chain from the drift to the last compare set the pace), and only for the particles
      // whose budgets the displacement bound has reached (see moved_bound_): the others cannot
      // be outliers or reach a cell wall in the window.
      window_speed_ = std::sqrt(speed2);
      const double bound = moved_bound_, bound_next = bound + window_speed_ * next_window;
      next_bound_ = bound_next;
      const double half_skin = 0.5 * pair_list_.skin(), far2 = box * box / 16.0;  // (far2: see sweep_pair_list)
      double* const outlier_budget = outlier_budget_.data();
      double* const cross_budget = cross_budget_.data();
      for (const int i : due_tests(outlier_budget, static_cast<std::size_t>(n), bound_next)) {
        // reach = |d| + |v| w >= skin / 2; later reaches are at most |d| + bound_next' - bound.
        const Vec<D> d = minimum_image<D>(particle[i].x - origin[i], box, inv_box);
        const double moved = d.norm();
        outlier_budget[i] = bound + half_skin - moved - kBudgetMargin;
        if (moved + particle[i].v.norm() * next_window >= half_skin) [[unlikely]] {
          outliers_.push_back(i);
          far = far || moved * moved > far2;
        }
      }
      const double side = grid_.side();
      for (const int i : due_tests(cross_budget, static_cast<std::size_t>(n), bound_next)) {
        find_crossing(i);
        // The distance to the nearest wall of the cell: none is reached while the bound
        // grows by less.
        const auto& cell = grid_.unwrapped_cell(i);
        double wall = kNever;
        for (int k = 0; k < D; ++k) {
          const double below = particle[i].x[k] - cell[k] * side;
          wall = std::min(wall, std::min(below, side - below));
        }
        cross_budget[i] = bound + wall - kBudgetMargin;
        if (events(i).cross_time < next_window) [[unlikely]] candidates_.push_back(i);
      }
    }
    far_outlier_ = far;
    kick_sums = sums;
  }
  // Wraps coordinate k of particle i into the box, and rebases its cell.
  template <bool Prepare>
  void wrap(int i, int k) {
    double& x = particles_[i].x[k];
    const double images = std::floor(x * inv_box_);
    x -= images * box_;
    if (x >= box_) x -= box_;  // round-off can leave x == L
    grid_.rebase(i, k, -static_cast<int>(images));
    if constexpr (Prepare) cross_budget_[i] = -kNever;
  }
  // The drift-and-kick pass vectorised across particles (drift_kick.hpp), for disks where it is
  // faster (DriftKickDisks::engine_pass; KICKGAS_KICK_KERNEL forces a choice): the same numbers.
  static bool vector_kicks() { return D == 2 && DriftKickDisks::engine_pass(); }
  // The loop of drift_pass with the kick, by DriftKickDisks (which also sums the mean kick:
  // draw_kicks leaves it out), then the wraps of the particles that left the box.
  template <bool Prepare>
  void drift_kick_disks(double end, KickSums& sums, double& speed2) {
    if constexpr (D == 2) {
      static_assert(offsetof(Particle, v) == DriftKickDisks::kV * sizeof(double) &&
                    offsetof(Particle, clock) == DriftKickDisks::kClock * sizeof(double) &&
                    offsetof(Particle, next) + offsetof(Events, coll_time) == DriftKickDisks::kCollTime * sizeof(double) &&
                    offsetof(Particle, next) + offsetof(Events, cross_time) == DriftKickDisks::kCrossTime * sizeof(double) &&
                    sizeof(Particle) == DriftKickDisks::kStride * sizeof(double));
      const auto n = static_cast<std::size_t>(size());
      if (due_.size() < n + 16) due_.resize(n + 16);  // (free until the due tests after the pass)
      DriftKickDisks pass;
      pass.records = particles_.data()->x.data();
      pass.n = n;
      pass.end = end, pass.box = box_, pass.never = kNever;
      pass.kicks = kick_buffer_.data()->data();
      pass.label = label_.data();
      pass.subtract_mean = cfg_.subtract_mean_kick;
      pass.clear_cross = Prepare;
      pass.outside = due_.data();
      pass.run();
      for (std::size_t w = 0; w < pass.outside_count; ++w) {
        const int i = pass.outside[w];
        for (int k = 0; k < D; ++k)
          if (!(particles_[i].x[k] >= 0.0 && particles_[i].x[k] < box_)) wrap<Prepare>(i, k);
      }
      sums.energy = pass.energy;
      sums.momentum = Vec<D>(pass.momentum[0], pass.momentum[1]);
      speed2 = pass.speed2;
    }
  }

  // Read-ahead over the next events (large systems, with the ladder queue; docs/performance.md,
  // "Large systems"). An event is a chain of misses (its record, its cells' heads, the
  // neighbours' records, the partner's), and consecutive events are far apart, so nothing
  // overlaps. The next events are in the queue's next fine days, and the current event almost
  // never changes them (new predictions lie a mean free time away), so their lines are
  // prefetched in stages, each from lines an earlier stage brought in: on the fine day
  // ahead_[0] ahead, the particles' records; on day ahead_[1], the partner's record and the
  // heads of the cells around (or, for a crossing, beyond) the particle; on day ahead_[2], the
  // neighbours' records and the partner's cell heads. Hints only: nothing here is written, so
  // trajectories are unchanged (stale nodes cost a wasted prefetch, events added later miss it).
  // The days hold about 2 events (elastic) or 0.85 (K = 10, 2D). Measured no faster: deeper
  // read-ahead, a fourth stage for the partner's neighbours (0.95-0.97 at N = 10^6), a fifth
  // for the lists' successors (docs/performance.md).
  static constexpr int kStages = 3;
  // (A record is one line; a sphere's next events and a disk's marks are lines apart.)
  void prefetch_record(int j) const { prefetch(&particles_[static_cast<std::size_t>(j)]); }
  void prefetch_events(int j) const {
    if constexpr (D == 3) prefetch(&events_[static_cast<std::size_t>(j)]);
  }
  void prefetch_neighbour(int j) const {
    prefetch_record(j);
    if constexpr (D == 2) prefetch(&marks_[static_cast<std::size_t>(j)]);
  }
  enum class Ahead { Record, Cells, Neighbours };
  template <Ahead S>
  void read_ahead_stage(const LadderQueue& q, int p, double key) {
    const auto& a = events(p);
    if constexpr (S == Ahead::Record) {
      prefetch_neighbour(p);
      prefetch_events(p);
      prefetch(q.stamp_address(p));
      prefetch(&label_[static_cast<std::size_t>(p)]);
      grid_.prefetch_place(p);
      if (poisson_) prefetch(&next_kick_[static_cast<std::size_t>(p)]);
      return;
    }
    const bool kick = poisson_ && key == next_kick_[static_cast<std::size_t>(p)];
    if (!kick && key == a.cross_time) {  // a crossing
      const int code = cross_code(p);
      if (code < 0) return;
      const int k = code / 2, dir = (code % 2) ? 1 : -1;
      if constexpr (S == Ahead::Cells) grid_.prefetch_move_heads(p, k, dir);
      if constexpr (S == Ahead::Neighbours) {
        grid_.prefetch_move_places(p, k, dir);
        // (A new neighbour that takes p as its partner is rescheduled: its stamp.)
        grid_.for_each_neighbour_after_move(p, k, dir, [&](int j) {
          prefetch_neighbour(j);
          prefetch(q.stamp_address(j));
          prefetch_events(j);
        });
      }
      return;
    }
    const int j = kick ? -1 : a.partner;
    const bool collision = j >= 0 && key == a.coll_time;
    if constexpr (S == Ahead::Cells) {
      grid_.prefetch_stencil_heads(p);
      if (collision) {
        prefetch_neighbour(j);
        prefetch(q.stamp_address(j));
        prefetch_events(j);
        prefetch(&label_[static_cast<std::size_t>(j)]);
        grid_.prefetch_place(j);
      }
    }
    if constexpr (S == Ahead::Neighbours) {
      grid_.for_each_neighbour(p, [&](int n) { prefetch_neighbour(n); });
      if (collision && count(j) == a.partner_count) grid_.prefetch_stencil_heads(j);
    }
  }
  template <Ahead S>
  void read_ahead_days(const LadderQueue& q, std::int64_t today) {
    constexpr int s = static_cast<int>(S);
    std::int64_t& day = ahead_day_[s];
    const std::int64_t last = today + ahead_[s];
    if (day > last) return;
    day = std::max(day, today);
    for (; day <= last; ++day)
      q.for_each_on_day(day, [&](int p, double key, bool live) {
        if (S == Ahead::Record || live) read_ahead_stage<S>(q, p, key);
      });
  }
  // (Out of line, and the loop tests the member: with a pointer to the ladder held in the loop
  // it measured 0.88 times as fast at N = 4096 in 2D, where it is null.)
  [[gnu::noinline]] void read_ahead() {
    const LadderQueue& q = *queue_.ladder();
    const std::int64_t today = q.today();
    read_ahead_days<Ahead::Record>(q, today);
    read_ahead_days<Ahead::Cells>(q, today);
    read_ahead_days<Ahead::Neighbours>(q, today);
  }

  void poisson_kick(int i, double t) {
    drift(i, t);
    const double amplitude = std::sqrt(cfg_.noise_strength_sq / cfg_.poisson_rate);
    Vec<D> dv;
    poisson_value_stream_.fill_normal(dv.data(), D, amplitude);
    Vec<D>& v = particles_[i].v;
    KickRecord<D> rec{elapsed_ + t, v.dot(dv) + 0.5 * dv.squaredNorm(), dv};
    v += dv;
    ++count(i);
    ++poisson_kicks_;
    if (poisson_kicks_ % static_cast<std::uint64_t>(size()) == 0) ++kicks_;
    next_kick_[i] = t + poisson_time_stream_.exponential() / cfg_.poisson_rate;
    for (auto* o : observers_) o->on_kick(rec);
    predict<true>(i, t, -1);
  }

  EngineConfig cfg_;
  CollisionPolicy<D>* policy_;
  // What an event and the neighbour loops read and write, in one record of exactly one cache
  // line (the engine's speed follows the cache lines it touches more than its instruction
  // count). For disks it holds the motion and the next events; for spheres the motion alone
  // fills it, with the counter and crossing direction that disks keep apart (Marks), and the
  // next events are a record of their own (events_): a neighbour's prediction reads one line,
  // where an 80-byte record of both spanned two, three times in four.
  // Event times are relative to the window start; kNever: none in this window.
  struct Events {
    double coll_time = kNever;        // the next collision...
    double cross_time = kNever;       // ...and cell crossing
    int partner = -1;                 // the predicted collision partner...
    std::uint32_t partner_count = 0;  // ...and its counter then (stale if it has changed)
  };
  // A particle's counter and crossing direction, together: an event reads both, and a
  // neighbour's prediction the counter. In a sphere's record; disks keep them apart (marks_:
  // in two arrays they were two lines).
  struct Marks {
    std::uint32_t count = 0;  // events so far (collisions and kicks), for lazy invalidation
    int cross_code = -1;      // the next crossing's direction: 2 k + (1 if in +k), -1: none in this window
  };
  struct alignas(64) Disk {
    Vec<D> x;             // position at the particle's clock
    Vec<D> v;             // velocity
    double clock = 0.0;   // the particle's local time
    Events next;
  };
  struct alignas(64) Sphere {
    Vec<D> x, v;
    double clock = 0.0;
    Marks marks;
  };
  using Particle = std::conditional_t<D == 2, Disk, Sphere>;
  static_assert(sizeof(Particle) == 64);
  // The next events of particle i (for disks in its record), its counter and crossing direction.
  Events& events(int i) {
    if constexpr (D == 2) return particles_[static_cast<std::size_t>(i)].next;
    else return events_[static_cast<std::size_t>(i)];
  }
  const Events& events(int i) const {
    if constexpr (D == 2) return particles_[static_cast<std::size_t>(i)].next;
    else return events_[static_cast<std::size_t>(i)];
  }
  std::uint32_t& count(int i) {
    if constexpr (D == 2) return marks_[static_cast<std::size_t>(i)].count;
    else return particles_[static_cast<std::size_t>(i)].marks.count;
  }
  std::uint32_t count(int i) const {
    if constexpr (D == 2) return marks_[static_cast<std::size_t>(i)].count;
    else return particles_[static_cast<std::size_t>(i)].marks.count;
  }
  int& cross_code(int i) {
    if constexpr (D == 2) return marks_[static_cast<std::size_t>(i)].cross_code;
    else return particles_[static_cast<std::size_t>(i)].marks.cross_code;
  }
  int cross_code(int i) const {
    if constexpr (D == 2) return marks_[static_cast<std::size_t>(i)].cross_code;
    else return particles_[static_cast<std::size_t>(i)].marks.cross_code;
  }

  // Particle N is the cell sweep's sentinel for an empty cell (CellGrid::for_each_pair): at
  // rest at a NaN position, so that every contact test with it fails (NaN compares false).
  // (x and v in label order, the particles in slot order.)
  static BigVector<Particle> to_particles(const std::vector<Vec<D>>& x, const std::vector<Vec<D>>& v,
                                          const std::vector<int>& label) {
    BigVector<Particle> out(x.size() + 1);
    for (std::size_t i = 0; i < x.size(); ++i) out[i].x = x[label[i]], out[i].v = v[label[i]];
    out.back().x = Vec<D>::Constant(std::numeric_limits<double>::quiet_NaN()), out.back().v = Vec<D>::Zero();
    return out;
  }
  // Contiguous copies for StateView in label order, rebuilt when asked for after a change.
  void refresh_views() const {
    if (!views_stale_) return;
    const auto n = static_cast<std::size_t>(size());
    pos_view_.resize(n);
    vel_view_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      pos_view_[label_[i]] = particles_[i].x;
      vel_view_[label_[i]] = particles_[i].v;
    }
    views_stale_ = false;
  }
  // Views of 4 MiB and more are freed once used (their pages go back to the system at once:
  // huge_pages.hpp), so that the engine holds them only during a sample or between windows, 2 D
  // doubles per particle less the rest of the time (mapping them again costs 0-1.5% at
  // N = 10^6, docs/performance.md). Smaller ones weigh little and are kept.
  void release_views() const {
    if (pos_view_.capacity() * sizeof(Vec<D>) < kKeptViewBytes) return;
    BigVector<Vec<D>>().swap(pos_view_);
    BigVector<Vec<D>>().swap(vel_view_);
    views_stale_ = true;
  }
  static constexpr std::size_t kKeptViewBytes = std::size_t{4} << 20;  // (huge-page arrays from here)
  // Labels 0..n-1 in slots 0..n-1, and the sentinel's (n) in slot n.
  static std::vector<int> identity_labels(std::size_t n) {
    std::vector<int> out(n + 1);
    for (std::size_t i = 0; i <= n; ++i) out[i] = static_cast<int>(i);
    return out;
  }
  // A per-particle array from slot order to label order, and back.
  template <class V>
  std::vector<typename V::value_type> to_labels(const V& by_slot) const {
    std::vector<typename V::value_type> out(by_slot.size());
    for (std::size_t i = 0; i < by_slot.size(); ++i) out[label_[i]] = by_slot[i];
    return out;
  }
  template <class T>
  BigVector<T> to_slots(const std::vector<T>& by_label) const {
    BigVector<T> out(by_label.size());
    for (std::size_t i = 0; i < by_label.size(); ++i) out[i] = by_label[label_[i]];
    return out;
  }

  // Renumbers the slots along a Morton curve of the particles' cells (ties by label, so the
  // order is a function of the state alone), between windows: every clock is 0 and no
  // prediction is kept, so only the per-particle arrays move; the cell lists are rebuilt in slot
  // order and the pair list's pairs from its (moved) origins. The arrays are permuted in place,
  // cycle by cycle (copies of them raised the peak memory by half at N = 10^6).
  void renumber() {
    const int n = size();
    const double inv_side = 1.0 / grid_.side();
    const int per_side = grid_.cells_per_side();
    BigVector<std::pair<std::uint64_t, int>> key(static_cast<std::size_t>(n));  // (BigVector: freed at once)
    for (int s = 0; s < n; ++s) {
      std::uint64_t code = 0;
      for (int k = 0; k < D; ++k) {
        const auto c = static_cast<std::uint64_t>(std::clamp(static_cast<int>(particles_[s].x[k] * inv_side), 0, per_side - 1));
        for (int b = 0; b < 64 / D; ++b) code |= ((c >> b) & 1u) << (D * b + k);
      }
      key[static_cast<std::size_t>(s)] = {code, s};
    }
    const auto by_curve = [&](const auto& a, const auto& b) {
      return a.first < b.first || (a.first == b.first && label_[a.second] < label_[b.second]);
    };
    std::sort(key.begin(), key.end(), by_curve);
    BigVector<int> from(static_cast<std::size_t>(n));  // new slot s holds old slot from[s]
    for (int s = 0; s < n; ++s) from[s] = key[s].second;
    key = {};
    std::vector<bool> done(static_cast<std::size_t>(n));
    const auto permute = [&](auto& v) {  // v[s] = old v[from[s]] for slots 0..n-1 (not the sentinel)
      std::fill(done.begin(), done.end(), false);
      for (int start = 0; start < n; ++start) {
        if (done[start]) continue;
        auto saved = v[start];
        for (int s = start;;) {
          done[s] = true;
          const int next = from[s];
          if (next == start) {
            v[s] = saved;
            break;
          }
          v[s] = v[next];
          s = next;
        }
      }
    };
    permute(particles_);
    if constexpr (D == 2) {
      permute(marks_);
    } else {
      permute(events_);
    }
    if (!next_kick_.empty()) permute(next_kick_);  // (Poisson kicks only)
    permute(label_);
    if (pair_list_.built()) {
      std::vector<Vec<D>> origins = pair_list_.origins();
      permute(origins);
      pair_list_.renumber(origins, box_);
    }
    grid_.build(n, [&](int i) -> const Vec<D>& { return particles_[i].x; });
    views_stale_ = true;
    sorted_at_ = collisions_;
    ++renumberings_;
  }
  std::vector<int> label_;  // label_[slot]; label_[n] = n (the sentinel)
  BigVector<Particle> particles_;
  mutable BigVector<Vec<D>> pos_view_, vel_view_;  // label order (refresh_views, sample_inside)
  mutable bool views_stale_ = true;
  BigVector<Marks> marks_;    // (disks; spheres: in the record)
  BigVector<Events> events_;  // (spheres; disks: in the record)
  BigVector<double> next_kick_;  // Poisson kicks only (kNever otherwise)
  CalendarQueue queue_;
  BigVector<Vec<D>> kick_buffer_;
  std::vector<Observer<D>*> observers_;
  CellGrid<D> grid_;
  PairList<D> pair_list_;
  std::vector<int> outliers_;  // this window's particles that the pair list cannot vouch for
  // A window prepared by the drift pass of the one before (drift_pass with Prepare): its length,
  // whether an outlier has gone far enough to force a list rebuild, and the particles that may
  // have an event in it (cell crossings, then the pairs that may touch; with repeats).
  static constexpr double kPrepareFlights = 120.0;  // prepared windows at sqrt(2) dt <= skin / this
  bool prepare_windows_ = false;
  bool prepared_ = false, far_outlier_ = false;
  double prepared_window_ = 0.0;
  std::vector<int> candidates_;
  // The displacement bound of prepared windows: no particle has moved further than
  // moved_bound_ - b since the bound was b (each window adds its length times the largest
  // speed in it: window_speed_, the largest at its start, or collision_speed2_, after a
  // collision). A test that finds no outlier, no cell crossing or no contact leaves a budget,
  // the bound at which its answer could change; until the bound plus the next window's
  // flights (next_bound_) reaches it, the test is skipped with the same answer. The skipped
  // tests would all have found nothing, so trajectories do not depend on the budgets, which
  // are kept for a chain of prepared windows only (budgets_valid_) and never checkpointed.
  static constexpr double kBudgetMargin = 1e-9;  // (sigma: far above the round-off of the bounds)
  double moved_bound_ = 0.0, next_bound_ = 0.0, window_speed_ = 0.0, collision_speed2_ = 0.0;
  bool budgets_valid_ = false;
  BigVector<double> outlier_budget_, cross_budget_;  // per slot
  std::vector<double> pair_budget_;                  // per listed pair
  std::vector<int> due_;                             // due_tests' indices
  // The indices k < n whose budget bound_next has reached (!(bound_next < budget[k])), ascending,
  // collected without a branch (collect_due, drift_kick.hpp): at K = 1000 a few per cent are
  // due, at random, and a branch on each index mispredicted on most of them.
  std::span<const int> due_tests(const double* budget, std::size_t n, double bound_next) {
    if (due_.size() < n + 16) due_.resize(n + 16);
    return {due_.data(), collect_due(budget, n, bound_next, due_.data())};
  }
  double box_, inv_box_;
  bool small_box_ = false;
  bool poisson_ = false;  // Poisson kicks: next_kick_ is read
  bool short_windows_ = false;  // synchronous kicks: most particles reach no cell wall in a window
  double window_ = 0.0;
  double time_to_kick_ = kNever, time_to_sample_ = kNever;
  double elapsed_ = 0.0, clock_error_ = 0.0;
  std::uint64_t collisions_ = 0, kicks_ = 0, poisson_kicks_ = 0, windows_ = 0, crossings_ = 0;
  BurstWatch burst_;
  std::uint64_t sort_every_ = 0;    // collisions between renumberings (0: never)
  std::uint64_t sorted_at_ = 0;     // collisions at the last renumbering
  std::uint64_t renumberings_ = 0;
  BulkNormalStream kick_stream_;  // the synchronous kicks: N * D deviates at a time
  RandomStream poisson_time_stream_, poisson_value_stream_;
  // The read-ahead (read_ahead; last: the members the event loop reads keep their places).
  bool read_ahead_ = false;
  std::array<int, kStages> ahead_{4, 3, 2};     // the stages' distances in fine days
  std::array<std::int64_t, kStages> ahead_day_{};  // the next fine day each stage reads
};

}  // namespace kickgas
