#pragma once
// The bridge engine: synchronous kicks at a cost that does not grow with K.
//
// As in the noise-path engine (noise_path_engine.hpp), particle i moves in a window of M = 2^m
// kicks as x_i(t) = a_i + u_i t + S_i(t), S_i the integral of its kicks' sum W_i, and a pair is
// tested against the chords of the paths, widened by bounds on the paths' distance from them,
// and refined in dyadic halves where the test fails. Here the kicks are not drawn one by one:
// each window draws every particle's summary (W and S at the window's end, jointly Gaussian;
// bridge_law.hpp), and a block's midpoint is drawn only when a pair test needs it, exactly, from
// its law given the block's ends (a Gaussian bridge), from a Philox block keyed by (window,
// vertex, particle) so that the path does not depend on the order of the tests. An unrefined
// block's bound on the distance from its chord holds with probability 1 - epsilon / (2 M_max)
// (a chi-square tail and a union over its vertices), so that a "no contact" is wrong with
// probability at most epsilon per test; the engine counts those tests (missed_contact_bound).
//
// The paths are the raw ones (every particle's own kicks): the mean kick is one common Galilean
// shift of all of them, which changes no relative motion and so no collision, and it is taken out
// at each window's end and in samples. Between window ends the observers see what the engine
// cannot know without drawing every particle's path: the kinetic energy advances by the kicks'
// mean (1/2) (N - 1) d s^2 each (exact at each window's end, where a kick record corrects it),
// and collision records carry the velocities less the conditional mean of the centre-of-mass
// drift. docs/architecture.md, "The bridge engine", has the design and these approximations.
//
// Window ends: a window that ends at a batch end (stop_at) discards the rest of its path, which
// is unbiased since the stop depends on the path before it alone; the next window starts with a
// single kick interval to come back to the kick times. A window whose excursions turn out too long
// is split into halves, and the second half (already drawn) is kept for the next window.
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "kickgas/bridge_law.hpp"
#include "kickgas/calendar_queue.hpp"
#include "kickgas/chord_sweep.hpp"
#include "kickgas/collision.hpp"
#include "kickgas/collision_policy.hpp"
#include "kickgas/engine.hpp"  // EngineConfig, DriveMode, InelasticCollapse, BurstWatch
#include "kickgas/kinematics.hpp"
#include "kickgas/observer.hpp"
#include "kickgas/pair_list.hpp"
#include "kickgas/path_window.hpp"
#include "kickgas/bulk_normals.hpp"
#include "kickgas/rng.hpp"
#include "kickgas/vec.hpp"

namespace kickgas {

template <int D>
class BridgeEngine : PathWindow<BridgeEngine<D>, D> {
  using Base = PathWindow<BridgeEngine<D>, D>;
  friend Base;
  using typename Base::Body;
  using typename Base::Pair;
  using Base::kMargin, Base::box_, Base::inv_box_, Base::body_, Base::u_, Base::levels_, Base::clock_, Base::vt_, Base::kicks_in_window_,
      Base::seg_, Base::end_time_, Base::counts_, Base::queue_, Base::pair_list_, Base::first_, Base::neighbour_,
      Base::fill_, Base::offer_collision, Base::predict;

 public:
  static constexpr int kMaxLevel = 12;
  // The pair list's skin in window excursions, and how far ahead on its chord (in windows) each
  // particle's origin is put at a build (fit_pair_list).
  static constexpr double kListSkinExcursions = 4.5, kOriginAhead = 1.5;
  static constexpr int kMaxWindowKicks = 1 << kMaxLevel;

  BridgeEngine(const EngineConfig& config, std::vector<Vec<D>> positions, std::vector<Vec<D>> velocities,
               const StreamKey& key, CollisionPolicy<D>* policy = nullptr)
      : Base(config.box_length),
        cfg_(config),
        policy_(policy),
        n_(static_cast<int>(positions.size())),
        x_(std::move(positions)),
        v_(std::move(velocities)),
        key_(key),
        summary_stream_(key, StreamPurpose::BridgeSummaries),
        refinement_stream_(key, StreamPurpose::BridgeRefinements) {
    if (cfg_.drive != DriveMode::Synchronous || !(cfg_.kick_interval > 0.0))
      throw std::invalid_argument("the bridge engine needs synchronous kicks (a kick interval > 0)");
    if (n_ < 2) throw std::invalid_argument("engine needs at least 2 particles");
    if (n_ >= (1 << 24)) throw std::invalid_argument("the bridge engine takes at most 2^24 - 1 particles");
    if (!(cfg_.bridge_epsilon > 0.0 && cfg_.bridge_epsilon <= 1e-3))
      throw std::invalid_argument("bridge engine: epsilon must be in (0, 1e-3], got " + std::to_string(cfg_.bridge_epsilon));
    max_skin_ = 0.25 * box_ - 1.0 - 1e-9;
    base_skin_ = std::min(cfg_.pair_list_skin > 0.0 ? cfg_.pair_list_skin : 0.5, max_skin_);
    if (!(base_skin_ > 0.05))
      throw std::invalid_argument("box side L = " + std::to_string(box_) +
                                  " sigma is too small for the bridge engine (need L > 4.2 sigma): raise N or lower phi");
    // A window's longest excursion is held below half of max(skin, 1 sigma) at volume fractions
    // of 0.2 and above, and below that in proportion to 0.2 / phi: the list's partners per
    // particle fall with the density, so longer windows (fewer per collision, each costing
    // O(N)) pay (docs/performance.md, "Bridge engine").
    const double volume_fraction = n_ * (D == 2 ? M_PI / 4.0 : M_PI / 6.0) / std::pow(box_, D);
    excursion_limit_ = 0.5 * std::max(base_skin_, 1.0) * std::max(1.0, 0.2 / volume_fraction);
    dt_ = cfg_.kick_interval;
    sigma_ = std::sqrt(cfg_.noise_strength_sq * cfg_.kick_interval);
    levels_table_ = bridge_levels(kMaxLevel, sigma_, dt_, D, 0.5 * cfg_.bridge_epsilon / kMaxWindowKicks);
    // The kinetic energy a kick adds on average: (1/2) d s^2 per particle, less the mean kick's share.
    kick_energy_ = 0.5 * D * sigma_ * sigma_ * (cfg_.subtract_mean_kick ? n_ - 1.0 : n_);
    time_to_kick_ = dt_;
    time_to_sample_ = cfg_.sample_interval > 0.0 ? cfg_.sample_interval + 0.5 * dt_ : kNever;
    counts_.assign(n_, 0);
    body_.resize(n_);
    u_.resize(n_);
    clock_.resize(n_);
    w_end_.resize(n_);
    s_end_.resize(n_);
    store_.set_particles(n_);
    queue_.reset(n_);
    track_exact_energy();
  }

