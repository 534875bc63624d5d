// DriftKickDisks: the portable, AVX2 and AVX-512 kernels (the same numbers; tests/test_drift_kick.cpp).
#include "kickgas/drift_kick.hpp"
#include "kickgas/cpu_features.hpp"

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <string_view>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace kickgas {
namespace {

// The drift of one slot (the portable kernel, the AVX-512 kernel's tail).
inline void drift_one(DriftKickDisks& p, std::size_t i) {
  double* const r = p.records + i * DriftKickDisks::kStride;
  const double dt = p.end - r[DriftKickDisks::kClock];
  bool inside = true;
  for (int k = 0; k < 2; ++k) {
    const double x = r[DriftKickDisks::kX + k] + r[DriftKickDisks::kV + k] * dt;
    r[DriftKickDisks::kX + k] = x;
    inside = inside && x >= 0.0 && x < p.box;
  }
  r[DriftKickDisks::kClock] = 0.0;
  r[DriftKickDisks::kCollTime] = p.never;
  if (!inside) p.outside[p.outside_count++] = static_cast<int>(i);
}

// The kick of one slot (Engine::apply_kick), with the sums in (e, m0, m1).
inline void kick_one(const DriftKickDisks& p, std::size_t i, double& e, double& m0, double& m1, double& speed2) {
  double* const r = p.records + i * DriftKickDisks::kStride;
  const double* const k = p.kicks + 2 * static_cast<std::size_t>(p.label[i]);
  const double dv0 = k[0] - p.mean[0], dv1 = k[1] - p.mean[1];
  double& v0 = r[DriftKickDisks::kV];
  double& v1 = r[DriftKickDisks::kV + 1];
  // v.dot(dv) + 0.5 * dv.squaredNorm(), in Eigen's order for two components.
  e += (v0 * dv0 + v1 * dv1) + 0.5 * (dv0 * dv0 + dv1 * dv1);
  m0 += dv0;
  m1 += dv1;
  v0 += dv0;
  v1 += dv1;
  speed2 = std::max(speed2, v0 * v0 + v1 * v1);
  if (p.clear_cross) r[DriftKickDisks::kCrossTime] = p.never;
}

void mean_of_kicks(DriftKickDisks& p, double s0, double s1) {
  if (!p.subtract_mean) return;
  const auto n = static_cast<double>(p.n);
  p.mean[0] = s0 / n;
  p.mean[1] = s1 / n;
}

// The mean from the sums (s0, s1) of the kicks of slots below `from`: the rest added in order.
void finish_mean(DriftKickDisks& p, std::size_t from, double s0, double s1) {
  for (std::size_t i = from; i < p.n; ++i) {
    s0 += p.kicks[2 * i];
    s1 += p.kicks[2 * i + 1];
  }
  mean_of_kicks(p, s0, s1);
}

// Slots from `from` on, one at a time, continuing the sums (e, m0, m1, speed2) of those before;
// then the pass's results.
void finish_pass(DriftKickDisks& p, std::size_t from, double e, double m0, double m1, double speed2) {
  for (std::size_t i = from; i < p.n; ++i) {
    drift_one(p, i);
    kick_one(p, i, e, m0, m1, speed2);
  }
  p.energy = e, p.momentum[0] = m0, p.momentum[1] = m1, p.speed2 = speed2;
}

// The due indices among budgets k0 <= k < n, appended from due[m] (collect_due's tails): how many
// there are then.
std::size_t collect_due_from(const double* budget, std::size_t k0, std::size_t n, double bound, int* due,
                             std::size_t m) {
  for (std::size_t k = k0; k < n; ++k) {
    due[m] = static_cast<int>(k);
    m += !(bound < budget[k]);
  }
  return m;
}

// What a vector kernel leaves to finish_pass: its first slot not done, and its sums. The
// kernels return it, and run() calls finish_pass: a kernel's return has the vzeroupper that GCC
// leaves out before a tail call whose arguments are in xmm registers. Without it the SSE code
// after the pass (finish_pass, and the engine's event loop up to the next vzeroupper) ran with
// the vector registers' upper halves dirty: on Zen 5 the explicit engine at K = 10 ran at half
// speed (0.66 M collisions/s against 1.27 with the scalar loop; tests/check_vzeroupper.py).
struct VectorPass {
  std::size_t from;
  double e, m0, m1, speed2;
};

void run_portable(DriftKickDisks& p) {
  if (p.subtract_mean) finish_mean(p, 0, 0.0, 0.0);
  finish_pass(p, 0, 0.0, 0.0, 0.0, 0.0);
}

#if defined(__x86_64__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#define KICKGAS_AVX512 gnu::target("avx512f,avx512dq")

// The vector kernels' pieces on 128 bits (SSE2, which every x86-64 has).
// The mean from a pair of sums (s0, s1) over the slots below `from`.
inline void finish_mean(DriftKickDisks& p, std::size_t from, __m128d sum) {
  finish_mean(p, from, _mm_cvtsd_f64(sum), _mm_cvtsd_f64(_mm_unpackhi_pd(sum, sum)));
}
// Whether slots i..i+3 hold labels i..i+3 (as before any renumbering: the kicks then load whole).
[[gnu::always_inline]] inline bool labels_in_slot_order(const int* label, std::size_t i) {
  const __m128i slots = _mm_add_epi32(_mm_set1_epi32(static_cast<int>(i)), _mm_set_epi32(3, 2, 1, 0));
  return _mm_movemask_epi8(_mm_cmpeq_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(label + i)), slots)) ==
         0xFFFF;
}
// The slots i..i+3 not inside the box, from their coordinates' mask (two bits per slot).
inline void note_outside(unsigned inside, std::size_t i, int* outside, std::size_t& count) {
  for (int j = 0; j < 4; ++j)
    if (((inside >> (2 * j)) & 3) != 3) outside[count++] = static_cast<int>(i) + j;
}

