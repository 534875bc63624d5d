// DriftKickDisks: the portable and AVX-512 kernels (the same numbers; tests/test_drift_kick.cpp).
#include "kickgas/drift_kick.hpp"

#include <algorithm>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace kickgas {
namespace {

// Pass 1 for one slot (the kernels' tails and the portable kernel).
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

// Pass 2 for one slot: the kick of Engine::apply_kick, with the sums in (e, m0, m1).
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

void run_portable(DriftKickDisks& p) {
  double s0 = 0.0, s1 = 0.0;
  for (std::size_t i = 0; i < p.n; ++i) {
    drift_one(p, i);
    s0 += p.kicks[2 * i];
    s1 += p.kicks[2 * i + 1];
  }
  mean_of_kicks(p, s0, s1);
  double e = 0.0, m0 = 0.0, m1 = 0.0, speed2 = 0.0;
  for (std::size_t i = 0; i < p.n; ++i) kick_one(p, i, e, m0, m1, speed2);
  p.energy = e, p.momentum[0] = m0, p.momentum[1] = m1, p.speed2 = speed2;
}

#if defined(__x86_64__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#define KICKGAS_AVX512 gnu::target("avx512f,avx512dq")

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

// Four particles per step. Registers hold one quantity of four particles, both components:
// X = (x_a, x_b, x_c, x_d), each x a pair; the scalars duplicated in their pair.
[[KICKGAS_AVX512]] void run_avx512(DriftKickDisks& p) {
  constexpr int S = DriftKickDisks::kStride;
  const std::size_t blocks = p.n / 4 * 4;
  const __m512d end = _mm512_set1_pd(p.end), box = _mm512_set1_pd(p.box), zero = _mm512_setzero_pd();
  const __m128d rebased = _mm_set_pd(p.never, 0.0);  // (clock, coll_time)
  // Pass 1: drift, and the sum of the kicks.
  __m128d sum = _mm_setzero_pd();
  for (std::size_t i = 0; i < blocks; i += 4) {
    double* const r = p.records + i * S;
    const __m512d ra = _mm512_loadu_pd(r), rb = _mm512_loadu_pd(r + S), rc = _mm512_loadu_pd(r + 2 * S),
                  rd = _mm512_loadu_pd(r + 3 * S);
    const __m512d ab = _mm512_shuffle_f64x2(ra, rb, _MM_SHUFFLE(1, 0, 1, 0));  // (x_a, v_a, x_b, v_b)
    const __m512d cd = _mm512_shuffle_f64x2(rc, rd, _MM_SHUFFLE(1, 0, 1, 0));
    const __m512d x = _mm512_shuffle_f64x2(ab, cd, _MM_SHUFFLE(2, 0, 2, 0));
    const __m512d v = _mm512_shuffle_f64x2(ab, cd, _MM_SHUFFLE(3, 1, 3, 1));
    const __m512d clock_ab = _mm512_shuffle_f64x2(ra, rb, _MM_SHUFFLE(2, 2, 2, 2));  // ((clock, coll_time) ...)
    const __m512d clock_cd = _mm512_shuffle_f64x2(rc, rd, _MM_SHUFFLE(2, 2, 2, 2));
    const __m512d clock = _mm512_movedup_pd(_mm512_shuffle_f64x2(clock_ab, clock_cd, _MM_SHUFFLE(2, 0, 2, 0)));
    const __m512d drifted = _mm512_add_pd(x, _mm512_mul_pd(v, _mm512_sub_pd(end, clock)));
    const __mmask8 inside = _mm512_cmp_pd_mask(drifted, zero, _CMP_GE_OQ) & _mm512_cmp_pd_mask(drifted, box, _CMP_LT_OQ);
    _mm_storeu_pd(r, lane<0>(drifted));
    _mm_storeu_pd(r + S, lane<1>(drifted));
    _mm_storeu_pd(r + 2 * S, lane<2>(drifted));
    _mm_storeu_pd(r + 3 * S, lane<3>(drifted));
    for (int j = 0; j < 4; ++j) _mm_storeu_pd(r + j * S + DriftKickDisks::kClock, rebased);
    if (inside != 0xFF) [[unlikely]] {
      for (int j = 0; j < 4; ++j)
        if (((inside >> (2 * j)) & 3) != 3) p.outside[p.outside_count++] = static_cast<int>(i) + j;
    }
    const __m512d kicks = _mm512_loadu_pd(p.kicks + 2 * i);
    sum = _mm_add_pd(sum, lane<0>(kicks));
    sum = _mm_add_pd(sum, lane<1>(kicks));
    sum = _mm_add_pd(sum, lane<2>(kicks));
    sum = _mm_add_pd(sum, lane<3>(kicks));
  }
  double s0 = _mm_cvtsd_f64(sum), s1 = _mm_cvtsd_f64(_mm_unpackhi_pd(sum, sum));
  for (std::size_t i = blocks; i < p.n; ++i) {
    drift_one(p, i);
    s0 += p.kicks[2 * i];
    s1 += p.kicks[2 * i + 1];
  }
  mean_of_kicks(p, s0, s1);
  // Pass 2: the kick. The sums in one register, (momentum, energy, energy): each particle's
  // terms are put there by one permutation and added by one addition.
  const __m512d mean = _mm512_broadcast_f64x2(_mm_loadu_pd(p.mean)), half = _mm512_set1_pd(0.5);
  const __m512i to_sums[4] = {_mm512_set_epi64(0, 0, 0, 0, 8, 8, 1, 0), _mm512_set_epi64(0, 0, 0, 0, 10, 10, 3, 2),
                              _mm512_set_epi64(0, 0, 0, 0, 12, 12, 5, 4), _mm512_set_epi64(0, 0, 0, 0, 14, 14, 7, 6)};
  __m512d sums = _mm512_setzero_pd(), speed2 = _mm512_setzero_pd();
  const double never = p.never;
  for (std::size_t i = 0; i < blocks; i += 4) {
    double* const r = p.records + i * S;
    __m512d v = _mm512_castpd128_pd512(_mm_loadu_pd(r + DriftKickDisks::kV));
    v = _mm512_insertf64x2(v, _mm_loadu_pd(r + S + DriftKickDisks::kV), 1);
    v = _mm512_insertf64x2(v, _mm_loadu_pd(r + 2 * S + DriftKickDisks::kV), 2);
    v = _mm512_insertf64x2(v, _mm_loadu_pd(r + 3 * S + DriftKickDisks::kV), 3);
    __m512d kicks;
    const int* const l = p.label + i;
    const __m128i slots = _mm_add_epi32(_mm_set1_epi32(static_cast<int>(i)), _mm_set_epi32(3, 2, 1, 0));
    if (_mm_movemask_epi8(_mm_cmpeq_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(l)), slots)) == 0xFFFF) {
      kicks = _mm512_loadu_pd(p.kicks + 2 * i);  // (labels in slot order, as before any renumbering)
    } else {
      // (in label order once renumbered: a gather, prefetched ahead)
      __builtin_prefetch(p.kicks + 2 * static_cast<std::size_t>(p.label[std::min(i + 16, p.n)]));
      kicks = _mm512_castpd128_pd512(_mm_loadu_pd(p.kicks + 2 * static_cast<std::size_t>(l[0])));
      kicks = _mm512_insertf64x2(kicks, _mm_loadu_pd(p.kicks + 2 * static_cast<std::size_t>(l[1])), 1);
      kicks = _mm512_insertf64x2(kicks, _mm_loadu_pd(p.kicks + 2 * static_cast<std::size_t>(l[2])), 2);
      kicks = _mm512_insertf64x2(kicks, _mm_loadu_pd(p.kicks + 2 * static_cast<std::size_t>(l[3])), 3);
    }
    const __m512d dv = _mm512_sub_pd(kicks, mean);
    const __m512d energy = _mm512_add_pd(pair_sum(_mm512_mul_pd(v, dv)), _mm512_mul_pd(half, pair_sum(_mm512_mul_pd(dv, dv))));
    for (int j = 0; j < 4; ++j) sums = _mm512_add_pd(sums, _mm512_permutex2var_pd(dv, to_sums[j], energy));
    v = _mm512_add_pd(v, dv);
    speed2 = _mm512_max_pd(speed2, pair_sum(_mm512_mul_pd(v, v)));
    _mm_storeu_pd(r + DriftKickDisks::kV, lane<0>(v));
    _mm_storeu_pd(r + S + DriftKickDisks::kV, lane<1>(v));
    _mm_storeu_pd(r + 2 * S + DriftKickDisks::kV, lane<2>(v));
    _mm_storeu_pd(r + 3 * S + DriftKickDisks::kV, lane<3>(v));
    if (p.clear_cross)
      for (int j = 0; j < 4; ++j) r[j * S + DriftKickDisks::kCrossTime] = never;
  }
  alignas(64) double out[8];
  _mm512_store_pd(out, sums);
  double e = out[2], m0 = out[0], m1 = out[1], s2 = _mm512_reduce_max_pd(speed2);
  for (std::size_t i = blocks; i < p.n; ++i) kick_one(p, i, e, m0, m1, s2);
  p.energy = e, p.momentum[0] = m0, p.momentum[1] = m1, p.speed2 = s2;
}
#undef KICKGAS_AVX512
#pragma GCC diagnostic pop
#endif

}  // namespace

bool DriftKickDisks::kernel_available(Kernel kernel) {
  switch (kernel) {
    case Kernel::Portable: return true;
#if defined(__x86_64__)
    case Kernel::Avx512: return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq");
#else
    case Kernel::Avx512: return false;
#endif
  }
  return false;
}

DriftKickDisks::Kernel DriftKickDisks::best_kernel() {
  static const Kernel best = kernel_available(Kernel::Avx512) ? Kernel::Avx512 : Kernel::Portable;
  return best;
}

void DriftKickDisks::run(Kernel kernel) {
  outside_count = 0;
  mean[0] = mean[1] = 0.0;
#if defined(__x86_64__)
  if (kernel == Kernel::Avx512) return run_avx512(*this);
#endif
  (void)kernel;
  run_portable(*this);
}

}  // namespace kickgas
