#pragma once
// The noise-path engine: synchronous kicks, handled a block of M kick intervals at a time.
//
// With synchronous kicks every dt, particle i moves as x_i(t) = a_i + u_i t + S_i(t), where
// W_i(t) is the sum of i's kicks up to t and S_i(t) its integral, piecewise linear between kicks.
// S_i is fixed by the random stream alone; collisions change only a_i and u_i. A window of this
// engine spans M = 2^m kicks (the explicit engine, engine.hpp, runs one window per kick): at its
// start the M kicks are drawn (the same deviates, in the same order, as the explicit engine
// draws them) and each particle's S_i is stored at the kick times, together with D_i(B), a
// bound on the distance of S_i from its chord over every dyadic block B of kick intervals.
// Two particles cannot touch in a block if their chords, with contact distance
// 1 + D_i(B) + D_j(B), do not touch; a pair that fails the test is refined in the two halves,
// down to single intervals, where the path is linear and the contact time is exact. A
// collision changes a_i and u_i (the path stays continuous); the kicks' energy records
// are summed at the window start and corrected for every collision before them.
//
// The candidate pairs come from a Verlet list (pair_list.hpp) whose skin covers the window's
// excursions: every particle stays within skin / 2 of its position at the build. The list is
// rebuilt at a window start when a particle would leave that range in the window, and a
// collision that sends a particle out of it ends the window there. Kick records, static samples
// and batch ends (stop_at) interleave with the collisions in time order, as in the explicit
// engine; a window that ends early (a batch end or the skin) rewinds the kick stream to the
// first kick it has not applied, so every window starts from the state a snapshot holds.
#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "kickgas/bulk_normals.hpp"
#include "kickgas/calendar_queue.hpp"
#include "kickgas/collision.hpp"
#include "kickgas/collision_policy.hpp"
#include "kickgas/engine.hpp"  // EngineConfig, DriveMode, InelasticCollapse
#include "kickgas/kinematics.hpp"
#include "kickgas/observer.hpp"
#include "kickgas/pair_list.hpp"
#include "kickgas/path_window.hpp"
#include "kickgas/rng.hpp"
#include "kickgas/vec.hpp"

namespace kickgas {

template <int D>
class NoisePathEngine : PathWindow<NoisePathEngine<D>, D> {
  using Base = PathWindow<NoisePathEngine<D>, D>;
  friend Base;
  using typename Base::Body;
  using typename Base::Pair;
  using Base::kMargin, Base::box_, Base::inv_box_, Base::body_, Base::u_, Base::levels_, Base::clock_, Base::vt_, Base::kicks_in_window_,
      Base::seg_, Base::end_time_, Base::counts_, Base::queue_, Base::pair_list_, Base::first_, Base::neighbour_,
      Base::fill_, Base::offer_collision, Base::predict, Base::sweep;

 public:
  // Kicks per window (a power of 2). Measured best at K = 1000 and 10000 (docs/performance.md).
  static constexpr int kDefaultBlockKicks = 32;