// The 128-bit lane j (particle j of four, both components) of a register.
template <int j>
[[KICKGAS_AVX512, gnu::always_inline]] inline __m128d lane(__m512d a) {
  if constexpr (j == 0) return _mm512_castpd512_pd128(a);
  else return _mm512_extractf64x2_pd(a, j);
}
// (a0 + a1, a0 + a1) in each pair: a two-component sum, in both lanes of the pair.
[[KICKGAS_AVX512, gnu::always_inline]] inline __m512d pair_sum(__m512d a) {
  return _mm512_add_pd(a, _mm512_permute_pd(a, 0x55));
}

// A record rebuilt: (x, v) of particle `which` (0 or 1) of xv = (x_a, x_b, v_a, v_b), then
// the old record's lanes 4-7 with those of `rebase_lanes` from `rebased`.
template <int which>
[[KICKGAS_AVX512, gnu::always_inline]] inline __m512d record(__m512d old, __m512d xv, __mmask8 rebase_lanes,
                                                              __m512d rebased) {
  return _mm512_mask_shuffle_f64x2(_mm512_mask_mov_pd(old, rebase_lanes, rebased), 0x0F, xv, xv,
                                   _MM_SHUFFLE(0, 0, 2 + which, which));
}

// Four particles per step. Registers hold one quantity of four particles, both components:
// x = (x_a, x_b, x_c, x_d), each x a pair; the scalars duplicated in their pair. After the
// mean's chain, one pass over the records: each loaded and stored whole, once (two passes, the
// drift beside the mean's chain and then the kick, moved every record twice between the caches:
// 1.2 times slower).
[[KICKGAS_AVX512, gnu::noinline]] VectorPass vector_pass_avx512(DriftKickDisks& p) {
  constexpr int S = DriftKickDisks::kStride;
  const std::size_t blocks = p.n / 4 * 4;
  double* const records = p.records;
  const double* const kicks_in = p.kicks;
  const int* const label = p.label;
  const std::size_t n = p.n;
  // The mean: its chain of additions alone (each waits for the one before).
  if (p.subtract_mean) {
    __m128d sum = _mm_setzero_pd();
    for (std::size_t i = 0; i < blocks; i += 4) {
      const __m512d k = _mm512_loadu_pd(kicks_in + 2 * i);
      sum = _mm_add_pd(sum, lane<0>(k));
      sum = _mm_add_pd(sum, lane<1>(k));
      sum = _mm_add_pd(sum, lane<2>(k));
      sum = _mm_add_pd(sum, lane<3>(k));
    }
    finish_mean(p, blocks, sum);
  }
  const __m512d end = _mm512_set1_pd(p.end), box = _mm512_set1_pd(p.box), zero = _mm512_setzero_pd();
  const __m512d mean = _mm512_broadcast_f64x2(_mm_loadu_pd(p.mean)), half = _mm512_set1_pd(0.5);
  // (clock, coll_time, cross_time) = (0, never, never): lanes 4-6 of a record
  const __m512d rebased = _mm512_set_pd(0.0, p.never, p.never, 0.0, 0.0, 0.0, 0.0, 0.0);
  const __mmask8 rebase_lanes = p.clear_cross ? 0x70 : 0x30;
  const __m512i clocks = _mm512_set_epi64(12, 12, 4, 4, 12, 12, 4, 4);  // (two records' clocks, each twice)
  const __m512i to_sums[4] = {_mm512_set_epi64(0, 0, 0, 0, 8, 8, 1, 0), _mm512_set_epi64(0, 0, 0, 0, 10, 10, 3, 2),
                              _mm512_set_epi64(0, 0, 0, 0, 12, 12, 5, 4), _mm512_set_epi64(0, 0, 0, 0, 14, 14, 7, 6)};
  __m512d sums = _mm512_setzero_pd(), speed2 = _mm512_setzero_pd();
  int* const outside = p.outside;
  std::size_t outside_count = 0;
  for (std::size_t i = 0; i < blocks; i += 4) {
    double* const r = records + i * S;
    const __m512d ra = _mm512_loadu_pd(r), rb = _mm512_loadu_pd(r + S), rc = _mm512_loadu_pd(r + 2 * S),
                  rd = _mm512_loadu_pd(r + 3 * S);
    const __m512d ab = _mm512_shuffle_f64x2(ra, rb, _MM_SHUFFLE(1, 0, 1, 0));  // (x_a, v_a, x_b, v_b)
    const __m512d cd = _mm512_shuffle_f64x2(rc, rd, _MM_SHUFFLE(1, 0, 1, 0));
    const __m512d x = _mm512_shuffle_f64x2(ab, cd, _MM_SHUFFLE(2, 0, 2, 0));
    __m512d v = _mm512_shuffle_f64x2(ab, cd, _MM_SHUFFLE(3, 1, 3, 1));
    const __m512d clock = _mm512_shuffle_f64x2(_mm512_permutex2var_pd(ra, clocks, rb),
                                               _mm512_permutex2var_pd(rc, clocks, rd), _MM_SHUFFLE(1, 0, 1, 0));
    const __m512d drifted = _mm512_add_pd(x, _mm512_mul_pd(v, _mm512_sub_pd(end, clock)));
    const __mmask8 inside =
        _mm512_cmp_pd_mask(drifted, zero, _CMP_GE_OQ) & _mm512_cmp_pd_mask(drifted, box, _CMP_LT_OQ);
    if (inside != 0xFF) [[unlikely]] note_outside(inside, i, outside, outside_count);
    const int* const l = label + i;
    __m512d kicks;
    if (labels_in_slot_order(label, i)) {
      kicks = _mm512_loadu_pd(kicks_in + 2 * i);  // (labels in slot order, as before any renumbering)
    } else {
      // (in label order once renumbered: a gather, prefetched ahead)
      __builtin_prefetch(kicks_in + 2 * static_cast<std::size_t>(label[std::min(i + 16, n)]));
      kicks = _mm512_castpd128_pd512(_mm_loadu_pd(kicks_in + 2 * static_cast<std::size_t>(l[0])));
      kicks = _mm512_insertf64x2(kicks, _mm_loadu_pd(kicks_in + 2 * static_cast<std::size_t>(l[1])), 1);
      kicks = _mm512_insertf64x2(kicks, _mm_loadu_pd(kicks_in + 2 * static_cast<std::size_t>(l[2])), 2);
      kicks = _mm512_insertf64x2(kicks, _mm_loadu_pd(kicks_in + 2 * static_cast<std::size_t>(l[3])), 3);
    }
    const __m512d dv = _mm512_sub_pd(kicks, mean);
    const __m512d energy =
        _mm512_add_pd(pair_sum(_mm512_mul_pd(v, dv)), _mm512_mul_pd(half, pair_sum(_mm512_mul_pd(dv, dv))));
    for (int j = 0; j < 4; ++j) sums = _mm512_add_pd(sums, _mm512_permutex2var_pd(dv, to_sums[j], energy));
    v = _mm512_add_pd(v, dv);
    speed2 = _mm512_max_pd(speed2, pair_sum(_mm512_mul_pd(v, v)));
    // The records again: (x, v) from the registers, the rebased times, the old partner.
    const __m512d xv_ab = _mm512_shuffle_f64x2(drifted, v, _MM_SHUFFLE(1, 0, 1, 0));  // (x_a, x_b, v_a, v_b)
    const __m512d xv_cd = _mm512_shuffle_f64x2(drifted, v, _MM_SHUFFLE(3, 2, 3, 2));
    _mm512_storeu_pd(r, record<0>(ra, xv_ab, rebase_lanes, rebased));
    _mm512_storeu_pd(r + S, record<1>(rb, xv_ab, rebase_lanes, rebased));
    _mm512_storeu_pd(r + 2 * S, record<0>(rc, xv_cd, rebase_lanes, rebased));
    _mm512_storeu_pd(r + 3 * S, record<1>(rd, xv_cd, rebase_lanes, rebased));
  }
  p.outside_count = outside_count;
  alignas(64) double out[8];
  _mm512_store_pd(out, sums);
  return {blocks, out[2], out[0], out[1], _mm512_reduce_max_pd(speed2)};
}

