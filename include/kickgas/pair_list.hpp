#pragma once
// A Verlet pair list for the window-start sweep at frequent kicks.
//
// With many kicks per mean free time a window lasts a small fraction of a free flight, so only
// pairs already within a small gap of contact can collide in it. The list holds every pair
// whose centres were closer than 1 + skin when it was built (the "origins"). A pair that is not
// in it was at least 1 + skin apart then, so if since the build particle i moved by d_i, and
// during the window it moves by at most |v_i| w in free flight, the pair can only touch if
// reach_i + reach_j >= skin, with reach = |d| + |v| w. The engine tests the listed pairs, and
// searches the cells around every particle whose reach is at least skin / 2 (an "outlier");
// when there are too many outliers it rebuilds the list. The list is a function of the origins
// alone, which are saved in checkpoints, so a restarted run tests the same candidate pairs.
#include <algorithm>
#include <array>
#include <cmath>
#include <span>
#include <type_traits>
#include <vector>

#include "kickgas/kinematics.hpp"
#include "kickgas/pair_scan.hpp"
#include "kickgas/vec.hpp"

namespace kickgas {

template <int D>
class PairList {
 public:
  void set_skin(double skin) { skin_ = skin; }
  double skin() const { return skin_; }
  bool built() const { return !origins_.empty(); }
  void clear() {
    origins_.clear();
    pairs_.clear();
  }
  const std::vector<std::array<int, 2>>& pairs() const { return pairs_; }
  const std::vector<Vec<D>>& origins() const { return origins_; }
  std::uint64_t builds() const { return builds_; }
  // Whether interior cells of disks are scanned by the AVX-512 kernel (pair_scan.hpp; the same
  // pairs in the same order): by default where the processor has it; off for tests.
  void use_vector_scan(bool on) { vector_scan_ = on && CellScan2D::available(); }
  bool vector_scan() const { return vector_scan_; }

  // Rebuilds from positions in [0, L): every pair closer than 1 + skin (minimum image), found
  // with a temporary grid of cells at least 1 + skin wide.
  void build(std::span<const Vec<D>> origins, double box) {
    origins_.assign(origins.begin(), origins.end());
    ++builds_;
    build_pairs(box);
  }
  // The same from position(i) for i < n.
  template <class Position>
  void build(int n, Position&& position, double box) {
    origins_.resize(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) origins_[static_cast<std::size_t>(i)] = position(i);
    ++builds_;
    build_pairs(box);
  }
  // The particles were renumbered: the same origins (and so the same pairs) under new indices.
  // Not a build: the list is unchanged.
  void renumber(std::vector<Vec<D>> origins, double box) {
    origins_ = std::move(origins);
    build_pairs(box);
  }