  void add_observer(Observer<D>* obs) { observers_.push_back(obs); }
  void clear_observers() { observers_.clear(); }

  // Runs one window. It ends early, at a collision, once the engine has counted `stop_at`
  // collisions.
  void advance_window(std::uint64_t stop_at = std::numeric_limits<std::uint64_t>::max()) {
    begin_window();
    const double tolerance = 1e-9 * dt_;  // a sample this close after a kick is taken before it
    double end = end_time_;
    seg_ = 0;
    while (true) {
      const double kick_time = vt_[seg_ + 1];
      const double t = queue_.top_key();
      if (time_to_sample_ <= kick_time + tolerance && time_to_sample_ <= t) {
        sample_inside(std::min(time_to_sample_, kick_time));
        time_to_sample_ = (time_to_sample_ > kick_time ? kick_time : time_to_sample_) + cfg_.sample_interval;
        continue;
      }
      if (kick_time <= t) {
        emit_kick(seg_);
        if (++seg_ == kicks_in_window_) break;
        continue;
      }
      const int i = queue_.top();
      Body& b = body_[i];
      if (counts_[b.partner] != b.partner_count) {
        predict(i, -1, 0.0);  // the partner has collided since: this prediction is stale
        continue;
      }
      const int j = b.partner;
      const bool separating = collide(i, j, t);
      if (collisions_ >= stop_at) {
        end = t;
        break;
      }
      if (left_reach_) rebuild_inside(t, i, j, separating);
    }
    end_window(end);
  }

  int size() const { return n_; }
  double time() const { return elapsed_; }
  std::uint64_t collisions() const { return collisions_; }
  std::uint64_t kicks() const { return kicks_; }
  std::uint64_t windows() const { return windows_; }
  std::uint64_t cell_crossings() const { return 0; }  // (no cells)
  std::uint64_t pair_list_builds() const { return pair_list_.builds(); }
  std::uint64_t early_ends() const { return early_ends_; }
  std::uint64_t refinements() const { return refinements_; }
  // Pair tests whose "no contact" rests on a probabilistic bound, and the bound on the expected
  // number of contacts missed that follows (epsilon each).
  std::uint64_t probabilistic_tests() const { return probabilistic_tests_; }
  double missed_contact_bound() const { return cfg_.bridge_epsilon * static_cast<double>(probabilistic_tests_); }
  double pair_list_skin() const { return pair_list_.skin(); }
  double box_length() const { return box_; }
  int window_kicks() const { return window_kicks_; }
  StateView<D> state() const { return {elapsed_, box_, x_, v_}; }
  std::span<const Vec<D>> positions() const { return x_; }
  std::span<const Vec<D>> velocities() const { return v_; }
  std::size_t memory_bytes() const {
    return (x_.capacity() + v_.capacity() + u_.capacity() + w_end_.capacity() + s_end_.capacity() +
            pending_w_.capacity() + pending_s_.capacity() + origins_.capacity() + pos_view_.capacity() + vel_view_.capacity()) *
               sizeof(Vec<D>) +
           body_.capacity() * sizeof(Body) + store_.memory_bytes() +
           (counts_.capacity() + neighbour_.capacity() + first_.capacity()) * sizeof(int) +
           (clock_.capacity() + vt_.capacity()) * sizeof(double) + candidates_.capacity() * sizeof(std::uint32_t) +
           offered_.capacity() * sizeof(int) +
           queue_.memory_bytes() + pair_list_.memory_bytes();
  }

  // Everything needed to continue the run exactly, taken between windows.
  struct Snapshot {
    std::vector<Vec<D>> positions, velocities;
    double elapsed, clock_error, time_to_kick, time_to_sample, burst_start_time;
    std::uint64_t collisions, kicks, windows, early_ends, draws, probabilistic_tests, refinements;
    int burst_count, window_kicks;
    std::vector<int> burst_particles;
    BulkNormalStream::State summary_stream;
    std::vector<int> pending_kicks;           // the halves kept for the next windows (last: next)
    std::vector<Vec<D>> pending_w, pending_s;  // their summaries, N per half
    std::vector<Vec<D>> pair_list_origins;    // empty: no pair list built
    double pair_list_skin;
    template <class Self, class Visit>
    static void fields(Self& s, Visit&& f) {
      f(s.positions), f(s.velocities);
      f(s.elapsed), f(s.clock_error), f(s.time_to_kick), f(s.time_to_sample), f(s.burst_start_time);
      f(s.collisions), f(s.kicks), f(s.windows), f(s.early_ends), f(s.draws), f(s.probabilistic_tests), f(s.refinements);
      f(s.burst_count), f(s.window_kicks), f(s.burst_particles);
      f(s.summary_stream), f(s.pending_kicks), f(s.pending_w), f(s.pending_s);
      f(s.pair_list_origins), f(s.pair_list_skin);
    }
  };
  Snapshot snapshot() const {
    return {x_, v_, elapsed_, clock_error_, time_to_kick_, time_to_sample_, burst_.start_time, collisions_, kicks_,
            windows_, early_ends_, draws_, probabilistic_tests_, refinements_, burst_.count, window_kicks_,
            burst_.particles, summary_stream_.state(), pending_kicks_, pending_w_, pending_s_, pair_list_.origins(),
            pair_list_.skin()};
  }
  void restore(const Snapshot& s) {
    x_ = s.positions;
    v_ = s.velocities;
    elapsed_ = s.elapsed;
    clock_error_ = s.clock_error;
    time_to_kick_ = s.time_to_kick;
    time_to_sample_ = s.time_to_sample;
    burst_.start_time = s.burst_start_time;
    collisions_ = s.collisions;
    kicks_ = s.kicks;
    windows_ = s.windows;
    early_ends_ = s.early_ends;
    draws_ = s.draws;
    probabilistic_tests_ = s.probabilistic_tests;
    refinements_ = s.refinements;
    burst_.count = s.burst_count;
    window_kicks_ = s.window_kicks;
    burst_.particles = s.burst_particles;
    summary_stream_.restore(s.summary_stream);
    pending_kicks_ = s.pending_kicks;
    pending_w_ = s.pending_w;
    pending_s_ = s.pending_s;
    this->restore_pair_list(s.pair_list_origins, s.pair_list_skin, n_);
    track_exact_energy();
  }