// Sixteen budgets per step: the due indices compressed into a register and stored whole (the
// next step's store overwrites what lies past the last due one).
[[KICKGAS_AVX512]] std::size_t collect_due_avx512(const double* budget, std::size_t n, double bound, int* due) {
  const __m512d b = _mm512_set1_pd(bound);
  const __m512i sixteen = _mm512_set1_epi32(16);
  __m512i index = _mm512_set_epi32(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0);
  std::size_t m = 0, k = 0;
  for (; k + 16 <= n; k += 16) {
    const __mmask16 mask = static_cast<__mmask16>(
        _mm512_cmp_pd_mask(b, _mm512_loadu_pd(budget + k), _CMP_NLT_UQ) |
        (static_cast<unsigned>(_mm512_cmp_pd_mask(b, _mm512_loadu_pd(budget + k + 8), _CMP_NLT_UQ)) << 8));
    _mm512_storeu_si512(due + m, _mm512_maskz_compress_epi32(mask, index));
    m += static_cast<std::size_t>(__builtin_popcount(mask));
    index = _mm512_add_epi32(index, sixteen);
  }
  return collect_due_from(budget, k, n, bound, due, m);
}
#undef KICKGAS_AVX512

#define KICKGAS_AVX2 gnu::target("avx2")

// (a0 + a1, a0 + a1) in each 128-bit half: a two-component sum, in both lanes of the pair.
[[KICKGAS_AVX2, gnu::always_inline]] inline __m256d pair_sum2(__m256d a) {
  return _mm256_add_pd(a, _mm256_permute_pd(a, 0x5));
}