  NoisePathEngine(const EngineConfig& config, std::vector<Vec<D>> positions, std::vector<Vec<D>> velocities,
                  const StreamKey& key, CollisionPolicy<D>* policy = nullptr, int block_kicks = kDefaultBlockKicks)
      : Base(config.box_length),
        cfg_(config),
        policy_(policy),
        n_(static_cast<int>(positions.size())),
        block_kicks_(block_kicks),
        x_(std::move(positions)),
        v_(std::move(velocities)),
        kick_stream_(key, StreamPurpose::SynchronousKicks) {
    if (cfg_.drive != DriveMode::Synchronous || !(cfg_.kick_interval > 0.0))
      throw std::invalid_argument("the noise-path engine needs synchronous kicks (a kick interval > 0)");
    if (n_ < 2) throw std::invalid_argument("engine needs at least 2 particles");
    if (block_kicks_ < 1 || block_kicks_ > 1024 || (block_kicks_ & (block_kicks_ - 1)) != 0)
      throw std::invalid_argument("noise-path engine: kicks per window must be a power of 2 in [1, 1024], got " +
                                  std::to_string(block_kicks_));
    // A pair's nearest image must stay the same over a window: relative excursions below L/4.
    max_skin_ = 0.25 * box_ - 1.0 - 1e-9;
    base_skin_ = std::min(cfg_.pair_list_skin > 0.0 ? cfg_.pair_list_skin : 0.5, max_skin_);
    if (!(base_skin_ > 0.05))
      throw std::invalid_argument("box side L = " + std::to_string(box_) +
                                  " sigma is too small for the noise-path engine (need L > 4.2 sigma): raise N or lower phi");
    window_kicks_ = block_kicks_;
    dt_ = cfg_.kick_interval;
    amplitude_ = std::sqrt(cfg_.noise_strength_sq * cfg_.kick_interval);
    time_to_kick_ = dt_;
    // As in the explicit engine: samples midway between kicks (see Engine's constructor).
    time_to_sample_ = cfg_.sample_interval > 0.0 ? cfg_.sample_interval + 0.5 * dt_ : kNever;
    counts_.assign(n_, 0);
    body_.resize(n_);
    u_.resize(n_);
    clock_.resize(n_);
    kick_buffer_.resize(n_);
    queue_.reset(n_);
  }

  void add_observer(Observer<D>* obs) { observers_.push_back(obs); }
  void clear_observers() { observers_.clear(); }

