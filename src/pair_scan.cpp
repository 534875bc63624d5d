// CellScan2D: the pair list's interior-cell scan for disks in AVX-512 (pair_scan.hpp).
#include "kickgas/pair_scan.hpp"

#include <algorithm>
#include <stdexcept>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace kickgas {

#if defined(__x86_64__)
#define KICKGAS_AVX512 gnu::target("avx512f,avx512dq")

namespace {

// The candidates b in [b, end) (b <= end) of the particle at (xa, ya) with index ia (in the
// pairs' lower half-words, as std::array<int, 2>{ia, ib} lies in memory): eight at a time, the
// lanes past the end read (the arrays' padding) but never kept.
[[KICKGAS_AVX512, gnu::always_inline]] inline std::size_t scan_run(const CellScan2D& s, int b, int end, __m512d xa,
                                                                     __m512d ya, __m512i ia, std::int32_t* out,
                                                                     std::size_t found) {
  const __m512i even = _mm512_setr_epi64(0, 2, 4, 6, 8, 10, 12, 14), odd = _mm512_setr_epi64(1, 3, 5, 7, 9, 11, 13, 15);
  const __m512d reach2 = _mm512_set1_pd(s.reach2);
  // (At least one pass, empty runs too, with nothing kept: a test of the run's length first was
  // mispredicted as often as the loop ends of the plain loop.)
  do {
    const unsigned n = static_cast<unsigned>(std::min(8, end - b));
    const auto valid = static_cast<__mmask8>((1u << n) - 1u);
    const __m512d lo = _mm512_loadu_pd(s.sorted + 2 * b);
    const __m512d hi = _mm512_loadu_pd(s.sorted + 2 * b + 8);
    const __m512d dx = _mm512_sub_pd(xa, _mm512_permutex2var_pd(lo, even, hi));
    const __m512d dy = _mm512_sub_pd(ya, _mm512_permutex2var_pd(lo, odd, hi));
    const __m512d d2 = _mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy));
    const __mmask8 keep = _mm512_mask_cmp_pd_mask(valid, d2, reach2, _CMP_LT_OQ);
    // (maskz forms throughout: the plain ones start from undefined registers, which GCC warns of)
    const __m256i ids = _mm512_maskz_extracti64x4_epi64(0xf, _mm512_loadu_si512(s.order + b), 0);
    const __m512i pairs = _mm512_or_si512(ia, _mm512_maskz_slli_epi64(0xff, _mm512_maskz_cvtepu32_epi64(0xff, ids), 32));
    _mm512_storeu_si512(out + 2 * found, _mm512_maskz_compress_epi64(keep, pairs));
    found += static_cast<std::size_t>(__builtin_popcount(keep));
  } while ((b += 8) < end);
  return found;
}

[[KICKGAS_AVX512, gnu::noinline]] int row_avx512(const CellScan2D& s, int a, int end, std::int32_t* out,
                                                 std::size_t capacity, std::size_t& found_out) {
  std::size_t found = found_out;
  for (; a < end; ++a) {
    const int c = s.cell_of[a], run_end = s.start[c + 2];
    const int row_first = s.start[c + s.side - 1], row_end = s.start[c + s.side + 2];
    if (found + static_cast<std::size_t>(run_end - a - 1 + row_end - row_first) + CellScan2D::kSlack > capacity) break;
    const __m512d xa = _mm512_set1_pd(s.sorted[2 * a]), ya = _mm512_set1_pd(s.sorted[2 * a + 1]);
    const __m512i ia = _mm512_set1_epi64(static_cast<std::uint32_t>(s.order[a]));
    found = scan_run(s, a + 1, run_end, xa, ya, ia, out, found);
    found = scan_run(s, row_first, row_end, xa, ya, ia, out, found);
  }
  found_out = found;
  return a;  // (GCC puts a vzeroupper before the return: tests/check_vzeroupper.py checks it)
}

}  // namespace

int CellScan2D::row(int a, int end, std::int32_t* out, std::size_t capacity, std::size_t& found) const {
  return row_avx512(*this, a, end, out, capacity, found);
}
#undef KICKGAS_AVX512

bool CellScan2D::available() {
  static const bool yes = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq");
  return yes;
}
#else
bool CellScan2D::available() { return false; }
int CellScan2D::row(int, int, std::int32_t*, std::size_t, std::size_t&) const {
  throw std::logic_error("CellScan2D::row needs an x86-64 processor with AVX-512");
}
#endif

}  // namespace kickgas