// Two particles a, b (records ra, rb) of a step: registers hold one quantity of both, both
// components, x = (x_a, x_b), the scalars duplicated in their pair. The sums (m0, m1, e, e)
// take a's terms, then b's: the engine's order.
struct Avx2Pair {
  __m256d lo_a, lo_b, hi_a, hi_b;  // the records' halves: (x, v), (clock, coll, cross, partner)
  __m256d drifted, v;
};

[[KICKGAS_AVX2, gnu::always_inline]] inline Avx2Pair drift_pair(const double* r, __m256d end, __m256d zero,
                                                                 __m256d box, int& inside) {
  constexpr int S = DriftKickDisks::kStride;
  Avx2Pair q;
  q.lo_a = _mm256_loadu_pd(r), q.hi_a = _mm256_loadu_pd(r + 4);
  q.lo_b = _mm256_loadu_pd(r + S), q.hi_b = _mm256_loadu_pd(r + S + 4);
  const __m256d x = _mm256_permute2f128_pd(q.lo_a, q.lo_b, 0x20);  // (x_a, x_b)
  q.v = _mm256_permute2f128_pd(q.lo_a, q.lo_b, 0x31);              // (v_a, v_b)
  // (clock_a, clock_a, clock_b, clock_b)
  const __m256d clock = _mm256_permute2f128_pd(_mm256_unpacklo_pd(q.hi_a, q.hi_a), _mm256_unpacklo_pd(q.hi_b, q.hi_b),
                                               0x20);
  q.drifted = _mm256_add_pd(x, _mm256_mul_pd(q.v, _mm256_sub_pd(end, clock)));
  inside = _mm256_movemask_pd(
      _mm256_and_pd(_mm256_cmp_pd(q.drifted, zero, _CMP_GE_OQ), _mm256_cmp_pd(q.drifted, box, _CMP_LT_OQ)));
  return q;
}