 private:
  // A drawn vertex of a particle's path (0 < v < M): W and S there, and the bound of the block
  // it is the midpoint of (from its halves').
  struct Vertex {
    Vec<D> w, s;
    double dev = 0.0;
  };
  // The drawn vertices of the window, by (particle, vertex): open addressing with the key in the
  // slot (one cache line per lookup: the table outgrows the caches), cleared per window.
  // A bit per particle and vertex number modulo 64 says whether any such vertex is drawn, so that
  // most lookups of an undrawn vertex (the search asks for the bound of every half it tests)
  // end without touching the table.
  class VertexStore {
   public:
    void set_particles(int n) { drawn_.assign(static_cast<std::size_t>(n), 0); }
    // Starts loading the slot a new key's probe begins at (the table outgrows the caches: the
    // caller has other work to overlap with the miss).
    void prefetch(std::uint64_t key) const {
      if (!slots_.empty()) __builtin_prefetch(&slots_[hash(key)], 1);
    }
    Vertex* find(std::uint64_t key) {
      if (!((drawn_[key >> 13] >> (key & 63)) & 1u)) return nullptr;
      for (std::size_t h = hash(key);; h = (h + 1) & mask_) {
        if (slots_[h].key == key) return &slots_[h].vertex;
        if (slots_[h].key == kEmpty) return nullptr;
      }
    }
    Vertex& insert(std::uint64_t key) {
      if (2 * (used_.size() + 1) > slots_.size()) grow();
      std::size_t h = hash(key);
      while (slots_[h].key != kEmpty) h = (h + 1) & mask_;
      slots_[h].key = key;
      drawn_[key >> 13] |= std::uint64_t{1} << (key & 63);
      used_.push_back(static_cast<std::uint32_t>(h));
      return slots_[h].vertex;
    }
    void clear() {
      for (std::uint32_t h : used_) drawn_[slots_[h].key >> 13] = 0, slots_[h].key = kEmpty;
      used_.clear();
    }
    std::size_t memory_bytes() const {
      return slots_.capacity() * sizeof(Slot) + used_.capacity() * sizeof(std::uint32_t) + drawn_.capacity() * sizeof(std::uint64_t);
    }

