// BulkNormalStream: the lanes, the ziggurat tables and the fast-path kernels.
#include "kickgas/bulk_normals.hpp"
#include "kickgas/cpu_features.hpp"

#include <bit>
#include <cmath>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace kickgas {
namespace {

// Marsaglia & Tsang's ziggurat with 1024 layers, on 64-bit words laid out as: bits 0-9 the
// layer, bit 10 the sign, bits 12-63 a 52-bit uniform b (so that b converts to a double exactly
// without AVX-512's 64-bit conversion: b + 2^52 has b as its mantissa). With 1024 layers 99.57 %
// of the words are inside their layer's rectangle (256 layers: 98.5 %); the table is 16 KB.
constexpr int kLayers = 1024;
constexpr std::uint64_t kLayerMask = kLayers - 1;
constexpr int kSignShift = 63 - 10;  // bit 10 to bit 63
constexpr std::uint64_t kSignBit = std::uint64_t{1} << 63;
constexpr std::uint64_t kTwo52 = 0x4330000000000000;  // the bits of 2^52

struct Ziggurat {
  std::array<double, kLayers + 1> x;  // layer i spans heights f[i]..f[i+1] with width x[i]
  std::array<double, kLayers + 1> f;  // f[i] = exp(-x[i]^2 / 2)
  // The fast path's table, one 16-byte entry per layer (one load gives both): b 2^-52 x[i] is
  // inside the rectangle below layer i + 1 when b < inside = floor(2^52 x[i+1] / x[i]);
  // width = x[i] 2^-52 (exact: a power-of-2 scaling).
  struct alignas(16) Layer {
    double width;
    std::int64_t inside;
  };
  std::array<Layer, kLayers> layer;
};

const Ziggurat& ziggurat() {
  static const Ziggurat table = [] {
    // The tail's start R and the layers' area V = R f(R) + int_R^inf f: the root of the
    // recursion x[i+1] = f^-1(V / x[i] + f(x[i])) reaching the top (f = 1) at layer 1024
    // (solved with 40 digits; for 256 layers the same gives Marsaglia & Tsang's 3.6541528853610088).
    constexpr double R = 4.038849846109504523;
    constexpr double area = 0.001226324646353088073;
    Ziggurat t{};
    const auto f = [](double x) { return std::exp(-0.5 * x * x); };
    t.x[0] = area / f(R);
    t.x[1] = R;
    for (int i = 1; i < kLayers - 1; ++i) t.x[i + 1] = std::sqrt(-2.0 * std::log(area / t.x[i] + f(t.x[i])));
    t.x[kLayers] = 0.0;
    for (int i = 0; i <= kLayers; ++i) t.f[i] = f(t.x[i]);
    for (int i = 0; i < kLayers; ++i)
      t.layer[i] = {t.x[i] * 0x1.0p-52, static_cast<std::int64_t>(std::floor(0x1.0p52 * (t.x[i + 1] / t.x[i])))};
    return t;
  }();
  return table;
}

using Lanes = std::array<std::array<std::uint64_t, BulkNormalStream::kLanes>, 4>;
using RareMask = std::array<std::uint64_t, BulkNormalStream::kChunk / 64>;

// A kernel advances the lanes by kChunkSteps words and writes deviate kLanes s + l (step s,
// lane l): scale times the signed fast-path value, or, where the word is off the fast path, the
// word itself (its bits in the double) with bit k of `rare` set. The SIMD kernels first write
// the words (a pure SIMD loop), then read each word's layer entry with a scalar load (on this
// code's test machine a hardware gather of 8 doubles costs 16 cycles, 8 loads about 3).
void chunk_portable(Lanes& s, double* out, RareMask& rare, const Ziggurat& z, double scale) {
  rare.fill(0);
  for (int step = 0; step < BulkNormalStream::kChunkSteps; ++step)
    for (int l = 0; l < BulkNormalStream::kLanes; ++l) {
      const std::uint64_t u = xoshiro256pp_step(s[0][l], s[1][l], s[2][l], s[3][l]);
      const int k = step * BulkNormalStream::kLanes + l;
      const auto b = static_cast<std::int64_t>(u >> 12);
      const Ziggurat::Layer& e = z.layer[u & kLayerMask];
      if (b < e.inside) {
        const double x = static_cast<double>(b) * e.width;
        out[k] = scale * std::bit_cast<double>(std::bit_cast<std::uint64_t>(x) ^ ((u << kSignShift) & kSignBit));
      } else {
        out[k] = std::bit_cast<double>(u);
        rare[k / 64] |= std::uint64_t{1} << (k % 64);
      }
    }
}

#if defined(__x86_64__)
// GCC 12's AVX-512 headers set "undefined" registers that -Wuninitialized reports at every use.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
// (Helpers rather than lambdas: a lambda does not inherit its function's target.)
[[gnu::target("avx2"), gnu::always_inline]] inline __m256i rotl_avx2(__m256i v, int k) {
  return _mm256_or_si256(_mm256_slli_epi64(v, k), _mm256_srli_epi64(v, 64 - k));
}
[[gnu::target("avx2"), gnu::always_inline]] inline __m256d pair_avx2(const Ziggurat& z, const std::uint64_t* w, int a, int b) {
  return _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_load_pd(&z.layer[w[a] & kLayerMask].width)),
                              _mm_load_pd(&z.layer[w[b] & kLayerMask].width), 1);
}

