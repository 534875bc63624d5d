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

  // The particles in cell order: their x, y, their indices and their cells, each array with
  // kSlack entries past the last particle (read, never used); start[c] the first of cell c,
  // cells numbered y side + x.
  const double* sorted = nullptr;
  const std::int32_t* order = nullptr;
  const std::int32_t* cell_of = nullptr;
  const std::int32_t* start = nullptr;
  int side = 0;
  double reach2 = 0.0;

  // The particles a in [a, end) of a row of interior cells (none of whose forward neighbours
  // wraps), in turn: the candidates b in (a, start[c + 2]), the rest of a's cell c and the next,
  // then in [start[c + side - 1], start[c + side + 2]), the row above; (order[a], order[b])
  // written at out[2 found], found advanced, where |x_a - x_b|^2 < reach2. Stops before an a
  // whose candidates and kSlack would not fit in `capacity` pairs; returns that a (end if none).
  int row(int a, int end, std::int32_t* out, std::size_t capacity, std::size_t& found) const;
};

}  // namespace kickgas
