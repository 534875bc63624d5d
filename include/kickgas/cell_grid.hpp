#pragma once
// A periodic cell grid with cells at least one diameter wide, so that particles in contact
// are always in the same or adjacent cells. Membership is a linked list per cell; a particle
// crossing a cell boundary is unlinked (for disks by a walk from the cell's head: a cell holds
// about one particle; see link) and linked at the new cell's head. Each particle also carries its unwrapped
// integer cell coordinates: its position may leave [0, L) during a window (it is wrapped at
// the window end), and the crossing times are computed in those unwrapped coordinates.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "kickgas/huge_pages.hpp"
#include "kickgas/prefetch.hpp"
#include "kickgas/vec.hpp"

namespace kickgas {

template <int D>
class CellGrid {
 public:
  using Coords = std::array<int, D>;

  // Chooses the cell size (>= min_side, and no more than about max_cells cells) for this box.
  void configure(double box, double min_side, double max_cells) {
    int per_side = static_cast<int>(std::floor(box / min_side));
    while (per_side > 3 && std::pow(static_cast<double>(per_side), D) > max_cells) --per_side;
    if (per_side < 3) per_side = 1;  // fewer than 3 cells per side: one cell, all pairs
    per_side_ = per_side;
    side_ = box / per_side_;
    inv_side_ = 1.0 / side_;
    int cells = 1;
    for (int k = 0; k < D; ++k) cells *= per_side_;
    link_.assign(static_cast<std::size_t>(cells) + 1, -1);  // (build adds the particles)
    head0_ = 1;
    if (per_side_ >= 3) {
      // Index offsets of the stencil for cells off the box edge, where no coordinate wraps.
      Coords centre;
      centre.fill(1);
      const auto around = stencil_of(centre);
      for (int s = 0; s < kStencil; ++s) interior_offset_[s] = around[s] - around[0];
    }
    cells_ = cells;
  }

  // Builds membership from positions in [0, L). Afterwards it is kept up to date by move().
  // position(i) returns particle i's position.
  template <class Position>
  void build(int n, Position&& position) {
    n_ = n;
    head0_ = n + 1;
    link_.assign(static_cast<std::size_t>(n) + 1 + cell_count(), -1);  // link_[n] = -1: the sentinel's list ends
    place_.assign(n + 1, Place{});  // place_[n]: spheres' dummy (see link)
    for (int i = n - 1; i >= 0; --i) {
      for (int k = 0; k < D; ++k)
        place_[i].unwrapped[k] = std::clamp(static_cast<int>(position(i)[k] * inv_side_), 0, per_side_ - 1);
      place_[i].wrapped = place_[i].unwrapped;
      place_[i].cell = index(place_[i].wrapped);
      link(i);
    }
  }

  // Particle i's position was shifted by `images` box lengths along k (wrapped into the box):
  // shift its unwrapped cell coordinate with it, so positions and cells stay consistent.
  void rebase(int i, int k, int images) {
    place_[i].unwrapped[k] += images * per_side_;
  }

  bool single_cell() const { return per_side_ == 1; }
  double side() const { return side_; }
  int cells_per_side() const { return per_side_; }
  const Coords& unwrapped_cell(int i) const { return place_[i].unwrapped; }

  // Moves particle i one cell along dimension k in direction dir (+1 or -1).
  void move(int i, int k, int dir) {
    unlink(i);
    place_[i].unwrapped[k] += dir;
    place_[i].wrapped[k] = wrap_once(place_[i].wrapped[k] + dir);
    place_[i].cell = index(place_[i].wrapped);
    link(i);
  }

  // f(j) for every particle j != i in the 3^D cells around i's cell.
  template <class F>
  void for_each_neighbour(int i, F&& f) const {
    if (single_cell()) {
      for (int j = link_[head0_]; j >= 0; j = link_[j]) if (j != i) f(j);
      return;
    }
    const auto cells = stencil(place_[i]);
    std::array<int, kStencil> first;
    const int occupied = first_of_occupied(cells, kStencil, first);
    for (int c = 0; c < occupied; ++c) {
      int j = first[c];
      do {
        if (j != i) f(j);
        j = link_[j];
      } while (j >= 0);
    }
  }

