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
#include <vector>

#include "kickgas/kinematics.hpp"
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
    // Counting sort of the particles by cell, then each pair of adjacent cells once.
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
    order_.resize(n);
    fill_.assign(start_.begin(), start_.end() - 1);
    for (int i = 0; i < n; ++i) order_[fill_[cell_[i]]++] = i;
    std::array<int, D> home{};
    for (int c = 0; c < cells; ++c) {
      for (int k = 0, rest = c; k < D; ++k, rest /= per_side) home[k] = rest % per_side;
      for (int a = start_[c]; a < start_[c + 1]; ++a) {
        for (int b = a + 1; b < start_[c + 1]; ++b) close(order_[a], order_[b]);
        // The forward half of the stencil: offsets whose last non-zero component is +1.
        std::array<int, D> off;
        off.fill(-1);
        while (true) {
          int last = 0;
          for (int k = D - 1; k >= 0; --k)
            if (off[k] != 0) { last = off[k]; break; }
          if (last > 0) {
            int other = 0;
            for (int k = D - 1; k >= 0; --k) other = other * per_side + (home[k] + off[k] + per_side) % per_side;
            for (int b = start_[other]; b < start_[other + 1]; ++b) close(order_[a], order_[b]);
          }
          int k = 0;
          while (k < D && off[k] == 1) off[k++] = -1;
          if (k == D) break;
          ++off[k];
        }
      }
    }
  }


 public:
  std::size_t memory_bytes() const {
    return origins_.capacity() * sizeof(Vec<D>) + pairs_.capacity() * sizeof(std::array<int, 2>) +
           (cell_.capacity() + start_.capacity() + order_.capacity() + fill_.capacity()) * sizeof(int);
  }

 private:
  double skin_ = 0.0;
  std::vector<Vec<D>> origins_;
  std::vector<std::array<int, 2>> pairs_;
  std::vector<int> cell_, start_, order_, fill_;  // scratch of build()
  std::uint64_t builds_ = 0;
};

}  // namespace kickgas