// The words eight lanes at a time (two registers per state word: sixteen would spill), then the
// values four at a time.
[[gnu::target("avx2")]] void chunk_avx2(Lanes& s, double* out, RareMask& rare, const Ziggurat& z, double scale) {
  auto* const words = reinterpret_cast<std::uint64_t*>(out);
  for (int group = 0; group < BulkNormalStream::kLanes; group += 8) {
    __m256i s0[2], s1[2], s2[2], s3[2];
    const auto at = [&](int w, int h) { return reinterpret_cast<__m256i*>(s[w].data() + group + 4 * h); };
    for (int h = 0; h < 2; ++h)
      s0[h] = _mm256_load_si256(at(0, h)), s1[h] = _mm256_load_si256(at(1, h)), s2[h] = _mm256_load_si256(at(2, h)),
      s3[h] = _mm256_load_si256(at(3, h));
    for (int step = 0; step < BulkNormalStream::kChunkSteps; ++step)
      for (int h = 0; h < 2; ++h) {
        const __m256i u = _mm256_add_epi64(rotl_avx2(_mm256_add_epi64(s0[h], s3[h]), 23), s0[h]);
        const __m256i t = _mm256_slli_epi64(s1[h], 17);
        s2[h] = _mm256_xor_si256(s2[h], s0[h]);
        s3[h] = _mm256_xor_si256(s3[h], s1[h]);
        s1[h] = _mm256_xor_si256(s1[h], s2[h]);
        s0[h] = _mm256_xor_si256(s0[h], s3[h]);
        s2[h] = _mm256_xor_si256(s2[h], t);
        s3[h] = rotl_avx2(s3[h], 45);
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(words + step * BulkNormalStream::kLanes + group + 4 * h), u);
      }
    for (int h = 0; h < 2; ++h)
      _mm256_store_si256(at(0, h), s0[h]), _mm256_store_si256(at(1, h), s1[h]), _mm256_store_si256(at(2, h), s2[h]),
      _mm256_store_si256(at(3, h), s3[h]);
  }
  const __m256i sign_bit = _mm256_set1_epi64x(static_cast<long long>(kSignBit));
  const __m256i two52_bits = _mm256_set1_epi64x(static_cast<long long>(kTwo52));
  const __m256d two52 = _mm256_set1_pd(0x1.0p52), scale4 = _mm256_set1_pd(scale);
  for (std::uint32_t k = 0; k < BulkNormalStream::kChunk; k += 4) {
    const std::uint64_t* const w = words + k;
    const __m256i u = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(w));
    // Entries (width, inside) of words 0, 2 and 1, 3: the unpacks give widths and thresholds in order.
    const __m256d even = pair_avx2(z, w, 0, 2), odd = pair_avx2(z, w, 1, 3);
    const __m256d width = _mm256_unpacklo_pd(even, odd);
    const __m256i inside = _mm256_castpd_si256(_mm256_unpackhi_pd(even, odd));
    const __m256i b = _mm256_srli_epi64(u, 12);
    const __m256i accept = _mm256_cmpgt_epi64(inside, b);
    const __m256d bd = _mm256_sub_pd(_mm256_castsi256_pd(_mm256_or_si256(b, two52_bits)), two52);  // = b, exactly
    const __m256i sign = _mm256_and_si256(_mm256_slli_epi64(u, kSignShift), sign_bit);
    const __m256d x = _mm256_castsi256_pd(_mm256_xor_si256(_mm256_castpd_si256(_mm256_mul_pd(bd, width)), sign));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + k), _mm256_blendv_epi8(u, _mm256_castpd_si256(_mm256_mul_pd(scale4, x)), accept));
    const auto off = static_cast<std::uint64_t>(~_mm256_movemask_pd(_mm256_castsi256_pd(accept)) & 0xf);
    if (k % 64 == 0) rare[k / 64] = 0;
    rare[k / 64] |= off << (k % 64);
  }
}