  // f(j) for the particles in the cells that became adjacent to i when it moved one cell along
  // dimension k in direction dir: the far layer, offset dir in k and -1..1 in the others.
  template <class F>
  void for_each_new_neighbour(int i, int k, int dir, F&& f) const {
    if (single_cell()) return;
    static constexpr auto slots = new_layer_slots();
    const auto& slot = slots[2 * k + (dir > 0 ? 1 : 0)];
    const Place& p = place_[i];
    std::array<int, kLayer> layer, first;
    if (on_edge(p.wrapped)) {
      const auto cells = stencil_of(p.wrapped);
      for (int s = 0; s < kLayer; ++s) layer[s] = cells[slot[s]];
    } else {  // only the layer's cells, not the whole stencil
      for (int s = 0; s < kLayer; ++s) layer[s] = p.cell + interior_offset_[slot[s]];
    }
    const int occupied = first_of_occupied(layer, kLayer, first);
    for (int c = 0; c < occupied; ++c)
      for (int j = first[c]; j >= 0; j = link_[j]) f(j);
  }

  // f(i, j, dr, dv) once for every pair in the same or adjacent cells (half stencil), with
  // dr = r_i - r_j for the images in those cells and dv = v_i - v_j. Positions must be in
  // [0, L); with at least 5 cells per side dr is the minimum image. Walks the cell lists
  // particle by particle: no pass over the (mostly empty) cells and no copies. An empty
  // forward cell gives one call with j = N (one past the last particle: the sentinel) instead
  // of a branch on whether it is empty, which goes either way at random and was the costliest
  // of the sweep: position(N) must make every contact test fail (the engine's is NaN).
  template <class Position, class Velocity, class F>
  void for_each_pair(Position&& position, Velocity&& velocity, double box, F&& f) const {
    const int sentinel = size();
    const int n = size();
    if (single_cell()) {
      for (int a = 0; a < n; ++a)
        for (int b = a + 1; b < n; ++b) f(a, b, position(a) - position(b), velocity(a) - velocity(b));
      return;
    }
    // Read-ahead in large systems (hints only): the heads of the forward cells of the particle
    // kSweepAhead on, and the first particles' records of the one half as far on (its heads
    // now cached); off the box edge only, where the cells are the place's plus fixed offsets.
    // (The heads and records are misses there, and the Morton order's jumps defeat the
    // hardware's prefetcher; docs/performance.md, "Large systems".)
    const bool ahead = n >= kSweepAheadFrom;
    for (int i = 0; i < n; ++i) {
      if (ahead && i + kSweepAhead < n) {
        const Place& far = place_[static_cast<std::size_t>(i + kSweepAhead)];
        if (!on_edge(far.wrapped))
          for (int o = 1; o <= kForward; ++o) prefetch(&link_[static_cast<std::size_t>(head0_ + far.cell + interior_offset_[o])]);
        const Place& near = place_[static_cast<std::size_t>(i + kSweepAhead / 2)];
        if (!on_edge(near.wrapped))
          for (int o = 1; o <= kForward; ++o) {
            const int j = link_[static_cast<std::size_t>(head0_ + near.cell + interior_offset_[o])];
            prefetch(&position(j < 0 ? sentinel : j));
          }
      }
      const Vec<D> ri = position(i), vi = velocity(i);
      for (int j = link_[i]; j >= 0; j = link_[j]) f(i, j, ri - position(j), vi - velocity(j));
      const Coords& home = place_[i].wrapped;
      const bool edge = on_edge(home);  // only these see neighbours through the boundary
      const auto cells = stencil(place_[i]);
      const int* neighbour = &cells[1];
#pragma GCC unroll 4
      for (int o = 0; o < kForward; ++o) {
        int j = link_[head0_ + neighbour[o]];
        j = j < 0 ? sentinel : j;
        // (The shift as a select between two values: written as a loop under `if (edge)`, GCC
        // 12's code for this loop ran 0.76 times as fast in 3D at K = 10, N = 4096.)
        const Vec<D> shifted_ri = edge ? shifted_to_forward(ri, home, o, box) : ri;
        f(i, j, shifted_ri - position(j), vi - velocity(j));
        for (j = link_[j]; j >= 0; j = link_[j]) f(i, j, shifted_ri - position(j), vi - velocity(j));
      }
    }
  }