[[KICKGAS_AVX2, gnu::always_inline]] inline void kick_pair(Avx2Pair& q, double* r, __m256d kicks, __m256d mean,
                                                            __m256d half, __m256d rebased, __m256d& sums,
                                                            __m256d& speed2, bool clear_cross) {
  constexpr int S = DriftKickDisks::kStride;
  const __m256d dv = _mm256_sub_pd(kicks, mean);
  const __m256d energy =
      _mm256_add_pd(pair_sum2(_mm256_mul_pd(q.v, dv)), _mm256_mul_pd(half, pair_sum2(_mm256_mul_pd(dv, dv))));
  sums = _mm256_add_pd(sums, _mm256_permute2f128_pd(dv, energy, 0x20));  // (dv_a, e_a, e_a)
  sums = _mm256_add_pd(sums, _mm256_permute2f128_pd(dv, energy, 0x31));  // (dv_b, e_b, e_b)
  const __m256d v = _mm256_add_pd(q.v, dv);
  speed2 = _mm256_max_pd(speed2, pair_sum2(_mm256_mul_pd(v, v)));
  _mm256_storeu_pd(r, _mm256_permute2f128_pd(q.drifted, v, 0x20));
  _mm256_storeu_pd(r + S, _mm256_permute2f128_pd(q.drifted, v, 0x31));
  // (clock, coll_time[, cross_time]) = (0, never[, never]), the partner kept
  if (clear_cross) {
    _mm256_storeu_pd(r + 4, _mm256_blend_pd(q.hi_a, rebased, 0x7));
    _mm256_storeu_pd(r + S + 4, _mm256_blend_pd(q.hi_b, rebased, 0x7));
  } else {
    _mm256_storeu_pd(r + 4, _mm256_blend_pd(q.hi_a, rebased, 0x3));
    _mm256_storeu_pd(r + S + 4, _mm256_blend_pd(q.hi_b, rebased, 0x3));
  }
}