[[gnu::target("avx512f,avx512dq"), gnu::always_inline]] inline __m512d entries_avx512(const Ziggurat& z, const std::uint64_t* w, int first) {
  const auto entry = [&](int j) { return _mm_load_pd(&z.layer[w[j] & kLayerMask].width); };
  __m512d v = _mm512_castpd128_pd512(entry(first));
  v = _mm512_insertf64x2(v, entry(first + 2), 1);
  v = _mm512_insertf64x2(v, entry(first + 4), 2);
  return _mm512_insertf64x2(v, entry(first + 6), 3);
}

// The words of all 32 lanes at once (four independent chains per state word hide the latency
// of the xoshiro steps), then the values eight at a time.
[[gnu::target("avx512f,avx512dq")]] void chunk_avx512(Lanes& s, double* out, RareMask& rare, const Ziggurat& z, double scale) {
  constexpr int G = BulkNormalStream::kLanes / 8;
  auto* const words = reinterpret_cast<std::uint64_t*>(out);
  __m512i s0[G], s1[G], s2[G], s3[G];
  for (int g = 0; g < G; ++g)
    s0[g] = _mm512_load_si512(s[0].data() + 8 * g), s1[g] = _mm512_load_si512(s[1].data() + 8 * g),
    s2[g] = _mm512_load_si512(s[2].data() + 8 * g), s3[g] = _mm512_load_si512(s[3].data() + 8 * g);
  for (int step = 0; step < BulkNormalStream::kChunkSteps; ++step)
    for (int g = 0; g < G; ++g) {
      const __m512i u = _mm512_add_epi64(_mm512_rol_epi64(_mm512_add_epi64(s0[g], s3[g]), 23), s0[g]);
      const __m512i t = _mm512_slli_epi64(s1[g], 17);
      s2[g] = _mm512_xor_si512(s2[g], s0[g]);
      s3[g] = _mm512_xor_si512(s3[g], s1[g]);
      s1[g] = _mm512_xor_si512(s1[g], s2[g]);
      s0[g] = _mm512_xor_si512(s0[g], s3[g]);
      s2[g] = _mm512_xor_si512(s2[g], t);
      s3[g] = _mm512_rol_epi64(s3[g], 45);
      _mm512_storeu_si512(words + step * BulkNormalStream::kLanes + 8 * g, u);
    }
  for (int g = 0; g < G; ++g)
    _mm512_store_si512(s[0].data() + 8 * g, s0[g]), _mm512_store_si512(s[1].data() + 8 * g, s1[g]),
    _mm512_store_si512(s[2].data() + 8 * g, s2[g]), _mm512_store_si512(s[3].data() + 8 * g, s3[g]);
  const __m512i sign_bit = _mm512_set1_epi64(static_cast<long long>(kSignBit));
  const __m512d scale8 = _mm512_set1_pd(scale);
  for (std::uint32_t k = 0; k < BulkNormalStream::kChunk; k += 8) {
    const std::uint64_t* const w = words + k;
    const __m512i u = _mm512_loadu_si512(w);
    // Entries (width, inside) of words 0, 2, 4, 6 and 1, 3, 5, 7: the unpacks give widths and
    // thresholds in order.
    const __m512d even = entries_avx512(z, w, 0), odd = entries_avx512(z, w, 1);
    const __m512d width = _mm512_unpacklo_pd(even, odd);
    const __m512i inside = _mm512_castpd_si512(_mm512_unpackhi_pd(even, odd));
    const __m512i b = _mm512_srli_epi64(u, 12);
    const __mmask8 accept = _mm512_cmplt_epi64_mask(b, inside);
    const __m512i sign = _mm512_and_si512(_mm512_slli_epi64(u, kSignShift), sign_bit);
    const __m512d x = _mm512_castsi512_pd(_mm512_xor_si512(_mm512_castpd_si512(_mm512_mul_pd(_mm512_cvtepi64_pd(b), width)), sign));
    _mm512_storeu_si512(out + k, _mm512_mask_blend_epi64(accept, u, _mm512_castpd_si512(_mm512_mul_pd(scale8, x))));
    const auto off = static_cast<std::uint64_t>(static_cast<std::uint8_t>(~accept));
    if (k % 64 == 0) rare[k / 64] = 0;
    rare[k / 64] |= off << (k % 64);
  }
}
#pragma GCC diagnostic pop
#endif

}  // namespace