   private:
    static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};
    struct alignas(64) Slot {
      std::uint64_t key = kEmpty;
      Vertex vertex;
    };
    std::size_t hash(std::uint64_t key) const { return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> shift_); }
    void grow() {
      const std::size_t size = std::max<std::size_t>(1024, 2 * slots_.size());
      std::vector<Slot> old(size);
      old.swap(slots_);
      mask_ = size - 1;
      shift_ = 64 - std::countr_zero(size);
      std::vector<std::uint32_t> old_used;
      old_used.swap(used_);
      for (std::uint32_t h : old_used) insert(old[h].key) = old[h].vertex;
    }
    std::vector<Slot> slots_;
    std::vector<std::uint32_t> used_;
    std::vector<std::uint64_t> drawn_;  // by particle: bit v % 64 set if a vertex v is in the table
    std::size_t mask_ = 0;
    int shift_ = 64;
  };


  std::uint64_t vertex_key(int i, int v) const { return (static_cast<std::uint64_t>(i) << 13) | static_cast<std::uint64_t>(v); }

  // ---- The window --------------------------------------------------------------------------

  void begin_window() {
    store_.clear();
    ++draws_;  // a new key space for the window's vertices
    int kicks = 0;
    bool aligned = true;
    if (!pending_kicks_.empty()) {  // the second half of a split window
      kicks = pending_kicks_.back();
      pending_kicks_.pop_back();
      const std::size_t at = pending_w_.size() - n_;
      std::copy(pending_w_.begin() + at, pending_w_.end(), w_end_.begin());
      std::copy(pending_s_.begin() + at, pending_s_.end(), s_end_.begin());
      pending_w_.resize(at);
      pending_s_.resize(at);
    } else if (time_to_kick_ < dt_ * (1.0 - 1e-9)) {  // after an early end: one interval to the next kick
      kicks = 1;
      aligned = false;
      draw_summaries(1);
    } else {
      kicks = window_kicks_;
      // A static sample inside the window would draw every particle's path at its time; ending
      // the window at the kick before it puts the sample in the next window's first interval,
      // where every path is known (W = S = 0).
      if (time_to_sample_ < kicks * dt_) {
        const double before = std::floor(time_to_sample_ / dt_);
        if (before >= 1.0) kicks = static_cast<int>(std::bit_floor(static_cast<unsigned>(before)));
      }
      draw_summaries(kicks);
    }
    set_window(kicks, aligned);
    // Excursions too long for the list (or for the box): the window's first half now, the
    // second kept. The path is the same; only the windows are shorter.
    bool split = false;
    while (kicks_in_window_ > 1 && (longest_excursion_ > excursion_limit_ || 2.0 * longest_excursion_ > max_skin_)) {
      split_window();
      split = true;
    }
    if (2.0 * longest_excursion_ > max_skin_)
      throw std::runtime_error("bridge engine (" + cfg_.label + "): one kick interval moves a particle more than L/8 = " +
                               std::to_string(box_ / 8) + " sigma; use the explicit engine (--engine explicit)");
    // The next fresh window's length, from what this one's excursions were.
    if (aligned) {
      if (split) window_kicks_ = kicks_in_window_;
      else if (kicks_in_window_ == window_kicks_ && window_kicks_ < kMaxWindowKicks && longest_excursion_ < 0.2 * excursion_limit_)
        window_kicks_ *= 2;
    }
    fit_pair_list();
    sweep_listed();  // (set_window has cleared every particle's prediction)
    // Only the particles the sweep offered a contact have an event in the window: they alone go
    // into an empty queue, in the same order as from all of them (calendar_queue.hpp).
    if (queue_.empty())
      queue_.rebuild_listed(offered_.data(), static_cast<int>(offered_.size()), [&](int i) { return body_[i].coll_time; }, end_time_);
    else
      queue_.rebuild(n_, [&](int i) { return body_[i].coll_time; }, end_time_);
    left_reach_ = false;
    ++windows_;
  }

  // Every particle's summary of a fresh window of `kicks` intervals (one: the interval to the
  // next kick, shorter than dt after an early end, whose kick comes at the window's end).
  void draw_summaries(int kicks) {
    const BridgeLevel& level = levels_table_[std::countr_zero(static_cast<unsigned>(kicks))];
    const auto& c = level.summary_root;
    normals_.resize(static_cast<std::size_t>(n_) * 2 * D);
    // In bulk, as the explicit engine's kicks (lane-wise: a third of the cost of RandomStream's).
    summary_stream_.fill_normal(normals_.data(), normals_.size(), 1.0);
    for (int i = 0; i < n_; ++i) {
      const double* z = normals_.data() + static_cast<std::size_t>(i) * 2 * D;
      for (int d = 0; d < D; ++d) {
        const double A = c[0] * z[2 * d], B = c[2] * z[2 * d] + c[3] * z[2 * d + 1];
        w_end_[i][d] = A;
        s_end_[i][d] = kicks == 1 ? 0.0 : dt_ * B;
      }
    }
  }

  // The window of `kicks` intervals from the summaries in w_end_, s_end_: times, paths' offsets,
  // root bounds and chords, the longest excursion, and whether every path stays in its reach
  // of the pair list (fit_pair_list); every particle's prediction cleared.
  void set_window(int kicks, bool aligned) {
    kicks_in_window_ = kicks;
    levels_ = std::countr_zero(static_cast<unsigned>(kicks));
    vt_.resize(kicks + 2);
    vt_[0] = 0.0;
    if (aligned) {
      for (int k = 1; k <= kicks; ++k) vt_[k] = k * dt_;
    } else {
      vt_[1] = time_to_kick_;
    }
    vt_[kicks + 1] = kNever;
    end_time_ = vt_[kicks];
    Vec<D> w_sum = Vec<D>::Zero(), s_sum = Vec<D>::Zero();
    double own = 0.0;
    bool in_reach = pair_list_.built();
    const double half_skin = 0.5 * pair_list_.skin();
    for (int i = 0; i < n_; ++i) {
      Body& b = body_[i];
      b.a = x_[i];
      b.coll_time = kNever;
      b.partner = -1;
      clock_[i] = 0.0;
      u_[i] = v_[i];
      b.root_dev = levels_ > 0 ? block_bound(levels_, Vec<D>::Zero(), Vec<D>::Zero(), w_end_[i], s_end_[i]) : 0.0;
      const Vec<D> displacement = u_[i] * end_time_ + s_end_[i];
      b.chord_velocity = displacement / end_time_;
      own = std::max(own, displacement.norm() + b.root_dev);
      w_sum += w_end_[i];
      s_sum += s_end_[i];
      if (in_reach) {  // (up to the first particle that may leave its reach)
        const Vec<D> from = minimum_image<D>(x_[i] - pair_list_.origins()[i], box_, inv_box_);
        const auto [now, later] = bridge_detail::square_roots(from.squaredNorm(), (from + displacement).squaredNorm());
        in_reach = std::max(now, later) + b.root_dev <= half_skin;
      }
    }
    longest_excursion_ = own;
    in_reach_ = in_reach;
    summary_w_sum_ = w_sum;
    summary_s_sum_ = s_sum;
    // The mean path's summary, for the conditional mean of the centre-of-mass drift.
    const double inv_n = 1.0 / n_;
    mean_a_ = w_sum * inv_n;
    mean_b_ = (kicks == 1 ? Vec<D>::Zero() : Vec<D>(s_sum * inv_n / dt_));
  }

  // Draws every particle's window midpoint, makes the first half the window and keeps the
  // second (its summaries relative to the midpoint) for the next.
  void split_window() {
    const int h = kicks_in_window_ / 2;
    const std::size_t at = pending_w_.size();
    pending_w_.resize(at + n_);
    pending_s_.resize(at + n_);
    for (int i = 0; i < n_; ++i) {
      const Vertex& m = vertex(i, h);
      pending_w_[at + i] = w_end_[i] - m.w;
      pending_s_[at + i] = s_end_[i] - m.s - (h * dt_) * m.w;
      w_end_[i] = m.w;
      s_end_[i] = m.s;
    }
    pending_kicks_.push_back(h);
    store_.clear();
    ++draws_;  // (a new key space for the halves' vertices)
    set_window(h, true);
  }

  // ---- The paths ---------------------------------------------------------------------------

  // W and S of particle i at vertex v (drawn, with the blocks above it, if not yet).
  struct VertexValue {
    Vec<D> w, s;
  };
  VertexValue value(int i, int v) {
    if (v == 0) return {Vec<D>::Zero(), Vec<D>::Zero()};
    if (v == kicks_in_window_) return {w_end_[i], s_end_[i]};
    const Vertex& x = vertex(i, v);
    return {x.w, x.s};
  }
  const Vertex& vertex(int i, int v) {
    if (Vertex* x = store_.find(vertex_key(i, v))) return *x;
    return reveal(i, v);
  }

  // Draws vertex v of particle i, the midpoint of its block at level l = ctz(v) + 1, given the
  // block's ends (the block's bound, from then on, is drawn_block_bound's; the bounds above are
  // not updated: each holds with the probability it had when it was set).
  const Vertex& reveal(int i, int v) {
    const int h = 1 << std::countr_zero(static_cast<unsigned>(v));
    double z[2 * D];
    deviates(i, v, z);
    const VertexValue lo = value(i, v - h), hi = value(i, v + h);
    return store_drawn(i, v, lo, hi, z);
  }
  // Vertex v of i's 2 d standard normals, keyed by (window, vertex, particle); its table slot is
  // prefetched, for the insertion that follows once the vertex is made.
  void deviates(int i, int v, double* z) {
    store_.prefetch(vertex_key(i, v));
    refinement_stream_.normals_at<2 * D>((draws_ & 0xfffffffull) << 36 | static_cast<std::uint64_t>(v) << 24 | static_cast<std::uint64_t>(i),
                                         z);
  }
  // Vertex v of i from its block's ends and its deviates z, stored.
  const Vertex& store_drawn(int i, int v, const VertexValue& lo, const VertexValue& hi, const double* z) {
    const BridgeLevel& level = levels_table_[std::countr_zero(static_cast<unsigned>(v)) + 1];
    Vertex x;
    for (int d = 0; d < D; ++d) {
      const auto [w, s] = bridge_midpoint(level, dt_, lo.w[d], lo.s[d], hi.w[d], hi.s[d], z[2 * d], z[2 * d + 1]);
      x.w[d] = w;
      x.s[d] = s;
    }
    x.dev = -1.0;  // (its block's bound, made when a test first asks for it: node_bound)
    Vertex& stored = store_.insert(vertex_key(i, v));
    stored = x;
    ++refinements_;
    return stored;
  }


  // The bound of particle i's block of level l that starts at vertex va (drawn midpoint or not),
  // given the block's ends lo and hi.
  double node_bound(int i, int l, int va, const VertexValue& lo, const VertexValue& hi) {
    if (l == 0) return 0.0;
    const int vm = va + (1 << (l - 1));
    if (Vertex* x = store_.find(vertex_key(i, vm))) {
      if (x->dev < 0.0) x->dev = drawn_block_bound(l, lo, *x, hi);
      return x->dev;
    }
    return block_bound(l, lo.w, lo.s, hi.w, hi.s);
  }
  // The bound of a block of level l whose midpoint x is drawn, given its ends: its halves' bounds
  // plus the midpoint's distance from the block's chord. It holds unless one of the halves' does,
  // whatever is drawn inside them later, so it is a function of the three vertices alone, made
  // once, when a test first needs it (most drawn midpoints' blocks are never tested again).
  double drawn_block_bound(int l, const VertexValue& lo, const Vertex& x, const VertexValue& hi) const {
    const double mid = (x.s - 0.5 * (lo.s + hi.s)).norm();
    return std::max(block_bound(l - 1, lo.w, lo.s, x.w, x.s), block_bound(l - 1, x.w, x.s, hi.w, hi.s)) + mid;
  }

  // The bound on an undrawn block's distance from its chord, from its ends (bridge_law.hpp).
  double block_bound(int l, const Vec<D>& wa, const Vec<D>& sa, const Vec<D>& wb, const Vec<D>& sb) const {
    return bridge_bound(levels_table_[l], wa, sa, wb, sb);
  }

  // ---- Pair tests --------------------------------------------------------------------------

  // The chord test, counting the "no contact" answers that rest on a probabilistic bound.
  bool chord_test(const Vec<D>& r, const Vec<D>& w, double span, double reach, int level) {
    if (chord_may_touch<D>(r, w, span, reach)) return true;
    return rejected(level);
  }
  // A "no contact" at a block of this level: one that rests on a bound if the level is 2 or more
  // (smaller blocks are exact). Returns false.
  bool rejected(int level) {
    if (level >= 2) ++probabilistic_tests_;
    return false;
  }

  // The pair list for the window: built again unless every path stays in its reach (set_window).
  // Its skin is 4.5 window excursions, and each particle's origin lies ahead on its window chord,
  // 1.5 windows on (x + 1.5 T (displacement / T)): a path that keeps its velocity then stays in
  // reach for about four windows, not three (the origins at the window's start and a skin of 6
  // excursions before; docs/performance.md, "Bridge engine"). A path that is a fraction a >= 1 of
  // its chord d behind its origin stays within a |d| + root_dev <= a e of it over the window (e the
  // longest excursion), so a <= (skin / 2) / e keeps this window's paths in reach.
  void fit_pair_list() {
    if (in_reach_) return;
    const double skin = std::min(std::max(base_skin_, kListSkinExcursions * longest_excursion_), max_skin_);
    pair_list_.set_skin(skin);
    const double ahead = std::min(kOriginAhead, 0.5 * skin / longest_excursion_) * end_time_;
    origins_.resize(n_);
    for (int p = 0; p < n_; ++p)
      origins_[p] = wrapped_into_box<D>(Vec<D>(x_[p] + body_[p].chord_velocity * ahead), box_, inv_box_);
    pair_list_.build(origins_, box_);
    this->build_neighbours(n_);
  }

  // The window-start sweep of the listed pairs (PathWindow::sweep) in two passes: the chord
  // test's cheap first stage for every pair, branch-free, keeping the few that pass; then the
  // whole test and the search for those, in the list's order. The same tests in the same order
  // (a pair the first stage rejects the whole test rejects), so the same contacts and the same
  // count of probabilistic tests; but the first pass has no call or unpredictable branch in it,
  // so the processor overlaps many pairs' chains of arithmetic.
  void sweep_listed() {
    offered_.clear();
    const auto& pairs = pair_list_.pairs();
    candidates_.resize(pairs.size());
    std::size_t kept = 0;
    if constexpr (D == 2) {  // (vectorised: chord_sweep.hpp, the same indices)
      static_assert(sizeof(Body) == 64 && offsetof(Body, chord_velocity) == 16 && offsetof(Body, root_dev) == 32);
      ChordSweep2D sweep;
      sweep.bodies = body_.data()->a.data();
      sweep.pairs = pairs.data()->data();
      sweep.count = pairs.size();
      sweep.box = box_, sweep.inv_box = inv_box_, sweep.span = end_time_, sweep.margin = kMargin;
      sweep.kept = candidates_.data();
      kept = sweep.run(sweep_kernel_);
    } else {
      for (std::size_t p = 0; p < pairs.size(); ++p) {
        const auto [first, second] = pairs[p];
        const int i = std::min(first, second), j = std::max(first, second);
        const Body& b = body_[i];
        const Body& c = body_[j];
        const Vec<D> r = minimum_image<D>(b.a - c.a, box_, inv_box_);
        const double reach = 1.0 + b.root_dev + c.root_dev + kMargin;
        const double gap = r.squaredNorm() - reach * reach, along = r.dot(b.chord_velocity - c.chord_velocity);
        candidates_[kept] = static_cast<std::uint32_t>(p);
        kept += static_cast<std::size_t>(chord_may_touch_first_stage(gap, along, end_time_));
      }
    }
    if (levels_ >= 2) probabilistic_tests_ += pairs.size() - kept;  // (as chord_test counts its rejections)
    for (std::size_t k = 0; k < kept; ++k) {
      const auto [first, second] = pairs[candidates_[k]];
      const int i = std::min(first, second), j = std::max(first, second);  // (see earliest_contact)
      const Body& b = body_[i];
      const Body& c = body_[j];
      const Vec<D> r0 = minimum_image<D>(b.a - c.a, box_, inv_box_);
      if (!chord_test(r0, b.chord_velocity - c.chord_velocity, end_time_, 1.0 + b.root_dev + c.root_dev + kMargin, levels_))
        continue;
      const double t = search(Pair{i, j, r0, u_[i] - u_[j], 0.0}, levels_, 0);
      if (t < end_time_) {
        offer_collision(i, j, t);
        offer_collision(j, i, t);
        offered_.push_back(i);
        offered_.push_back(j);
      }
    }
  }


  Vec<D> relative_at_vertex(const Pair& p, int k, const VertexValue& xi, const VertexValue& xj) const {
    return p.da + p.du * vt_[k] + (xi.s - xj.s);
  }
  // A block's end vertices in a pair test: both particles' values there and the relative
  // position (relative_at_vertex), handed down the search so that each is looked up once.
  struct BlockEnds {
    VertexValue ia, ja, ib, jb;
    Vec<D> ra, rb;
  };
  // The midpoint vm of a pair's block for both particles, given the block's ends e (so that no
  // end is looked up again); where both are to be drawn, both deviates' Philox blocks are made
  // together, so that their latencies overlap. The same vertices, stored in the same order, as
  // value(p.i, vm) then value(p.j, vm).
  std::pair<VertexValue, VertexValue> midpoints(const Pair& p, int vm, const BlockEnds& e) {
    VertexValue mi, mj;
    const Vertex* xi = store_.find(vertex_key(p.i, vm));
    const Vertex* xj = store_.find(vertex_key(p.j, vm));
    if (xi) mi = {xi->w, xi->s};  // (copies: an insertion below may move the table)
    if (xj) mj = {xj->w, xj->s};
    if (xi && xj) return {mi, mj};
    double zi[2 * D], zj[2 * D];
    if (!xi) deviates(p.i, vm, zi);
    if (!xj) deviates(p.j, vm, zj);
    if (!xi) {
      const Vertex& x = store_drawn(p.i, vm, e.ia, e.ib, zi);
      mi = {x.w, x.s};
    }
    if (!xj) {
      const Vertex& x = store_drawn(p.j, vm, e.ja, e.jb, zj);
      mj = {x.w, x.s};
    }
    return {mi, mj};
  }
  // The earliest contact in the whole window's block (level l = levels_, b = 0), whose chord
  // test has passed, or kNever.
  double search(const Pair& p, int l, int b) {
    const int va = b << l, vb = va + (1 << l);
    BlockEnds e{value(p.i, va), value(p.j, va), value(p.i, vb), value(p.j, vb), Vec<D>::Zero(), Vec<D>::Zero()};
    e.ra = relative_at_vertex(p, va, e.ia, e.ja);
    e.rb = relative_at_vertex(p, vb, e.ib, e.jb);
    return search(p, l, b, e);
  }
  // The same in block b of level l, from its ends e.
  double search(const Pair& p, int l, int b, const BlockEnds& e) {
    if (l == 0) {
      const int k = b;
      const double start = std::max(vt_[k], p.lo);
      const VertexValue& xi = e.ia;
      const VertexValue& xj = e.ja;
      const Vec<D> dr = p.da + p.du * start + (xi.s - xj.s) + (xi.w - xj.w) * (start - vt_[k]);
      const Vec<D> dv = p.du + (xi.w - xj.w);
      const double horizon = vt_[k + 1] - start;
      const double t = approaching_contact<D>(dr, dv, horizon);
      return t < horizon ? start + t : kNever;
    }
    // The two halves share their middle vertex: it is looked up once, and each half's ends
    // serve both its chord and its bounds.
    const int span = 1 << (l - 1), v0 = 2 * b * span, vm = v0 + span, v1 = vm + span;
    const bool first = vt_[vm] > p.lo;
    if (!first && !(vt_[v1] > p.lo)) return kNever;
    const auto [mid_i, mid_j] = midpoints(p, vm, e);
    BlockEnds half{e.ia, e.ja, mid_i, mid_j, e.ra, Vec<D>::Zero()};
    half.rb = relative_at_vertex(p, vm, half.ib, half.jb);
    // Half c (from va) of its ends h: whether its chord test passes.
    const auto passes = [&](const BlockEnds& h, int va, int vb) {
      // The chord in the half's own time, 0 at va and 1 at vb: no division unless the test
      // starts inside the half (at p.lo), which is rare.
      const Vec<D> d = h.rb - h.ra;
      Vec<D> r = h.ra;
      double rest = 1.0;
      if (p.lo > vt_[va]) {
        const double s0 = (p.lo - vt_[va]) / (vt_[vb] - vt_[va]);
        r += d * s0;
        rest = 1.0 - s0;
      }
      // The reach 1 + margin + both halves' bounds; they are made only if the chord misses
      // without them (Chord: the same answer as with the whole reach).
      Chord<D> chord(r, d, rest);
      double reach = 1.0 + kMargin;
      if (chord.touches(reach)) return true;
      reach += node_bound(p.i, l - 1, va, h.ia, h.ib);
      reach += node_bound(p.j, l - 1, va, h.ja, h.jb);
      return chord.touches(reach) || rejected(l - 1);
    };
    if (first && passes(half, v0, vm)) {
      const double t = search(p, l - 1, 2 * b, half);
      if (t < kNever) return t;
    }
    if (!(vt_[v1] > p.lo)) return kNever;
    half.ia = half.ib, half.ja = half.jb, half.ra = half.rb;
    half.ib = e.ib, half.jb = e.jb, half.rb = e.rb;
    if (!passes(half, vm, v1)) return kNever;
    return search(p, l - 1, 2 * b + 1, half);
  }

  Vec<D> s_at(int i, int k, double t) {
    const VertexValue x = value(i, k);
    return x.s + x.w * (t - vt_[k]);
  }
  Vec<D> position_at(int i, int k, double t) { return body_[i].a + u_[i] * t + s_at(i, k, t); }

  double earliest_contact(int first, int second, double lo) {
    const int i = std::min(first, second), j = std::max(first, second);
    const Body& p = body_[i];
    const Body& q = body_[j];
    const Vec<D> du = u_[i] - u_[j];
    // The image: the nearest one of the chords at lo (within the bounds of the paths, far below
    // L/4; the paths themselves are drawn only if the chord test passes).
    const Vec<D> w = p.chord_velocity - q.chord_velocity;
    const Vec<D> da = (p.a - q.a) - image_shift<D>(Vec<D>((p.a - q.a) + w * lo), box_, inv_box_);
    const double reach = 1.0 + p.root_dev + q.root_dev + kMargin;
    if (!chord_test(da + w * lo, w, end_time_ - lo, reach, levels_)) return kNever;
    return search(Pair{i, j, da, du, lo}, levels_, 0);
  }

  // The conditional mean of the centre-of-mass velocity's drift W-bar at vertex k, from the mean
  // path's summary (bridge_law.hpp: the kicks' mean given (A, B)).
  Vec<D> mean_drift(int k) const {
    if (kicks_in_window_ == 1) return Vec<D>::Zero();
    const BridgeLevel& level = levels_table_[levels_];
    const double n = level.n;
    const Vec<D> mu = (mean_b_ - level.wbar * mean_a_) / level.sww;
    return mean_a_ * (k / n) + mu * (0.5 * k * (n - k));
  }

  // Whether the pair separates (or slides) afterwards: then it is not tested again before the
  // next kick.
  bool collide(int i, int j, double t) {
    const int k = seg_;
    const Vec<D> xi = position_at(i, k, t), xj = position_at(j, k, t);
    const Vec<D> dr = minimum_image<D>(xi - xj, box_, inv_box_);
    // Velocities in the (estimated) centre-of-mass frame for the record; the rule sees only
    // their difference.
    const Vec<D> drift = cfg_.subtract_mean_kick ? mean_drift(k) : Vec<D>::Zero();
    Vec<D> vi = u_[i] + value(i, k).w - drift;
    Vec<D> vj = u_[j] + value(j, k).w - drift;
    const CollisionRecord<D> rec = collide_pair<D>(collisions_, elapsed_ + t, i, j, dr, vi, vj, cfg_.alpha, policy_);
    change_velocity(i, vi - rec.vi_before, t);
    change_velocity(j, vj - rec.vj_before, t);
    ++counts_[i];
    ++counts_[j];
    ++collisions_;
    tracked_energy_ -= rec.energy_loss();
    burst_.note(i, j, elapsed_ + t, cfg_);
    for (auto* o : observers_) o->on_collision(rec);
    const Vec<D> g = vi - vj;
    const bool separating = g.dot(rec.normal) >= -1e-10 * g.norm();
    const double next_kick = vt_[k + 1];
    clock_[i] = clock_[j] = t;
    if (left_reach_) return separating;  // (rebuild_inside predicts everything)
    predict(i, separating ? j : -1, next_kick);
    predict(j, separating ? i : -1, next_kick);
    return separating;
  }

  // A collision at t changes i's velocity by du: the path keeps x(t); the pair list is rebuilt
  // if the rest of the path may now leave its reach (its chord from t to the end, widened by
  // the bound).
  void change_velocity(int i, const Vec<D>& du, double t) {
    Body& b = body_[i];
    u_[i] += du;
    b.a -= du * t;
    b.chord_velocity += du;
    const Vec<D>& origin = pair_list_.origins()[i];
    const double half_skin = 0.5 * pair_list_.skin();
    const Vec<D> now = minimum_image<D>(b.a + b.chord_velocity * t - origin, box_, inv_box_);
    const Vec<D> later = now + b.chord_velocity * (end_time_ - t);
    if (std::max(now.norm(), later.norm()) + b.root_dev > half_skin) left_reach_ = true;
  }

  // A new pair list in the middle of the window, after the collision of i and j at t: each
  // particle's origin is the middle of its chord over the rest of the window, and the skin covers
  // the rest of every path; every prediction is made again from t.
  void rebuild_inside(double t, int i, int j, bool separating) {
    left_reach_ = false;
    origins_.resize(n_);
    double reach = 0.0;
    const double middle = 0.5 * (t + end_time_);
    for (int p = 0; p < n_; ++p) {
      const Body& b = body_[p];
      origins_[p] = wrapped_into_box<D>(Vec<D>(b.a + b.chord_velocity * middle), box_, inv_box_);
      reach = std::max(reach, 0.5 * b.chord_velocity.norm() * (end_time_ - t) + b.root_dev);
    }
    if (2.0 * reach > max_skin_)
      throw std::runtime_error("bridge engine (" + cfg_.label + "): a collision sent a particle beyond the box's reach in one window; use the explicit engine (--engine explicit)");
    pair_list_.set_skin(std::min(std::max(base_skin_, 3.0 * reach), max_skin_));
    pair_list_.build(origins_, box_);
    this->build_neighbours(n_);
    for (int p = 0; p < n_; ++p) clock_[p] = t;
    const double next_kick = vt_[seg_ + 1];
    for (int p = 0; p < n_; ++p) {
      if (p == i) predict(i, separating ? j : -1, next_kick);
      else if (p == j) predict(j, separating ? i : -1, next_kick);
      else predict(p, -1, 0.0);
    }
    queue_.rebuild(n_, [&](int q) { return body_[q].coll_time; }, end_time_);
  }

  void emit_kick(int k) {
    const KickRecord<D> rec{elapsed_ + vt_[k + 1], kick_energy_, Vec<D>::Zero()};
    ++kicks_;
    tracked_energy_ += kick_energy_;
    for (auto* o : observers_) o->on_kick(rec);
  }

  // The window ends at `end` (after seg_ kicks): every particle moves there, the mean kick's
  // common shift is taken out, and a kick record brings the observers' energy and momentum to
  // the exact values.
  void end_window(double end) {
    const int k = seg_;
    const double energy = tracked_energy_;
    const Vec<D> momentum = tracked_momentum_;
    state_at(end, x_, v_, &tracked_energy_, &tracked_momentum_);  // (as track_exact_energy)
    if (k < kicks_in_window_) {
      time_to_kick_ = vt_[k + 1] - end;
      pending_kicks_.clear();
      pending_w_.clear();
      pending_s_.clear();
      ++early_ends_;
    } else {
      time_to_kick_ = dt_;
    }
    const KickRecord<D> correction{elapsed_ + end, tracked_energy_ - energy, tracked_momentum_ - momentum};
    for (auto* o : observers_) o->on_kick(correction);
    time_to_sample_ -= end;
    advance_compensated(elapsed_, clock_error_, end);
  }

  void track_exact_energy() {
    tracked_energy_ = 0.0;
    tracked_momentum_ = Vec<D>::Zero();
    for (const auto& v : v_) {
      tracked_energy_ += 0.5 * v.squaredNorm();
      tracked_momentum_ += v;
    }
  }

  // Every particle at time t of the current segment (its path drawn there), with the mean kick's
  // common shift taken out and the positions wrapped into the box: the state at a window's end
  // and at a static sample; and if asked, the velocities' kinetic energy and momentum (summed
  // as track_exact_energy sums them).
  void state_at(double t, std::vector<Vec<D>>& x, std::vector<Vec<D>>& v, double* energy = nullptr,
                Vec<D>* momentum = nullptr) {
    const int k = seg_;
    x.resize(n_);
    v.resize(n_);
    const bool shift = cfg_.subtract_mean_kick;
    if (k == kicks_in_window_) {
      // The window's end (t = vt_[k]): every path at its summary, whose sums set_window took in
      // the same order (collisions change u and a, not W and S), so the means are known and one
      // pass does what the two below do, to the bit.
      const Vec<D> w_mean = summary_w_sum_ / n_, s_mean = summary_s_sum_ / n_;
      double e = 0.0;
      Vec<D> m = Vec<D>::Zero();
      for (int i = 0; i < n_; ++i) {
        const Vec<D> s = s_end_[i] + w_end_[i] * (t - vt_[k]);
        Vec<D> xi = body_[i].a + u_[i] * t + s, vi = u_[i] + w_end_[i];
        if (shift) xi -= s_mean, vi -= w_mean;
        x[i] = wrapped_into_box<D>(xi, box_, inv_box_);
        v[i] = vi;
        if (energy) e += 0.5 * vi.squaredNorm(), m += vi;
      }
      if (energy) *energy = e, *momentum = m;
      return;
    }
    Vec<D> w_sum = Vec<D>::Zero(), s_sum = Vec<D>::Zero();
    const auto move = [&](int i, const Vec<D>& w, const Vec<D>& s_k) {
      const Vec<D> s = s_k + w * (t - vt_[k]);
      x[i] = body_[i].a + u_[i] * t + s;
      v[i] = u_[i] + w;
      w_sum += w;
      s_sum += s;
    };
    for (int i = 0; i < n_; ++i) {
      const VertexValue p = value(i, k);
      move(i, p.w, p.s);
    }
    const Vec<D> w_mean = w_sum / n_, s_mean = s_sum / n_;
    double e = 0.0;
    Vec<D> m = Vec<D>::Zero();
    for (int i = 0; i < n_; ++i) {
      if (shift) x[i] -= s_mean, v[i] -= w_mean;
      x[i] = wrapped_into_box<D>(x[i], box_, inv_box_);
      if (energy) e += 0.5 * v[i].squaredNorm(), m += v[i];
    }
    if (energy) *energy = e, *momentum = m;
  }

  [[gnu::noinline]] void sample_inside(double t) {
    state_at(t, pos_view_, vel_view_);
    const StateView<D> view{elapsed_ + t, box_, pos_view_, vel_view_};
    for (auto* o : observers_) o->on_sample(view);
  }

  EngineConfig cfg_;
  CollisionPolicy<D>* policy_;
  int n_;
  double dt_ = 0.0, sigma_ = 0.0, kick_energy_ = 0.0;
  double base_skin_ = 0.5, max_skin_ = 0.0, excursion_limit_ = 0.5;
  std::vector<BridgeLevel> levels_table_;
  std::vector<Vec<D>> x_, v_;  // between windows
  StreamKey key_;
  BulkNormalStream summary_stream_;
  RandomStream refinement_stream_;  // (its key only: RandomStream::normals_at, by vertex)
  std::vector<double> normals_;
  // The window.
  std::vector<Vec<D>> w_end_, s_end_;
  std::vector<std::uint32_t> candidates_;  // the pairs sweep_listed's first pass keeps
  std::vector<int> offered_;                // the particles sweep_listed offered a contact (with repeats)
  ChordSweep2D::Kernel sweep_kernel_ = ChordSweep2D::best_kernel();  // (disks)
  VertexStore store_;
  Vec<D> mean_a_ = Vec<D>::Zero(), mean_b_ = Vec<D>::Zero();
  Vec<D> summary_w_sum_ = Vec<D>::Zero(), summary_s_sum_ = Vec<D>::Zero();  // set_window's sums of w_end_, s_end_
  int window_kicks_ = 1;
  double longest_excursion_ = 0.0;
  bool left_reach_ = false, in_reach_ = false;
  std::vector<int> pending_kicks_;
  std::vector<Vec<D>> pending_w_, pending_s_;
  std::vector<Vec<D>> origins_;
  std::vector<Vec<D>> pos_view_, vel_view_;
  std::vector<Observer<D>*> observers_;
  double tracked_energy_ = 0.0;
  Vec<D> tracked_momentum_ = Vec<D>::Zero();
  double time_to_kick_ = kNever, time_to_sample_ = kNever;
  double elapsed_ = 0.0, clock_error_ = 0.0;
  std::uint64_t collisions_ = 0, kicks_ = 0, windows_ = 0, early_ends_ = 0, draws_ = 0;
  std::uint64_t probabilistic_tests_ = 0, refinements_ = 0;
  BurstWatch burst_;
};

}  // namespace kickgas
