#pragma once
// The pair list's scan of an interior cell for disks (PairList<2>::interior_cell) as an AVX-512
// kernel: eight candidates at a time, the kept pairs compressed into the list, so that the
// short candidate runs (a cell holds 0, 1 or 2 particles) cost no mispredicted loop ends. The
// same pairs in the same order as the header's loop: the same operations (dx dx + dy dy, no
// fused multiply-adds: src/pair_scan.cpp is built with -ffp-contract=off) and the same test.
#include <cstddef>
#include <cstdint>

namespace kickgas {

struct CellScan2D {
  static bool available();  // (an AVX-512 processor)
  static constexpr std::size_t kSlack = 8;  // pairs the kernel may write beyond those it keeps

  const double* sorted = nullptr;      // x, y of each particle, in cell order
  const std::int32_t* order = nullptr;  // each one's index
  double reach2 = 0.0;

  // For a in [first, here_end): the candidates b in (a, run_end), then in [row_first, row_end);
  // (order[a], order[b]) written at out[2 found], found advanced, where |x_a - x_b|^2 < reach2.
  // out needs room for kSlack pairs beyond the candidates. Returns found.
  std::size_t interior(int first, int here_end, int run_end, int row_first, int row_end, std::int32_t* out,
                       std::size_t found) const;
};

}  // namespace kickgas
