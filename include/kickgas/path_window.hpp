#pragma once
// What the two kick-path engines share (noise_path_engine.hpp: the kicks drawn; bridge_engine.hpp:
// the paths drawn by block summaries): per particle the path's offset and chord and its next
// collision, the window's kick times, the Verlet list as neighbour rows, the window-start sweep
// and the prediction of a particle's next collision from its pair tests (the engine's
// chord_test, search and earliest_contact).
#include <algorithm>
#include <cstdint>
#include <vector>

#include "kickgas/calendar_queue.hpp"
#include "kickgas/collision.hpp"  // kNever
#include "kickgas/kinematics.hpp"
#include "kickgas/pair_list.hpp"
#include "kickgas/vec.hpp"

namespace kickgas {

template <class Engine, int D>
class PathWindow {
 protected:
  explicit PathWindow(double box) : box_(box), inv_box_(1.0 / box) {}

  // Contact distances get this margin in the block tests, so that round-off in the chords
  // (positions of order L, compared to 1e-16 L) can never hide a contact that the exact leaf
  // test would find.
  static constexpr double kMargin = 1e-9;

  // A pair's relative path from time lo on: r(t) = da + du t + S_i(t) - S_j(t) (da with the
  // pair's nearest image at lo).
  struct Pair {
    int i, j;
    Vec<D> da, du;
    double lo;
  };
  // Per particle, what the pair tests read: the path's offset a (x = a + u t + S(t)), the chord
  // velocity over the window, (x(T) - x(0)) / T, and the bound on the distance from the chord
  // over the whole window; and its next collision (partner and the partner's counter then).
  struct alignas(D == 2 ? 64 : 8) Body {
    Vec<D> a;
    Vec<D> chord_velocity;
    double root_dev = 0.0;
    double coll_time = kNever;
    int partner = -1;
    std::uint32_t partner_count = 0;
  };

  // A snapshot's pair list (empty origins: none built) and the neighbour lists from it.
  void restore_pair_list(const std::vector<Vec<D>>& origins, double skin, int n) {
    if (origins.empty()) {
      pair_list_.clear();
      return;
    }
    pair_list_.set_skin(skin);
    pair_list_.build(origins, box_);
    build_neighbours(n);
  }

  // Per-particle neighbour lists (compressed rows) from the pair list.
  void build_neighbours(int n) {
    first_.assign(n + 1, 0);
    for (const auto& [i, j] : pair_list_.pairs()) ++first_[i + 1], ++first_[j + 1];
    for (int i = 0; i < n; ++i) first_[i + 1] += first_[i];
    neighbour_.resize(first_[n]);
    fill_.assign(first_.begin(), first_.end() - 1);
    for (const auto& [i, j] : pair_list_.pairs()) neighbour_[fill_[i]++] = j, neighbour_[fill_[j]++] = i;
  }

  // Every listed pair from the window start: the whole-window chord test (the contact distance
  // widened by both paths' bounds), refined where it fails.
  void sweep() {
    Engine& engine = static_cast<Engine&>(*this);
    for (const auto& [first, second] : pair_list_.pairs()) {
      const int i = std::min(first, second), j = std::max(first, second);  // (see earliest_contact)
      const Body& p = body_[i];
      const Body& q = body_[j];
      const Vec<D> r0 = minimum_image<D>(p.a - q.a, box_, inv_box_);
      const double reach = 1.0 + p.root_dev + q.root_dev + kMargin;
      if (!engine.chord_test(r0, p.chord_velocity - q.chord_velocity, end_time_, reach, levels_)) continue;
      const double t = engine.search(Pair{i, j, r0, u_[i] - u_[j], 0.0}, levels_, 0);
      if (t < end_time_) {
        offer_collision(i, j, t);
        offer_collision(j, i, t);
      }
    }
  }

  void offer_collision(int i, int j, double t) {
    // Ties go to the lower partner index, so the choice never depends on the scan order.
    Body& b = body_[i];
    if (t < b.coll_time || (t == b.coll_time && j < b.partner)) {
      b.coll_time = t;
      b.partner = j;
      b.partner_count = counts_[j];
    }
  }

  // Re-predicts i's next collision with every neighbour j, from the later of the current
  // segment's start and the two particles' last collisions: a function of the pair's state and
  // the segment alone, never of when or why the prediction is made (as in the explicit engine,
  // which predicts from every window start), so both particles of a pair get the same time to
  // the last bit. `skip` (the partner i has just left) only from `skip_from` on, the next kick.
  // A contact after the next kick is offered to the partner too, as the explicit engine's sweep
  // at that kick offers it to both: then the pair's order in the record (and a collapse guard's
  // draw) is the same in all engines, which the trajectory comparison relies on.
  void predict(int i, int skip, double skip_from) {
    Body& b = body_[i];
    b.coll_time = kNever;
    b.partner = -1;
    const double next_kick = vt_[seg_ + 1];
    const double from = std::max(vt_[seg_], clock_[i]);
    for (int e = first_[i]; e < first_[i + 1]; ++e) {
      const int j = neighbour_[e];
      const double t =
          static_cast<Engine&>(*this).earliest_contact(i, j, j == skip ? skip_from : std::max(from, clock_[j]));
      if (!(t < end_time_)) continue;
      offer_collision(i, j, t);
      if (t >= next_kick && (t < body_[j].coll_time || (t == body_[j].coll_time && i < body_[j].partner))) {
        offer_collision(j, i, t);
        queue_.update(j, body_[j].coll_time, end_time_);
      }
    }
    queue_.update(i, b.coll_time, end_time_);
  }

  double box_, inv_box_;
  std::vector<Body> body_;
  std::vector<Vec<D>> u_;      // the paths' velocities: x = a + u t + S(t)
  int levels_ = 0;             // the window has 2^levels_ kick intervals
  std::vector<double> clock_;  // time of the particle's last collision in the window (0: none)
  // Kick k of the window comes at vt_[k + 1]; segment k is [vt_[k], vt_[k + 1]] (vt_ of the
  // window's kicks + 1 is kNever: no kick after the last).
  std::vector<double> vt_;
  int kicks_in_window_ = 0, seg_ = 0;
  double end_time_ = 0.0;
  std::vector<std::uint32_t> counts_;  // collisions per particle, for lazy invalidation
  CalendarQueue queue_;
  PairList<D> pair_list_;
  std::vector<int> first_, neighbour_, fill_;
};

}  // namespace kickgas