 private:
  void build_pairs(double box) {
    pairs_.clear();
    const int n = static_cast<int>(origins_.size());
    const double reach = 1.0 + skin_, reach2 = reach * reach;
    const int per_side = static_cast<int>(std::floor(box / reach));
    auto close = [&](int i, int j) {
      if (minimum_image<D>(origins_[i] - origins_[j], box, 1.0 / box).squaredNorm() < reach2) pairs_.push_back({i, j});
    };
    if (per_side < 3) {  // a box this small: all pairs
      for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j) close(i, j);
      return;
    }
    // Counting sort of the particles by cell (their positions copied in that order), then each
    // pair of adjacent cells once.
    int cells = 1;
    for (int k = 0; k < D; ++k) cells *= per_side;
    const double inv_side = per_side / box;
    cell_.resize(n);
    start_.assign(cells + 1, 0);
    for (int i = 0; i < n; ++i) {
      int c = 0;
      for (int k = D - 1; k >= 0; --k)
        c = c * per_side + std::clamp(static_cast<int>(origins_[i][k] * inv_side), 0, per_side - 1);
      cell_[i] = c;
      ++start_[c + 1];
    }
    for (int c = 0; c < cells; ++c) start_[c + 1] += start_[c];
    // (CellScan2D reads up to kSlack entries past a run's end: a padding of zeros.)
    pad(order_, n, 0);
    pad(sorted_, n, Vec<D>::Zero());
    if (vector_scan_) pad(sorted_cell_, n, 0);
    fill_.assign(start_.begin(), start_.end() - 1);
    for (int i = 0; i < n; ++i) {
      const int a = fill_[cell_[i]]++;
      order_[a] = i;
      sorted_[a] = origins_[i];
      if (vector_scan_) sorted_cell_[a] = cell_[i];
    }
    // The forward half of the stencil (offsets whose last non-zero component is +1), found per
    // occupied cell with the shift to the partner's image where it wraps. In a cell at least
    // 1 + skin wide and at least 3 cells a side, a pair closer than 1 + skin in that image is
    // closer in no other, and the sum d + shift is the one minimum_image gives, to the bit.
    static constexpr int kForward = (kPow3 - 1) / 2;
    std::array<int, kForward> other{};
    std::array<Vec<D>, kForward> shift{};
    std::array<int, D> home{};
    std::size_t found = 0;
    for (int c = 0; c < cells; ++c) {
      if (c > 0)
        for (int k = 0; k < D && ++home[k] == per_side; ++k) home[k] = 0;
      if constexpr (D == 2) {
        if (vector_scan_ && home[0] == 1 && home[1] < per_side - 1) {  // a row's interior cells at once
          const int last = c + per_side - 3;
          found = interior_row(start_[c], start_[last + 1], per_side, found, reach2);
          c = last;
          home[0] = per_side - 2;
          continue;
        }
      }
      if (start_[c] == start_[c + 1]) continue;
      if (interior(home, per_side)) {
        found = interior_cell(c, per_side, found, reach2);
        continue;
      }
      for (int s = 0; s < kForward; ++s) {
        int index = 0;
        for (int k = D - 1; k >= 0; --k) {
          int h = home[k] + kStencil[s][k];
          shift[s][k] = 0.0;
          if (h < 0) h += per_side, shift[s][k] = box;
          else if (h == per_side) h = 0, shift[s][k] = -box;
          index = index * per_side + h;
        }
        other[s] = index;
      }
      // Every candidate is written and kept if close (no branch on the test, which a third of
      // the candidates pass): room for all of them first.
      const int here = start_[c + 1] - start_[c];
      int candidates = here;
      for (int s = 0; s < kForward; ++s) candidates += start_[other[s] + 1] - start_[other[s]];
      const std::size_t needed = found + static_cast<std::size_t>(here) * candidates;
      if (needed > pairs_.size()) pairs_.resize(std::max(needed, 2 * pairs_.size()));
      std::array<int, 2>* out = pairs_.data();
      for (int a = start_[c]; a < start_[c + 1]; ++a) {
        const Vec<D> xa = sorted_[a];
        const int ia = order_[a];
        for (int b = a + 1; b < start_[c + 1]; ++b) {
          out[found] = {ia, order_[b]};
          found += (xa - sorted_[b]).squaredNorm() < reach2;
        }
        for (int s = 0; s < kForward; ++s)
          for (int b = start_[other[s]]; b < start_[other[s] + 1]; ++b) {
            out[found] = {ia, order_[b]};
            found += ((xa - sorted_[b]) + shift[s]).squaredNorm() < reach2;
          }
      }
    }
    pairs_.resize(found);
  }

