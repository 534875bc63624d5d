// ChordSweep2D: the bridge engine's first sweep stage, portable and AVX-512 (same indices).
#include "kickgas/chord_sweep.hpp"

#include <algorithm>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace kickgas {

namespace {

constexpr double kRound = 0x1.8p52;  // as image_shift (kinematics.hpp): nearest integer, ties to even

// The pairs from `from` on, one at a time: the engine's expressions (minimum_image, the reach
// summed left to right, squaredNorm and dot as Eigen adds them for two components).
std::size_t portable_from(const ChordSweep2D& s, std::size_t from, std::size_t kept) {
  for (std::size_t p = from; p < s.count; ++p) {
    const std::int32_t first = s.pairs[2 * p], second = s.pairs[2 * p + 1];
    const double* b = s.bodies + static_cast<std::size_t>(std::min(first, second)) * s.stride;
    const double* c = s.bodies + static_cast<std::size_t>(std::max(first, second)) * s.stride;
    const double d0 = b[0] - c[0], d1 = b[1] - c[1];
    const double r0 = d0 - s.box * ((d0 * s.inv_box + kRound) - kRound);
    const double r1 = d1 - s.box * ((d1 * s.inv_box + kRound) - kRound);
    const double reach = 1.0 + b[4] + c[4] + s.margin;
    const double gap = (r0 * r0 + r1 * r1) - reach * reach;
    const double along = r0 * (b[2] - c[2]) + r1 * (b[3] - c[3]);
    s.kept[kept] = static_cast<std::uint32_t>(p);
    kept += static_cast<std::size_t>(static_cast<int>(gap <= 0.0) |
                                     (static_cast<int>(along < 0.0) & static_cast<int>(gap <= -2.0 * along * s.span)));
  }
  return kept;
}

#if defined(__x86_64__)
#define KICKGAS_AVX512 gnu::target("avx512f,avx512dq")

// The 128-bit lanes 0 and 2 of a then of b (even_lanes), or lanes 1 and 3 (odd_lanes).
[[KICKGAS_AVX512, gnu::always_inline]] inline __m512d even_lanes(__m512d a, __m512d b) {
  return _mm512_maskz_shuffle_f64x2(0xff, a, b, 0x88);
}
[[KICKGAS_AVX512, gnu::always_inline]] inline __m512d odd_lanes(__m512d a, __m512d b) {
  return _mm512_maskz_shuffle_f64x2(0xff, a, b, 0xdd);
}
// The fields x, y, c_x, c_y and dev (doubles 0 to 4) of eight records: each record one load,
// then transposed (five gathers, one per field, read each record's line five times: 0.94).
struct Fields {
  __m512d x, y, cx, cy, dev;
};
[[KICKGAS_AVX512, gnu::always_inline]] inline Fields fields(const double* const* record) {
  __m512d r[8];
  for (int k = 0; k < 8; ++k) r[k] = _mm512_loadu_pd(record[k]);
  // (pairs of records interleaved, then their 128-bit lanes, then again: an 8 x 8 transpose
  // without the fields past the fifth; maskz forms: the plain ones start from undefined
  // registers, which GCC warns of)
  __m512d t[8];
  for (int k = 0; k < 8; k += 2) {
    t[k] = _mm512_maskz_unpacklo_pd(0xff, r[k], r[k + 1]);      // fields 0, 2, 4, 6 of records k, k + 1
    t[k + 1] = _mm512_maskz_unpackhi_pd(0xff, r[k], r[k + 1]);  // fields 1, 3, 5, 7
  }
  const __m512d f04 = even_lanes(t[0], t[2]), f26 = odd_lanes(t[0], t[2]);  // records 0-3
  const __m512d f15 = even_lanes(t[1], t[3]), f37 = odd_lanes(t[1], t[3]);
  const __m512d g04 = even_lanes(t[4], t[6]), g26 = odd_lanes(t[4], t[6]);  // records 4-7
  const __m512d g15 = even_lanes(t[5], t[7]), g37 = odd_lanes(t[5], t[7]);
  return {even_lanes(f04, g04), even_lanes(f15, g15), even_lanes(f26, g26), even_lanes(f37, g37),
          odd_lanes(f04, g04)};
}

[[KICKGAS_AVX512, gnu::noinline]] std::size_t run_avx512(const ChordSweep2D& s) {
  const std::size_t blocks = s.count / 8 * 8;
  const __m512d box = _mm512_set1_pd(s.box), inv_box = _mm512_set1_pd(s.inv_box), round = _mm512_set1_pd(kRound);
  const __m512d one = _mm512_set1_pd(1.0), margin = _mm512_set1_pd(s.margin), zero = _mm512_setzero_pd();
  const __m512d minus_two = _mm512_set1_pd(-2.0), span = _mm512_set1_pd(s.span);
  const __m512i lane = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 0, 0, 0, 0, 0, 0, 0, 0);
  std::size_t kept = 0;
  for (std::size_t p = 0; p < blocks; p += 8) {
    const double* first[8];
    const double* second[8];
    for (int k = 0; k < 8; ++k) {
      const std::int32_t a = s.pairs[2 * (p + k)], b = s.pairs[2 * (p + k) + 1];
      first[k] = s.bodies + static_cast<std::size_t>(std::min(a, b)) * s.stride;
      second[k] = s.bodies + static_cast<std::size_t>(std::max(a, b)) * s.stride;
    }
    const Fields bf = fields(first), cf = fields(second);
    const __m512d d0 = _mm512_sub_pd(bf.x, cf.x), d1 = _mm512_sub_pd(bf.y, cf.y);
    const __m512d r0 = _mm512_sub_pd(d0, _mm512_mul_pd(box, _mm512_sub_pd(_mm512_add_pd(_mm512_mul_pd(d0, inv_box), round), round)));
    const __m512d r1 = _mm512_sub_pd(d1, _mm512_mul_pd(box, _mm512_sub_pd(_mm512_add_pd(_mm512_mul_pd(d1, inv_box), round), round)));
    const __m512d reach = _mm512_add_pd(_mm512_add_pd(_mm512_add_pd(one, bf.dev), cf.dev), margin);
    const __m512d gap = _mm512_sub_pd(_mm512_add_pd(_mm512_mul_pd(r0, r0), _mm512_mul_pd(r1, r1)), _mm512_mul_pd(reach, reach));
    const __m512d w0 = _mm512_sub_pd(bf.cx, cf.cx);
    const __m512d w1 = _mm512_sub_pd(bf.cy, cf.cy);
    const __m512d along = _mm512_add_pd(_mm512_mul_pd(r0, w0), _mm512_mul_pd(r1, w1));
    const __mmask8 touching = _mm512_cmp_pd_mask(gap, zero, _CMP_LE_OQ);
    const __mmask8 closing = _mm512_cmp_pd_mask(along, zero, _CMP_LT_OQ) &
                             _mm512_cmp_pd_mask(gap, _mm512_mul_pd(_mm512_mul_pd(minus_two, along), span), _CMP_LE_OQ);
    const __mmask16 keep = static_cast<__mmask16>(touching | closing);
    const __m512i index = _mm512_add_epi32(lane, _mm512_set1_epi32(static_cast<int>(p)));
    _mm512_mask_compressstoreu_epi32(s.kept + kept, keep, index);
    kept += static_cast<std::size_t>(__builtin_popcount(keep));
  }
  return kept;  // (the rest by run(): a tail call from here would leave the upper halves dirty)
}
#undef KICKGAS_AVX512
#endif

}  // namespace

bool ChordSweep2D::kernel_available(Kernel kernel) {
#if defined(__x86_64__)
  if (kernel == Kernel::Avx512) return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq");
#endif
  return kernel == Kernel::Portable;
}

ChordSweep2D::Kernel ChordSweep2D::best_kernel() {
  static const Kernel best = kernel_available(Kernel::Avx512) ? Kernel::Avx512 : Kernel::Portable;
  return best;
}

std::size_t ChordSweep2D::run(Kernel kernel) const {
#if defined(__x86_64__)
  if (kernel == Kernel::Avx512) return portable_from(*this, count / 8 * 8, run_avx512(*this));
#endif
  (void)kernel;
  return portable_from(*this, 0, 0);
}

}  // namespace kickgas