  // Runs one window (up to M kicks). It ends early, at a collision, once the engine has counted
  // `stop_at` collisions, or when a collision sends a particle beyond the pair list's reach.
  void advance_window(std::uint64_t stop_at = std::numeric_limits<std::uint64_t>::max()) {
    begin_window();
    const double tolerance = 1e-9 * dt_;  // a sample this close after a kick is taken before it
    double end = end_time_;
    seg_ = 0;
    while (true) {
      const double kick_time = vt_[seg_ + 1];
      const double t = queue_.top_key();  // (infinite when empty)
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
      collide(i, b.partner, t);
      if (collisions_ >= stop_at || left_reach_) {
        end = t;
        break;
      }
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
  double pair_list_skin() const { return pair_list_.skin(); }
  double box_length() const { return box_; }
  int block_kicks() const { return block_kicks_; }
  // Between windows: the positions (in [0, L)) and velocities.
  StateView<D> state() const { return {elapsed_, box_, x_, v_}; }
  std::span<const Vec<D>> positions() const { return x_; }
  std::span<const Vec<D>> velocities() const { return v_; }
  std::size_t memory_bytes() const {
    return (x_.capacity() + v_.capacity() + u_.capacity() + kick_buffer_.capacity() + w_.capacity() + s_.capacity() +
            pos_view_.capacity() + vel_view_.capacity()) * sizeof(Vec<D>) +
           body_.capacity() * sizeof(Body) + dev_.capacity() * sizeof(double) +
           (counts_.capacity() + neighbour_.capacity() + first_.capacity()) * sizeof(int) +
           clock_.capacity() * sizeof(double) + queue_.memory_bytes() +
           pair_list_.memory_bytes();
  }

  // Everything needed to continue the run exactly, taken between windows.
  struct Snapshot {
    std::vector<Vec<D>> positions, velocities;
    double elapsed, clock_error, time_to_kick, time_to_sample, burst_start_time;
    std::uint64_t collisions, kicks, windows, early_ends;
    int burst_count, window_kicks;
    std::vector<int> burst_particles;
    BulkNormalStream::State kick_stream;
    std::vector<Vec<D>> pair_list_origins;  // empty: no pair list built
    double pair_list_skin;
    // Every field once, in the order checkpoints store them (write_snapshot in serialize.hpp).
    template <class Self, class Visit>
    static void fields(Self& s, Visit&& f) {
      f(s.positions), f(s.velocities);
      f(s.elapsed), f(s.clock_error), f(s.time_to_kick), f(s.time_to_sample), f(s.burst_start_time);
      f(s.collisions), f(s.kicks), f(s.windows), f(s.early_ends);
      f(s.burst_count), f(s.window_kicks), f(s.burst_particles);
      f(s.kick_stream), f(s.pair_list_origins), f(s.pair_list_skin);
    }
  };
  Snapshot snapshot() const {
    return {x_, v_, elapsed_, clock_error_, time_to_kick_, time_to_sample_, burst_.start_time, collisions_, kicks_,
            windows_, early_ends_, burst_.count, window_kicks_, burst_.particles, kick_stream_.state(), pair_list_.origins(),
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
    burst_.count = s.burst_count;
    window_kicks_ = std::min(s.window_kicks, block_kicks_);
    burst_.particles = s.burst_particles;
    kick_stream_.restore(s.kick_stream);
    this->restore_pair_list(s.pair_list_origins, s.pair_list_skin, n_);
  }

 private:
  // The block test (the drawn paths' bounds are exact: no test is probabilistic).
  static bool chord_test(const Vec<D>& r, const Vec<D>& w, double span, double reach, int /*level*/) {
    return chord_may_touch<D>(r, w, span, reach);
  }

  // Kick k of the window comes at vt_[k + 1]; segment k is [vt_[k], vt_[k + 1]], where particle
  // i's velocity is u_i + W_k(i). Rows of N: w_[k N + i] = W_k(i) (k = 0..M), s_[k N + i] =
  // S_i(vt_[k]), dev_ holds the bounds D_i(B) level by level (level l: M / 2^l blocks of 2^l
  // intervals, l = 1..m; level 0 is linear, D = 0).
  void begin_window() {
    // The window starts at the last window's length (doubled when its excursions left room):
    // at low K, drawing a long window only to halve it would multiply the cost of the kicks.
    int kicks = window_kicks_;
    while (true) {
      draw_kicks(kicks);
      build_deviation_bounds();
      if (fit_pair_list()) break;
      if (kicks == 1)
        throw std::runtime_error("noise-path engine (" + cfg_.label + "): one kick interval moves a particle more than L/8 = " +
                                 std::to_string(box_ / 8) + " sigma; use the explicit engine (--engine explicit)");
      kick_stream_.restore(stream_state_[0]);
      kicks /= 2;
    }
    window_kicks_ = kicks < block_kicks_ && longest_excursion_ < 0.2 * std::max(base_skin_, 1.0) ? 2 * kicks : kicks;
    for (int i = 0; i < n_; ++i) {
      Body& b = body_[i];
      b.coll_time = kNever;
      b.partner = -1;
      clock_[i] = 0.0;
    }
    sweep();
    queue_.rebuild(n_, [&](int i) { return body_[i].coll_time; }, end_time_);
    left_reach_ = false;
    ++windows_;
  }

  // Draws the window's kicks into the rows of w_ and s_, with their energy and momentum records.
  void draw_kicks(int kicks) {
    kicks_in_window_ = kicks;
    levels_ = std::countr_zero(static_cast<unsigned>(kicks));
    const std::size_t n = static_cast<std::size_t>(n_);
    vt_.resize(kicks + 2);
    vt_[0] = 0.0;
    for (int k = 0; k < kicks; ++k) vt_[k + 1] = time_to_kick_ + k * dt_;
    vt_[kicks + 1] = kNever;  // (no kick after the last: the loop reads it as "none")
    end_time_ = vt_[kicks];
    w_.resize((kicks + 1) * n);
    s_.resize((kicks + 1) * n);
    kick_energy_.assign(kicks, 0.0);
    kick_momentum_.assign(kicks, Vec<D>::Zero());
    stream_state_.resize(kicks + 1);
    for (int i = 0; i < n_; ++i) {
      body_[i].a = x_[i];
      u_[i] = v_[i];
      w_[i] = Vec<D>::Zero();
      s_[i] = Vec<D>::Zero();
    }
    static_assert(sizeof(Vec<D>) == D * sizeof(double), "the rows are read as N * D doubles");
    const double* const u = u_.data()->data();
    const double* const kick = kick_buffer_.data()->data();
    for (int k = 0; k < kicks; ++k) {
      stream_state_[k] = kick_stream_.state();
      kick_stream_.fill_normal(kick_buffer_.data()->data(), n * D, amplitude_);
      // Sums in two independent parts (even and odd particles), kept in registers: one chain of
      // additions would set the loop's pace.
      std::array<double, D> sum0{}, sum1{};
      std::size_t i = 0;
      for (; i + 1 < n; i += 2)
        for (int d = 0; d < D; ++d) sum0[d] += kick[i * D + d], sum1[d] += kick[(i + 1) * D + d];
      if (i < n)
        for (int d = 0; d < D; ++d) sum0[d] += kick[i * D + d];
      std::array<double, D> mean{};
      if (cfg_.subtract_mean_kick)
        for (int d = 0; d < D; ++d) mean[d] = (sum0[d] + sum1[d]) / n_;
      const double length = vt_[k + 1] - vt_[k];
      const double* const wk = w_.data()[k * n].data();
      const double* const sk = s_.data()[k * n].data();
      double* const wnext = w_.data()[(k + 1) * n].data();
      double* const snext = s_.data()[(k + 1) * n].data();
      std::array<double, D> energy0{}, energy1{}, momentum0{}, momentum1{};
      const auto step = [&](std::size_t p, std::array<double, D>& energy, std::array<double, D>& momentum) {
        for (int d = 0; d < D; ++d) {
          const std::size_t q = p * D + d;
          const double dv = kick[q] - mean[d];
          energy[d] += (u[q] + wk[q]) * dv + 0.5 * dv * dv;
          momentum[d] += dv;
          wnext[q] = wk[q] + dv;
          snext[q] = sk[q] + wk[q] * length;
        }
      };
      for (i = 0; i + 1 < n; i += 2) step(i, energy0, momentum0), step(i + 1, energy1, momentum1);
      if (i < n) step(i, energy0, momentum0);
      double e = 0.0;
      for (int d = 0; d < D; ++d) e += energy0[d] + energy1[d];
      kick_energy_[k] = e;
      for (int d = 0; d < D; ++d) kick_momentum_[k][d] = momentum0[d] + momentum1[d];
    }
    stream_state_[kicks] = kick_stream_.state();
  }

  // Sets each particle's chord over the window and checks the excursions against the pair
  // list, rebuilding it if needed. A path stays within D_i(window) of its chord, and a chord's
  // distance from a point is largest at an end, so the reach from the list's origin o is at
  // most max(|x(0) - o|, |x(T) - o|) + D_i. False if the excursions are too long (the caller
  // halves the window).
  bool fit_pair_list() {
    const bool listed = pair_list_.built();
    // Windows whose excursions reach beyond half the larger of the skin and 1 sigma are halved
    // (at low K): the list's pairs grow as (1 + skin)^d, its sweep comes once per window.
    const double own_limit = 0.5 * std::max(base_skin_, 1.0);
    double reach = 0.0, own = 0.0;
    const Vec<D>* const end_row = s_.data() + row(kicks_in_window_, 0);
    const double* const root = levels_ > 0 ? dev_.data() + dev_row(levels_, 0) : nullptr;
    for (int i = 0; i < n_; ++i) {
      Body& b = body_[i];
      const Vec<D> displacement = u_[i] * end_time_ + end_row[i];
      b.chord_velocity = displacement / end_time_;
      b.root_dev = root ? root[i] : 0.0;
      own = std::max(own, displacement.norm() + b.root_dev);
      if (listed) {
        const Vec<D> from = minimum_image<D>(x_[i] - pair_list_.origins()[i], box_, inv_box_);
        reach = std::max(reach, std::max(from.norm(), (from + displacement).norm()) + b.root_dev);
      }
    }
    longest_excursion_ = own;
    if (own > own_limit && kicks_in_window_ > 1) return false;
    if (listed && reach <= 0.5 * pair_list_.skin()) return true;
    // A new list from the positions now, with a skin of six times the longest excursion: it
    // lasts about two windows, and a collision rarely sends a particle beyond it.
    if (2.0 * own > max_skin_) return false;
    pair_list_.set_skin(std::min(std::max(base_skin_, 6.0 * own), max_skin_));
    pair_list_.build(x_, box_);
    this->build_neighbours(n_);
    return true;
  }

  // D_i(B) for every dyadic block, bottom up: the distance from the parent's chord is at most
  // the distance from a child's chord plus the distance between the two chords, whose largest
  // value is at the middle vertex.
  void build_deviation_bounds() {
    const std::size_t n = static_cast<std::size_t>(n_);
    dev_.resize(kicks_in_window_ > 1 ? (kicks_in_window_ - 1) * n : 0);
    for (int l = 1; l <= levels_; ++l) {
      const int blocks = kicks_in_window_ >> l, span = 1 << l;
      for (int b = 0; b < blocks; ++b) {
        const int va = b * span, vb = va + span, vc = va + span / 2;
        const double f = (vt_[vc] - vt_[va]) / (vt_[vb] - vt_[va]);
        const double* const sa = s_.data()[va * n].data();
        const double* const sb = s_.data()[vb * n].data();
        const double* const sc = s_.data()[vc * n].data();
        double* const out = dev_.data() + dev_row(l, b);
        const double* const left = l > 1 ? dev_.data() + dev_row(l - 1, 2 * b) : nullptr;
        const double* const right = l > 1 ? dev_.data() + dev_row(l - 1, 2 * b + 1) : nullptr;
        for (std::size_t i = 0; i < n; ++i) {
          double mid2 = 0.0;
          for (int d = 0; d < D; ++d) {
            const std::size_t q = i * D + d;
            const double e = sc[q] - sa[q] - f * (sb[q] - sa[q]);
            mid2 += e * e;
          }
          out[i] = (l > 1 ? std::max(left[i], right[i]) : 0.0) + std::sqrt(mid2);
        }
      }
    }
  }
  std::size_t row(int k, int i) const { return static_cast<std::size_t>(k) * n_ + i; }
  // The first element of block b's row at level l >= 1.
  std::size_t dev_row(int l, int b) const {
    std::size_t offset = 0;
    for (int k = 1; k < l; ++k) offset += kicks_in_window_ >> k;
    return (offset + b) * static_cast<std::size_t>(n_);
  }
  Vec<D> relative_at_vertex(const Pair& p, int k) const {
    return p.da + p.du * vt_[k] + (s_[row(k, p.i)] - s_[row(k, p.j)]);
  }
  // The earliest contact in block b of level l (whose chord test has passed), or kNever.
  double search(const Pair& p, int l, int b) const {
    if (l == 0) {
      const int k = b;
      const double start = std::max(vt_[k], p.lo);
      const Vec<D> wi = w_[row(k, p.i)], wj = w_[row(k, p.j)];
      const Vec<D> dr = p.da + p.du * start + (s_[row(k, p.i)] - s_[row(k, p.j)]) + (wi - wj) * (start - vt_[k]);
      const Vec<D> dv = p.du + (wi - wj);
      const double horizon = vt_[k + 1] - start;
      const double t = approaching_contact<D>(dr, dv, horizon);
      return t < horizon ? start + t : kNever;
    }
    for (int c = 2 * b; c <= 2 * b + 1; ++c) {
      const int span = 1 << (l - 1), va = c * span, vb = va + span;
      if (vt_[vb] <= p.lo) continue;
      const Vec<D> ra = relative_at_vertex(p, va), rb = relative_at_vertex(p, vb);
      const Vec<D> w = (rb - ra) / (vt_[vb] - vt_[va]);
      const double start = std::max(vt_[va], p.lo);
      double reach = 1.0 + kMargin;
      if (l > 1) reach += dev_[dev_row(l - 1, c) + p.i] + dev_[dev_row(l - 1, c) + p.j];
      if (!chord_may_touch<D>(ra + w * (start - vt_[va]), w, vt_[vb] - start, reach)) continue;
      const double t = search(p, l - 1, c);
      if (t < kNever) return t;
    }
    return kNever;
  }

  // Particle i's path at time t of segment k (the current one).
  Vec<D> s_at(int i, int k, double t) const { return s_[row(k, i)] + w_[row(k, i)] * (t - vt_[k]); }
  Vec<D> position_at(int i, int k, double t) const { return body_[i].a + u_[i] * t + s_at(i, k, t); }

  // The earliest contact of i and j after lo, or kNever. Always computed from the lower index,
  // so that both particles of a pair get the same time to the last bit (ties between them then
  // go to the lower index, as in the explicit engine).
  double earliest_contact(int first, int second, double lo) const {
    const int i = std::min(first, second), j = std::max(first, second);
    const Body& p = body_[i];
    const Body& q = body_[j];
    const Vec<D> du = u_[i] - u_[j];
    // The image: the nearest one at lo (the pair stays within L/4 of it over the window).
    const int k = segment_of(lo);
    const Vec<D> now = (p.a - q.a) + du * lo + (s_at(i, k, lo) - s_at(j, k, lo));
    const Vec<D> da = (p.a - q.a) - image_shift<D>(now, box_, inv_box_);
    const double reach = 1.0 + p.root_dev + q.root_dev + kMargin;
    const Vec<D> w = p.chord_velocity - q.chord_velocity;
    if (!chord_may_touch<D>(da + w * lo, w, end_time_ - lo, reach)) return kNever;
    return search(Pair{i, j, da, du, lo}, levels_, 0);
  }
  // The segment that holds time t: the current one, or (for a skipped partner) a later start.
  int segment_of(double t) const {
    int k = seg_;
    while (k + 1 < kicks_in_window_ && vt_[k + 1] <= t) ++k;
    return k;
  }

  void collide(int i, int j, double t) {
    const int k = seg_;
    const Vec<D> xi = position_at(i, k, t), xj = position_at(j, k, t);
    const Vec<D> dr = minimum_image<D>(xi - xj, box_, inv_box_);
    Vec<D> vi = u_[i] + w_[row(k, i)];
    Vec<D> vj = u_[j] + w_[row(k, j)];
    const CollisionRecord<D> rec = collide_pair<D>(collisions_, elapsed_ + t, i, j, dr, vi, vj, cfg_.alpha, policy_);
    const Vec<D>& normal = rec.normal;
    change_velocity(i, vi - rec.vi_before, t, k);
    change_velocity(j, vj - rec.vj_before, t, k);
    ++counts_[i];
    ++counts_[j];
    ++collisions_;
    burst_.note(i, j, elapsed_ + t, cfg_);
    for (auto* o : observers_) o->on_collision(rec);
    // As in Engine: a separating (or sliding) pair is not tested again until the next kick.
    const Vec<D> g = vi - vj;
    const bool separating = g.dot(normal) >= -1e-10 * g.norm();
    const double next_kick = vt_[k + 1];
    clock_[i] = clock_[j] = t;
    predict(i, separating ? j : -1, next_kick);
    predict(j, separating ? i : -1, next_kick);
  }

  // A collision at t (segment k) changes i's velocity by du: the path keeps x(t) (a -= du t),
  // the chord velocity follows, the later kicks' energy records gain du . dv_k, and the window
  // ends here if i would now leave the pair list's reach.
  void change_velocity(int i, const Vec<D>& du, double t, int k) {
    Body& b = body_[i];
    u_[i] += du;
    b.a -= du * t;
    b.chord_velocity += du;
    for (int q = k; q < kicks_in_window_; ++q) kick_energy_[q] += du.dot(w_[row(q + 1, i)] - w_[row(q, i)]);
    const Vec<D>& origin = pair_list_.origins()[i];
    const double half_skin2 = 0.25 * pair_list_.skin() * pair_list_.skin();
    for (int q = k + 1; q <= kicks_in_window_; ++q) {
      const Vec<D> x = b.a + u_[i] * vt_[q] + s_[row(q, i)];
      if (minimum_image<D>(x - origin, box_, inv_box_).squaredNorm() > half_skin2) {
        left_reach_ = true;
        return;
      }
    }
  }

  void emit_kick(int k) {
    const KickRecord<D> rec{elapsed_ + vt_[k + 1], kick_energy_[k], kick_momentum_[k]};
    ++kicks_;
    for (auto* o : observers_) o->on_kick(rec);
  }

  // The window ends at `end`, after seg_ kicks: every particle moves there and is wrapped into
  // the box; a window that ends before its last kick rewinds the kick stream to the first kick
  // not applied.
  void end_window(double end) {
    const int k = seg_;
    for (int i = 0; i < n_; ++i) {
      const Vec<D> x = wrapped_into_box<D>(
          k == kicks_in_window_ ? Vec<D>(body_[i].a + u_[i] * end + s_[row(k, i)]) : position_at(i, k, end), box_,
          inv_box_);
      x_[i] = x;
      v_[i] = u_[i] + w_[row(k, i)];
    }
    if (k < kicks_in_window_) {
      kick_stream_.restore(stream_state_[k]);
      time_to_kick_ = vt_[k + 1] - end;
      ++early_ends_;
    } else {
      time_to_kick_ = dt_;
    }
    time_to_sample_ -= end;
    advance_compensated(elapsed_, clock_error_, end);
  }

  // A static sample at time t of the current segment, from the paths.
  [[gnu::noinline]] void sample_inside(double t) {
    const auto n = static_cast<std::size_t>(n_);
    pos_view_.resize(n);
    vel_view_.resize(n);
    const int k = seg_;
    for (int i = 0; i < n_; ++i) {
      const Vec<D> x = wrapped_into_box<D>(position_at(i, k, t), box_, inv_box_);
      pos_view_[i] = x;
      vel_view_[i] = u_[i] + w_[row(k, i)];
    }
    const StateView<D> view{elapsed_ + t, box_, pos_view_, vel_view_};
    for (auto* o : observers_) o->on_sample(view);
  }

  EngineConfig cfg_;
  CollisionPolicy<D>* policy_;
  int n_;
  int block_kicks_;
  double dt_ = 0.0, amplitude_ = 0.0;
  double base_skin_ = 0.5, max_skin_ = 0.0;
  // Between windows: the state.
  std::vector<Vec<D>> x_, v_;
  // In a window: the paths, the kicks' rows and records.
  std::vector<Vec<D>> w_, s_;
  std::vector<double> dev_;
  std::vector<double> kick_energy_;
  std::vector<Vec<D>> kick_momentum_;
  std::vector<BulkNormalStream::State> stream_state_;  // before kick k of the window
  std::vector<Vec<D>> kick_buffer_;
  int window_kicks_ = 0;            // the next window's first try (a snapshot keeps it)
  double longest_excursion_ = 0.0;  // this window's, over all particles
  bool left_reach_ = false;
  mutable std::vector<Vec<D>> pos_view_, vel_view_;
  std::vector<Observer<D>*> observers_;
  double time_to_kick_ = kNever, time_to_sample_ = kNever;
  double elapsed_ = 0.0, clock_error_ = 0.0;
  std::uint64_t collisions_ = 0, kicks_ = 0, windows_ = 0, early_ends_ = 0;
  BurstWatch burst_;
  BulkNormalStream kick_stream_;  // the explicit engine's kicks (same seed: same kicks)
};

}  // namespace kickgas