  std::size_t memory_bytes() const {
    return link_.capacity() * sizeof(int) + place_.capacity() * sizeof(Place);
  }
  static constexpr int kSweepAheadFrom = 1 << 17;  // for_each_pair's read-ahead (below: it cost more than it saved)
  static constexpr int kSweepAhead = 24;

  // Read-ahead for the engine's upcoming events (hints only: nothing is changed). i's place and link;
  // the heads of the cells around i; before i moves one cell along k in direction dir, the
  // lines move() and for_each_new_neighbour() will read (the new cell's head, the old one's or
  // i's predecessor, the cell-mates' places); and f(j) for the particles that will be new
  // neighbours then.
  void prefetch_place(int i) const {  // (and i's list link: a move and its own cell's walk read it)
    prefetch(&place_[static_cast<std::size_t>(i)]);
    prefetch(&link_[static_cast<std::size_t>(i)]);
  }
  void prefetch_stencil_heads(int i) const {
    if (single_cell()) return;
    const auto cells = stencil(place_[static_cast<std::size_t>(i)]);
    for (int s = 0; s < kStencil; ++s) prefetch(&link_[static_cast<std::size_t>(head0_ + cells[s])]);
  }
  void prefetch_move_heads(int i, int k, int dir) const {
    if (single_cell()) return;
    const Place& p = place_[static_cast<std::size_t>(i)];
    const auto layer = layer_cells(p.wrapped, k, 2 * dir);
    for (int s = 0; s < kLayer; ++s) prefetch(&link_[static_cast<std::size_t>(head0_ + layer[s])]);
    prefetch(&link_[static_cast<std::size_t>(head0_ + moved_cell(p.wrapped, k, dir))]);
    if constexpr (kKeepsPrev) prefetch(&link_[static_cast<std::size_t>(p.prev)]);
    else prefetch(&link_[static_cast<std::size_t>(head0_ + p.cell)]);  // (the unlink's walk starts there)
  }
  void prefetch_move_places(int i, int k, int dir) const {
    if constexpr (!kKeepsPrev) return;  // (no other particle's place is written)
    if (single_cell()) return;
    const Place& p = place_[static_cast<std::size_t>(i)];
    prefetch(&place_[static_cast<std::size_t>(or_dummy(link_[static_cast<std::size_t>(i)]))]);
    prefetch(&place_[static_cast<std::size_t>(or_dummy(link_[static_cast<std::size_t>(head0_ + moved_cell(p.wrapped, k, dir))]))]);
  }
  template <class F>
  void for_each_neighbour_after_move(int i, int k, int dir, F&& f) const {
    if (single_cell()) return;
    const auto layer = layer_cells(place_[static_cast<std::size_t>(i)].wrapped, k, 2 * dir);
    std::array<int, kLayer> first;
    const int occupied = first_of_occupied(layer, kLayer, first);
    for (int c = 0; c < occupied; ++c)
      for (int j = first[c]; j >= 0; j = link_[static_cast<std::size_t>(j)]) f(j);
  }