  // v sized for n entries and the scan's padding, which is set to `zero`.
  template <class T>
  static void pad(std::vector<T>& v, int n, const std::type_identity_t<T>& zero) {
    v.resize(static_cast<std::size_t>(n) + CellScan2D::kSlack);
    std::fill(v.begin() + n, v.end(), zero);
  }
  // A cell none of whose forward neighbours wraps: 0 < x < side - 1, and y < side - 1 (2D); 0 < y
  // < side - 1 and z < side - 1 (3D).
  static bool interior(const std::array<int, D>& home, int side) {
    bool inside = home[0] > 0 && home[0] < side - 1;
    if constexpr (D == 2) return inside && home[1] < side - 1;
    else return inside && home[1] > 0 && home[1] < side - 1 && home[2] < side - 1;
  }
  // The pairs of cell c's particles with its forward neighbours, c interior: then the neighbours
  // come in runs of consecutive cells (their particles consecutive in sorted_): the cell itself
  // and the next, then rows of three (one in 2D, four in 3D), in the stencil's order, so the
  // pairs and their order are those of the general loop, with fewer loop ends (which the
  // processor mispredicts: a cell holds 0, 1 or 2 particles). Returns the pairs found so far.
  std::size_t interior_cell(int c, int side, std::size_t found, double reach2) {
    constexpr int kRows = D == 2 ? 1 : 4;
    std::array<int, kRows> row_first{}, row_end{};
    if constexpr (D == 2) {
      row_first[0] = c + side - 1;
    } else {
      const int plane = side * side;
      row_first = {c + side - 1, c + plane - side - 1, c + plane - 1, c + plane + side - 1};
    }
    const int here_end = start_[c + 1], run_end = start_[c + 2];
    int candidates = run_end - start_[c];
    for (int r = 0; r < kRows; ++r) {
      row_end[r] = start_[row_first[r] + 3];
      row_first[r] = start_[row_first[r]];
      candidates += row_end[r] - row_first[r];
    }
    const std::size_t needed = found + static_cast<std::size_t>(here_end - start_[c]) * candidates;
    if (needed > pairs_.size()) pairs_.resize(std::max(needed, 2 * pairs_.size()));
    std::array<int, 2>* out = pairs_.data();
    for (int a = start_[c]; a < here_end; ++a) {
      const Vec<D> xa = sorted_[a];
      const int ia = order_[a];
      for (int b = a + 1; b < run_end; ++b) {  // (the rest of the cell, then the next one)
        out[found] = {ia, order_[b]};
        found += (xa - sorted_[b]).squaredNorm() < reach2;
      }
      for (int r = 0; r < kRows; ++r)
        for (int b = row_first[r]; b < row_end[r]; ++b) {
          out[found] = {ia, order_[b]};
          found += (xa - sorted_[b]).squaredNorm() < reach2;
        }
    }
    return found;
  }

  // The same for the particles [a, end) of a row's interior cells of disks (x from 1 to side - 2),
  // by CellScan2D: one call and one loop for the row, the room for the pairs grown as it goes.
  std::size_t interior_row(int a, int end, int side, std::size_t found, double reach2) {
    const CellScan2D scan{sorted_.data()->data(), order_.data(), sorted_cell_.data(), start_.data(), side, reach2};
    while (true) {
      a = scan.row(a, end, pairs_.data()->data(), pairs_.size(), found);
      if (a == end) return found;
      pairs_.resize(std::max<std::size_t>(2 * pairs_.size(), 1024));  // (doubled until the next one fits)
    }
  }

  static constexpr int kPow3 = D == 2 ? 9 : 27;
  // The forward offsets in the order of an odometer over {-1, 0, 1}^D, first component fastest.
  static constexpr std::array<std::array<int, D>, (kPow3 - 1) / 2> kStencil = [] {
    std::array<std::array<int, D>, (kPow3 - 1) / 2> out{};
    int m = 0;
    for (int code = 0; code < kPow3; ++code) {
      std::array<int, D> off{};
      for (int k = 0, rest = code; k < D; ++k, rest /= 3) off[k] = rest % 3 - 1;
      int last = 0;
      for (int k = D - 1; k >= 0; --k)
        if (off[k] != 0) { last = off[k]; break; }
      if (last > 0) out[m++] = off;
    }
    return out;
  }();

 public:
  std::size_t memory_bytes() const {
    return origins_.capacity() * sizeof(Vec<D>) + pairs_.capacity() * sizeof(std::array<int, 2>) +
           (cell_.capacity() + start_.capacity() + order_.capacity() + fill_.capacity() + sorted_cell_.capacity()) *
               sizeof(int) +
           sorted_.capacity() * sizeof(Vec<D>);
  }

 private:
  double skin_ = 0.0;
  std::vector<Vec<D>> origins_;
  std::vector<std::array<int, 2>> pairs_;
  std::vector<int> cell_, start_, order_, fill_;  // scratch of build()
  std::vector<int> sorted_cell_;  // (CellScan2D: the cell of each sorted particle, so its loop has no cell ends)
  std::vector<Vec<D>> sorted_;
  bool vector_scan_ = D == 2 && CellScan2D::available();
  std::uint64_t builds_ = 0;
};

}  // namespace kickgas
