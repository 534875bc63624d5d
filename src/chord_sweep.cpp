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

// Eight doubles at from[index[k]] (masked, from zero: the plain gather starts from an undefined
// register, which GCC warns of).
[[KICKGAS_AVX512, gnu::always_inline]] inline __m512d gather(__m256i index, const double* from) {
  return _mm512_mask_i32gather_pd(_mm512_setzero_pd(), 0xff, index, from, 8);
}

[[KICKGAS_AVX512, gnu::noinline]] std::size_t run_avx512(const ChordSweep2D& s) {
  const std::size_t blocks = s.count / 8 * 8;
  const __m512d box = _mm512_set1_pd(s.box), inv_box = _mm512_set1_pd(s.inv_box), round = _mm512_set1_pd(kRound);
  const __m512d one = _mm512_set1_pd(1.0), margin = _mm512_set1_pd(s.margin), zero = _mm512_setzero_pd();
  const __m512d minus_two = _mm512_set1_pd(-2.0), span = _mm512_set1_pd(s.span);
  const __m256i stride = _mm256_set1_epi32(static_cast<int>(s.stride));
  const __m512i lane = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 0, 0, 0, 0, 0, 0, 0, 0);
  // (the pairs' 16 ints, first and second interleaved: the even and the odd ones)
  const __m512i even = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 0, 0, 0, 0, 0, 0, 0, 0);
  const __m512i odd = _mm512_setr_epi32(1, 3, 5, 7, 9, 11, 13, 15, 0, 0, 0, 0, 0, 0, 0, 0);
  std::size_t kept = 0;
  for (std::size_t p = 0; p < blocks; p += 8) {
    const __m512i both = _mm512_loadu_si512(s.pairs + 2 * p);
    const __m256i first = _mm512_maskz_extracti64x4_epi64(0xf, _mm512_maskz_permutexvar_epi32(0xffff, even, both), 0);
    const __m256i second = _mm512_maskz_extracti64x4_epi64(0xf, _mm512_maskz_permutexvar_epi32(0xffff, odd, both), 0);
    const __m256i bi = _mm256_mullo_epi32(_mm256_min_epi32(first, second), stride);
    const __m256i ci = _mm256_mullo_epi32(_mm256_max_epi32(first, second), stride);
    const double* base = s.bodies;
    const __m512d bx = gather(bi, base), by = gather(bi, base + 1);
    const __m512d cx = gather(ci, base), cy = gather(ci, base + 1);
    const __m512d d0 = _mm512_sub_pd(bx, cx), d1 = _mm512_sub_pd(by, cy);
    const __m512d r0 = _mm512_sub_pd(d0, _mm512_mul_pd(box, _mm512_sub_pd(_mm512_add_pd(_mm512_mul_pd(d0, inv_box), round), round)));
    const __m512d r1 = _mm512_sub_pd(d1, _mm512_mul_pd(box, _mm512_sub_pd(_mm512_add_pd(_mm512_mul_pd(d1, inv_box), round), round)));
    const __m512d bdev = gather(bi, base + 4), cdev = gather(ci, base + 4);
    const __m512d reach = _mm512_add_pd(_mm512_add_pd(_mm512_add_pd(one, bdev), cdev), margin);
    const __m512d gap = _mm512_sub_pd(_mm512_add_pd(_mm512_mul_pd(r0, r0), _mm512_mul_pd(r1, r1)), _mm512_mul_pd(reach, reach));
    const __m512d w0 = _mm512_sub_pd(gather(bi, base + 2), gather(ci, base + 2));
    const __m512d w1 = _mm512_sub_pd(gather(bi, base + 3), gather(ci, base + 3));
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