 private:
  // Spheres keep each particle's predecessor in its list; disks' removals walk (see link).
  static constexpr bool kKeepsPrev = D == 3;
  struct NoPrev {};
  struct Place {
    [[no_unique_address]] std::conditional_t<kKeepsPrev, int, NoPrev> prev{};  // the link_ slot that holds it
    int cell = 0;        // index of its cell
    Coords unwrapped{};  // cell coordinates following the unwrapped position
    Coords wrapped{};    // the same, wrapped into [0, per_side)
  };
  static constexpr int kForward = (D == 2) ? 4 : 13;
  static constexpr int kStencil = 1 + 2 * kForward;  // 3^D
  // Offsets in {-1,0,1}^D whose last non-zero component is positive: each pair of adjacent
  // cells is visited from exactly one side.
  static constexpr std::array<Coords, kForward> forward_offsets() {
    std::array<Coords, kForward> out{};
    int count = 0, total = 1;
    for (int k = 0; k < D; ++k) total *= 3;
    for (int code = 0; code < total; ++code) {
      Coords off{};
      int rest = code;
      for (int k = 0; k < D; ++k) { off[k] = rest % 3 - 1; rest /= 3; }
      int last = 0;
      for (int k = D - 1; k >= 0; --k) if (off[k] != 0) { last = off[k]; break; }
      if (last > 0) out[count++] = off;
    }
    return out;
  }
  // For a move along k in direction dir (index 2k + (dir > 0)): the stencil slots of the far
  // layer, offsets with dir in k and -1..1 in the other dimensions.
  static constexpr int kLayer = kStencil / 3;  // 3^(D-1)
  static constexpr std::array<std::array<int, kLayer>, 2 * D> new_layer_slots() {
    constexpr auto forward = forward_offsets();
    std::array<std::array<int, kLayer>, 2 * D> out{};
    for (int k = 0; k < D; ++k)
      for (int d = 0; d < 2; ++d) {
        int count = 0;
        for (int f = 0; f < kForward; ++f)
          for (int sign : {1, -1})
            if (forward[f][k] * sign == (d ? 1 : -1)) out[2 * k + d][count++] = sign > 0 ? 1 + f : 1 + kForward + f;
      }
    return out;
  }
  int size() const { return n_; }
  std::size_t cell_count() const { return static_cast<std::size_t>(cells_); }
  // The first particle of each occupied cell among cells[0..count), in order, and how many:
  // collected without a branch on whether a cell is empty (about one in four is occupied, so
  // that branch would go either way at random: the neighbour loops' costliest).
  template <std::size_t M, std::size_t K>
  int first_of_occupied(const std::array<int, M>& cells, int count, std::array<int, K>& first) const {
    int occupied = 0;
    for (int s = 0; s < count; ++s) {
      const int j = link_[head0_ + cells[s]];
      first[static_cast<std::size_t>(occupied)] = j;
      occupied += static_cast<int>(j >= 0);
    }
    return occupied;
  }
  // The cell indices of the stencil around a cell: itself, the forward half, the backward half.
  // Computed from the coordinates (a few adds) rather than looked up: a table would cost
  // 4 * 3^D bytes per cell, the largest item of the engine's memory.
  std::array<int, kStencil> stencil(const Place& p) const {
    if (on_edge(p.wrapped)) return stencil_of(p.wrapped);
    std::array<int, kStencil> out;
    for (int s = 0; s < kStencil; ++s) out[s] = p.cell + interior_offset_[s];
    return out;
  }
  std::array<int, kStencil> stencil_of(const Coords& home) const {
    static constexpr auto forward = forward_offsets();
    std::array<std::array<int, 3>, D> part;  // part[k][o + 1]: wrapped (home[k] + o) * stride of k
    int stride = 1;
    for (int k = 0; k < D; ++k, stride *= per_side_)
      for (int o = -1; o <= 1; ++o) part[k][o + 1] = wrap_once(home[k] + o) * stride;
    std::array<int, kStencil> out;
    out[0] = 0;
    for (int k = 0; k < D; ++k) out[0] += part[k][1];
    for (int f = 0; f < kForward; ++f) {
      int ahead = 0, behind = 0;
      for (int k = 0; k < D; ++k) {
        ahead += part[k][1 + forward[f][k]];
        behind += part[k][1 - forward[f][k]];
      }
      out[1 + f] = ahead;
      out[1 + kForward + f] = behind;
    }
    return out;
  }
  // Whether a cell is on the box edge, where the stencil wraps: from its coordinates (a table by
  // cell was a cache miss per look-up in a large system). c - 1 >= per_side - 2 as unsigned
  // means c = 0 or c = per_side - 1, without branches.
  bool on_edge(const Coords& w) const {
    bool edge = false;
    for (int k = 0; k < D; ++k) edge |= static_cast<unsigned>(w[k] - 1) >= static_cast<unsigned>(per_side_ - 2);
    return edge;
  }
  // r_i shifted by the box lengths that put forward cell o of `home` next to it (at the edge).
  Vec<D> shifted_to_forward(Vec<D> ri, const Coords& home, int o, double box) const {
    static constexpr auto forward = forward_offsets();
    for (int k = 0; k < D; ++k) {
      const int to = home[k] + forward[o][k];
      ri[k] -= box * (static_cast<double>(to >= per_side_) - static_cast<double>(to < 0));
    }
    return ri;
  }
  // Read-ahead: the cells at `offset` (-2..2) from w along k and -1..1 along the others, and the
  // cell one step along k (at least 3 cells per side).
  std::array<int, kStencil / 3> layer_cells(const Coords& w, int k, int offset) const {
    std::array<int, kStencil / 3> out;
    for (int s = 0; s < kStencil / 3; ++s) {
      int c = 0, rest = s;
      for (int m = D - 1; m >= 0; --m) {
        int coord;
        if (m == k) {
          coord = wrap_once(w[m] + offset);
        } else {
          coord = wrap_once(w[m] + rest % 3 - 1);
          rest /= 3;
        }
        c = c * per_side_ + coord;
      }
      out[s] = c;
    }
    return out;
  }
  int moved_cell(Coords w, int k, int dir) const {
    w[k] = wrap_once(w[k] + dir);
    return index(w);
  }
  // Wraps a coordinate that is at most one cell outside [0, per_side).
  int wrap_once(int c) const { return c < 0 ? c + per_side_ : (c >= per_side_ ? c - per_side_ : c); }
  int index(const Coords& w) const {
    int c = 0;
    for (int k = D - 1; k >= 0; --k) c = c * per_side_ + w[k];
    return c;
  }
  // The lists are singly linked through link_. For spheres a particle's prev is the link_ slot
  // that holds it (a cell's head or another particle's successor), so that insertion and
  // removal need no branch on whether a neighbour exists (they would go either way at random): a
  // missing one is the dummy place n. A disk's removal walks from its cell's head to that slot
  // instead (lists are short; in a large system the read-ahead has the head cached): keeping
  // the predecessors wrote a neighbour's place in each list at every crossing, two more lines,
  // misses in a large system (without them 2D elastic at N = 10^6 ran 1.04-1.06 times as fast,
  // 3D elastic 0.98).
  int or_dummy(int j) const { return j + ((j >> 31) & (n_ + 1)); }
  void link(int i) {
    const int slot = head0_ + place_[i].cell, first = link_[slot];
    link_[i] = first;
    if constexpr (kKeepsPrev) {
      place_[i].prev = slot;
      place_[or_dummy(first)].prev = i;
    }
    link_[slot] = i;
  }
  void unlink(int i) {
    if constexpr (kKeepsPrev) {
      const int next = link_[i], prev = place_[i].prev;
      link_[prev] = next;
      place_[or_dummy(next)].prev = prev;
    } else {
      int slot = head0_ + place_[i].cell;
      while (link_[slot] != i) slot = link_[slot];
      link_[slot] = link_[i];
    }
  }

  int per_side_ = 1;
  double side_ = 1.0, inv_side_ = 1.0;
  // link_ alone, because list walks read it for every neighbour: particle j's successor in its
  // cell is link_[j], link_[n] = -1 (the sweep's sentinel), cell c's first particle is
  // link_[n + 1 + c]. The rest of a particle's place
  // in the grid is read and written together, when it moves or looks around.
  BigVector<int> link_;
  int n_ = 0, head0_ = 1;

  BigVector<Place> place_;
  int cells_ = 1;  // per_side^D (1: a single cell)
  std::array<int, kStencil> interior_offset_{};  // stencil index offsets off the edge
};

}  // namespace kickgas