bool BulkNormalStream::kernel_available(Kernel kernel) { return cpu_runs(kernel); }

BulkNormalStream::Kernel BulkNormalStream::best_kernel() {
  static const Kernel best = kernel_available(Kernel::Avx512) ? Kernel::Avx512
                             : kernel_available(Kernel::Avx2) ? Kernel::Avx2
                                                              : Kernel::Portable;
  return best;
}

void BulkNormalStream::restore(const State& s) {
  counter_ = s.counter;
  chunks_ = kBlockChunks;
  pos_ = kChunk;
  if (s.used >= kBlockDeviates) return;
  seed_block(counter_ - 1);
  chunks_ = 0;
  for (std::uint32_t c = 0; c < s.used / kChunk; ++c) start_chunk(), generate_chunk(chunk_values_.data(), 1.0);
  if (s.used % kChunk != 0) {
    start_chunk();
    generate_chunk(chunk_values_.data(), 1.0);
    pos_ = s.used % kChunk;
  }
}

// Lane l of block b starts at Philox(b, l, 1), the side lane at Philox(b, kLanes, 1). (RandomStream
// uses counters (b, 0, 0): a stream of either kind never meets the other's numbers.)
void BulkNormalStream::seed_block(std::uint64_t counter) {
  const RandomStream::Philox philox;
  const auto seed = [&](std::uint64_t lane) {
    const RandomStream::Philox::ctr_type out = philox({{counter, lane, 1, 0}}, key_);
    std::array<std::uint64_t, 4> state = {out[0], out[1], out[2], out[3]};
    if ((state[0] | state[1] | state[2] | state[3]) == 0) state[0] = 1;  // never all zero
    return state;
  };
  for (int l = 0; l < kLanes; ++l) {
    const auto state = seed(static_cast<std::uint64_t>(l));
    for (int w = 0; w < 4; ++w) lanes_[w][l] = state[w];
  }
  side_ = seed(kLanes);
}

void BulkNormalStream::generate_chunk(double* out, double scale) {
  const Ziggurat& z = ziggurat();
  RareMask rare;
  switch (kernel_) {
#if defined(__x86_64__)
    case Kernel::Avx512: chunk_avx512(lanes_, out, rare, z, scale); break;
    case Kernel::Avx2: chunk_avx2(lanes_, out, rare, z, scale); break;
#endif
    default: chunk_portable(lanes_, out, rare, z, scale); break;
  }
  for (std::size_t w = 0; w < rare.size(); ++w)
    for (std::uint64_t m = rare[w]; m != 0; m &= m - 1) {
      const std::size_t k = 64 * w + static_cast<std::size_t>(std::countr_zero(m));
      out[k] = scale * finish_rare(std::bit_cast<std::uint64_t>(out[k]));
    }
}

// The ziggurat's rare path for a word off the fast path: the tail (layer 0) by Marsaglia's
// exponential method, or the wedge test; a rejected word is replaced by a whole new deviate
// from the side lane.
double BulkNormalStream::finish_rare(std::uint64_t word) {
  const Ziggurat& z = ziggurat();
  while (true) {
    const std::size_t layer = word & kLayerMask;
    const double sign = (word >> 10) & 1 ? -1.0 : 1.0;
    const auto b = static_cast<std::int64_t>(word >> 12);
    const double x = static_cast<double>(b) * z.layer[layer].width;
    if (b < z.layer[layer].inside) return sign * x;  // (a side-lane word on the fast path)
    if (const double r = ziggurat_rare_path(z.x, z.f, layer, sign, x, [this] { return side_uniform(); }); r == r) return r;
    word = side_next();
  }
}

double BulkNormalStream::side_uniform() {
  const auto bits = static_cast<std::int64_t>(side_next() >> 11);
  return (static_cast<double>(bits) + 0.5) * 0x1.0p-53;
}

std::uint64_t BulkNormalStream::side_next() { return xoshiro256pp_step(side_[0], side_[1], side_[2], side_[3]); }

}  // namespace kickgas