// Four particles per step, as two pairs in 256-bit registers; one pass over the records after
// the mean's chain, as the AVX-512 kernel.
template <bool ClearCross>
[[KICKGAS_AVX2]] VectorPass vector_pass_avx2_impl(DriftKickDisks& p) {
  constexpr int S = DriftKickDisks::kStride;
  const std::size_t blocks = p.n / 4 * 4;
  double* const records = p.records;
  const double* const kicks_in = p.kicks;
  const int* const label = p.label;
  const std::size_t n = p.n;
  if (p.subtract_mean) {
    __m128d sum = _mm_setzero_pd();
    for (std::size_t i = 0; i < blocks; i += 4) {
      const __m256d k0 = _mm256_loadu_pd(kicks_in + 2 * i), k1 = _mm256_loadu_pd(kicks_in + 2 * i + 4);
      sum = _mm_add_pd(sum, _mm256_castpd256_pd128(k0));
      sum = _mm_add_pd(sum, _mm256_extractf128_pd(k0, 1));
      sum = _mm_add_pd(sum, _mm256_castpd256_pd128(k1));
      sum = _mm_add_pd(sum, _mm256_extractf128_pd(k1, 1));
    }
    finish_mean(p, blocks, sum);
  }
  const __m256d end = _mm256_set1_pd(p.end), box = _mm256_set1_pd(p.box), zero = _mm256_setzero_pd();
  const __m256d mean = _mm256_set_pd(p.mean[1], p.mean[0], p.mean[1], p.mean[0]), half = _mm256_set1_pd(0.5);
  const __m256d rebased = _mm256_set_pd(0.0, p.never, p.never, 0.0);  // (clock, coll_time, cross_time, -)
  __m256d sums = _mm256_setzero_pd(), speed2 = _mm256_setzero_pd();
  int* const outside = p.outside;
  std::size_t outside_count = 0;
  for (std::size_t i = 0; i < blocks; i += 4) {
    double* const r = records + i * S;
    int inside01, inside23;
    Avx2Pair q01 = drift_pair(r, end, zero, box, inside01);
    Avx2Pair q23 = drift_pair(r + 2 * S, end, zero, box, inside23);
    const int inside = inside01 | inside23 << 4;
    if (inside != 0xFF) [[unlikely]] note_outside(inside, i, outside, outside_count);
    const int* const l = label + i;
    __m256d k01, k23;
    if (labels_in_slot_order(label, i)) {
      k01 = _mm256_loadu_pd(kicks_in + 2 * i);  // (labels in slot order)
      k23 = _mm256_loadu_pd(kicks_in + 2 * i + 4);
    } else {
      __builtin_prefetch(kicks_in + 2 * static_cast<std::size_t>(label[std::min(i + 16, n)]));
      k01 = _mm256_loadu2_m128d(kicks_in + 2 * static_cast<std::size_t>(l[1]),
                                kicks_in + 2 * static_cast<std::size_t>(l[0]));
      k23 = _mm256_loadu2_m128d(kicks_in + 2 * static_cast<std::size_t>(l[3]),
                                kicks_in + 2 * static_cast<std::size_t>(l[2]));
    }
    kick_pair(q01, r, k01, mean, half, rebased, sums, speed2, ClearCross);
    kick_pair(q23, r + 2 * S, k23, mean, half, rebased, sums, speed2, ClearCross);
  }
  p.outside_count = outside_count;
  alignas(32) double out[4], top[4];
  _mm256_store_pd(out, sums);
  _mm256_store_pd(top, speed2);
  return {blocks, out[2], out[0], out[1], std::max(std::max(top[0], top[1]), std::max(top[2], top[3]))};
}

[[KICKGAS_AVX2, gnu::noinline]] VectorPass vector_pass_avx2(DriftKickDisks& p) {
  return p.clear_cross ? vector_pass_avx2_impl<true>(p) : vector_pass_avx2_impl<false>(p);
}

// Eight budgets per step: the due indices packed by a permutation from a table (by the mask)
// and stored whole (the next step's store overwrites what lies past the last due one).
struct DuePermutations {
  std::uint64_t bytes[256];  // mask -> the set bits' positions, ascending, a byte each
  constexpr DuePermutations() : bytes{} {
    for (unsigned mask = 0; mask < 256; ++mask) {
      std::uint64_t b = 0;
      int m = 0;
      for (int k = 0; k < 8; ++k)
        if (mask >> k & 1) b |= static_cast<std::uint64_t>(k) << (8 * m++);
      bytes[mask] = b;
    }
  }
};
constexpr DuePermutations kDuePermutations;

