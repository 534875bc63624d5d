#pragma once
// The first stage of the bridge engine's window-start sweep (BridgeEngine::sweep_listed) for
// disks: for every listed pair, the chord test's cheap necessary condition, and the indices of
// the pairs that pass, in order. An AVX-512 kernel (eight pairs at a time, the particles'
// records loaded whole and transposed) and the portable loop give the same indices: the same operations in the same
// order, no fused multiply-adds (src/chord_sweep.cpp is built with -ffp-contract=off).
#include <cstddef>
#include <cstdint>

namespace kickgas {

struct ChordSweep2D {
  enum class Kernel { Portable, Avx512 };
  static bool kernel_available(Kernel kernel);
  static Kernel best_kernel();

  // Each particle's record: the path's offset a (x, y) at offset 0, the chord velocity at 2, the
  // bound root_dev at 4 (doubles), records `stride` doubles apart.
  const double* bodies = nullptr;
  std::size_t stride = 8;
  const std::int32_t* pairs = nullptr;  // (first, second) per pair
  std::size_t count = 0;
  double box = 0.0, inv_box = 0.0, span = 0.0, margin = 0.0;
  std::uint32_t* kept = nullptr;  // room for count indices

  // The pairs (i, j) = (min, max) of each listed pair whose relative chord r + w s, r the minimum
  // image of a_i - a_j, w = c_i - c_j, may come within reach = 1 + dev_i + dev_j + margin for s
  // in [0, span]: |r|^2 <= reach^2, or r.w < 0 and |r|^2 - reach^2 <= -2 (r.w) span. Returns
  // how many (their indices in kept[]).
  std::size_t run(Kernel kernel) const;
};

}  // namespace kickgas
