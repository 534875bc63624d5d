#pragma once
// The explicit engine's drift-and-kick pass for disks (Engine<2>::drift_pass with a synchronous
// kick), vectorised across particles: four 64-byte particle records at a time in AVX-512 or
// AVX2 registers (chosen at run time; a portable kernel elsewhere). The arithmetic is the
// engine's, operation for operation and without fused multiply-adds (this file is built with
// -ffp-contract=off), and the sums are added in the engine's order, so trajectories and kick
// records are the same to the bit:
//
//   the mean kick:  the sum of kicks[i] over i in label order, / n (as Engine::draw_kicks);
//   then slot i:    x += v (end - clock); clock = 0; coll_time = kNever;
//                   dv = kicks[label[i]] - mean; energy += v.dv + dv.dv / 2; momentum += dv;
//                   v += dv; speed2 = max(speed2, v.v); cross_time = kNever (if asked).
//
// The sums are chains of additions in that order, each waiting for the one before (2 cycles
// per particle here): the mean's runs alone, the energy's and the momentum's beside the rest of
// the work, which they pace. Wrapping into the box is left to the engine (it rebases the cell
// grid): `outside` gets the slots with a coordinate outside [0, L) after the drift, ascending;
// the kick does not read the position, so wrapping after it changes nothing.
#include <cstddef>
#include <string_view>

namespace kickgas {

struct DriftKickDisks {
  enum class Kernel { Portable, Avx2, Avx512 };
  static bool kernel_available(Kernel kernel);
  // The kernel run() and collect_due take by default: the widest this processor runs, unless
  // the environment variable KICKGAS_KICK_KERNEL (read once) or select() names another.
  static Kernel best_kernel();
  // Whether Engine<2> kicks by this pass (with best_kernel()) rather than by its own loop: with
  // AVX-512; with AVX2 if kAvx2EnginePass (measured, docs/performance.md "Kicks at high K").
  static bool engine_pass();
  static constexpr bool kAvx2EnginePass = true;
  // Both choices by name, as KICKGAS_KICK_KERNEL: "auto" (the above), "scalar" (the engine's
  // own loop and the portable collect_due), "portable", "avx2", "avx512" (the pass with that
  // kernel, and collect_due's). False, and nothing changed, if the name is unknown or the
  // processor lacks the kernel. For tests and benchmarks: not while an engine runs.
  static bool select(std::string_view name);

  // The record layout (Engine<2>::Particle, asserted there): x[2], v[2], clock, coll_time,
  // cross_time at these doubles, then the partner and its counter (not touched).
  static constexpr int kStride = 8, kX = 0, kV = 2, kClock = 4, kCollTime = 5, kCrossTime = 6;

  // In.
  double* records = nullptr;     // n records of kStride doubles
  std::size_t n = 0;
  double end = 0.0, box = 0.0;   // the window's end; the box side
  double never = 0.0;            // the value of "no event" (kNever)
  const double* kicks = nullptr;  // 2 n deviates, in label order
  const int* label = nullptr;     // slot -> label, n + 1 entries (label[n] = n)
  bool subtract_mean = true;      // dv = kicks - their mean (else dv = kicks - 0)
  bool clear_cross = false;       // set cross_time = never
  int* outside = nullptr;         // room for n slots
  // Out.
  double mean[2] = {0.0, 0.0};
  double energy = 0.0, momentum[2] = {0.0, 0.0}, speed2 = 0.0;
  std::size_t outside_count = 0;

  void run(Kernel kernel = best_kernel());
};

// The due tests of prepared windows (Engine::due_tests): the indices k < n whose budget the
// bound has reached, !(bound < budget[k]), ascending, into `due` (room for n + 16); how many.
// Collected without a branch (a few per cent are due, at random); AVX-512: sixteen at a time,
// AVX2: eight.
std::size_t collect_due(const double* budget, std::size_t n, double bound, int* due,
                        DriftKickDisks::Kernel kernel = DriftKickDisks::best_kernel());

}  // namespace kickgas