[[KICKGAS_AVX2]] std::size_t collect_due_avx2(const double* budget, std::size_t n, double bound, int* due) {
  const __m256d b = _mm256_set1_pd(bound);
  const __m256i eight = _mm256_set1_epi32(8);
  __m256i index = _mm256_set_epi32(7, 6, 5, 4, 3, 2, 1, 0);
  std::size_t m = 0, k = 0;
  for (; k + 8 <= n; k += 8) {
    const unsigned mask =
        static_cast<unsigned>(_mm256_movemask_pd(_mm256_cmp_pd(b, _mm256_loadu_pd(budget + k), _CMP_NLT_UQ))) |
        static_cast<unsigned>(_mm256_movemask_pd(_mm256_cmp_pd(b, _mm256_loadu_pd(budget + k + 4), _CMP_NLT_UQ)))
            << 4;
    const __m256i order =
        _mm256_cvtepu8_epi32(_mm_cvtsi64_si128(static_cast<long long>(kDuePermutations.bytes[mask])));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(due + m), _mm256_permutevar8x32_epi32(index, order));
    m += static_cast<std::size_t>(__builtin_popcount(mask));
    index = _mm256_add_epi32(index, eight);
  }
  return collect_due_from(budget, k, n, bound, due, m);
}
#undef KICKGAS_AVX2
#pragma GCC diagnostic pop
#endif

}  // namespace

std::size_t collect_due(const double* budget, std::size_t n, double bound, int* due, DriftKickDisks::Kernel kernel) {
#if defined(__x86_64__)
  if (kernel == DriftKickDisks::Kernel::Avx512) return collect_due_avx512(budget, n, bound, due);
  if (kernel == DriftKickDisks::Kernel::Avx2) return collect_due_avx2(budget, n, bound, due);
#endif
  (void)kernel;
  return collect_due_from(budget, 0, n, bound, due, 0);
}

bool DriftKickDisks::kernel_available(Kernel kernel) { return cpu_runs(kernel); }

namespace {

struct Selection {
  DriftKickDisks::Kernel kernel;
  bool engine_pass;
};

// The processor's best: the widest kernel it runs; the engine takes the pass where it measured
// faster than the engine's own loop (docs/performance.md, "Kicks at high K").
Selection automatic() {
  using Kernel = DriftKickDisks::Kernel;
  if (DriftKickDisks::kernel_available(Kernel::Avx512)) return {Kernel::Avx512, true};
  if (DriftKickDisks::kernel_available(Kernel::Avx2)) return {Kernel::Avx2, DriftKickDisks::kAvx2EnginePass};
  return {Kernel::Portable, false};
}

bool parse(std::string_view name, Selection& out) {
  using Kernel = DriftKickDisks::Kernel;
  Selection s;
  if (name == "auto" || name.empty()) s = automatic();
  else if (name == "scalar") s = {Kernel::Portable, false};
  else if (name == "portable") s = {Kernel::Portable, true};
  else if (name == "avx2") s = {Kernel::Avx2, true};
  else if (name == "avx512") s = {Kernel::Avx512, true};
  else return false;
  if (!DriftKickDisks::kernel_available(s.kernel)) return false;
  out = s;
  return true;
}

Selection& selection() {
  static Selection s = [] {
    Selection chosen = automatic();
    if (const char* env = std::getenv("KICKGAS_KICK_KERNEL"); env != nullptr && !parse(env, chosen))
      std::fprintf(stderr,
                   "kickgas: KICKGAS_KICK_KERNEL=%s is not one of auto, scalar, portable, avx2, avx512 this "
                   "processor runs; using auto\n",
                   env);
    return chosen;
  }();
  return s;
}

}  // namespace

DriftKickDisks::Kernel DriftKickDisks::best_kernel() { return selection().kernel; }
bool DriftKickDisks::engine_pass() { return selection().engine_pass; }
bool DriftKickDisks::select(std::string_view name) { return parse(name, selection()); }

void DriftKickDisks::run(Kernel kernel) {
  outside_count = 0;
  mean[0] = mean[1] = 0.0;
#if defined(__x86_64__)
  if (kernel == Kernel::Avx512 || kernel == Kernel::Avx2) {
    const VectorPass t = kernel == Kernel::Avx512 ? vector_pass_avx512(*this) : vector_pass_avx2(*this);
    finish_pass(*this, t.from, t.e, t.m0, t.m1, t.speed2);
    return;
  }
#endif
  (void)kernel;
  run_portable(*this);
}

}  // namespace kickgas
