#pragma once
// Counter-based random streams (Random123 Philox4x64-10).
//
// A stream is keyed by (seed, point, replica, purpose). Every random number a replica uses
// comes from its own streams, so the numbers never depend on which MPI rank runs the replica
// or in which order replicas run. Philox at counter b seeds block b: 4096 words from
// xoshiro256++, several times cheaper per word than Philox itself. The state is (block, words
// used), which makes checkpoints exact: restore reseeds the block and skips the used words.
#include <Random123/philox.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>

namespace kickgas {

// The one registry of purposes. Add new purposes at the end; never renumber.
enum class StreamPurpose : std::uint8_t {
  InitialPositions = 1,
  InitialVelocities = 2,
  SynchronousKicks = 3,  // drawn by BulkNormalStream (bulk_normals.hpp), not RandomStream
  PoissonKickTimes = 4,
  PoissonKickValues = 5,
  CollapseGuard = 6,
  PairScene = 7,  // kickgas pair: first collisions, kicks and interruption clocks of the trials
  BridgeSummaries = 8,    // bridge engine: each window's kick-path summaries (BulkNormalStream, from 0.4.0)
  BridgeRefinements = 9,  // bridge engine: the midpoints of the kick paths (normals_at, by vertex)
};

struct StreamKey {
  std::uint64_t seed = 0;
  std::uint32_t point = 0;    // index of the (alpha, phi) point
  std::uint32_t replica = 0;  // replica number within the point
};

// The Philox key of the stream (seed, point, replica, purpose).
inline r123::Philox4x64::key_type philox_key(const StreamKey& key, StreamPurpose purpose) {
  return {{key.seed, (std::uint64_t{static_cast<std::uint8_t>(purpose)} << 56) |
                         (std::uint64_t{key.point & 0xffffffu} << 32) | key.replica}};
}

// One step of xoshiro256++ (Blackman & Vigna) on the state (s0, s1, s2, s3): the output word.
// Separate references, so that a caller can keep the state in registers or in SIMD lanes.
inline std::uint64_t xoshiro256pp_step(std::uint64_t& s0, std::uint64_t& s1, std::uint64_t& s2, std::uint64_t& s3) {
  const std::uint64_t result = std::rotl(s0 + s3, 23) + s0;
  const std::uint64_t t = s1 << 17;
  s2 ^= s0;
  s3 ^= s1;
  s1 ^= s2;
  s0 ^= s3;
  s2 ^= t;
  s3 = std::rotl(s3, 45);
  return result;
}

// A ziggurat's rare path (RandomStream's and BulkNormalStream's), for a word that fell outside
// the rectangle of its layer, which spans heights f[layer]..f[layer + 1] with width x[layer]:
// layer 0 is the tail beyond R = x[1], drawn by Marsaglia's exponential method; any other layer
// accepts x under the density's wedge. The deviate, or NaN if rejected (a new word is needed).
template <class Table, class Uniform>
double ziggurat_rare_path(const Table& x_of, const Table& f, std::size_t layer, double sign, double x, Uniform&& uniform) {
  if (layer == 0) {
    double a, e;
    do {
      a = -std::log(uniform()) / x_of[1];
      e = -std::log(uniform());
    } while (2.0 * e < a * a);
    return sign * (x_of[1] + a);
  }
  const double y = f[layer] + uniform() * (f[layer + 1] - f[layer]);
  if (y < std::exp(-0.5 * x * x)) return sign * x;
  return std::numeric_limits<double>::quiet_NaN();
}

class RandomStream {
 public:
  using Philox = r123::Philox4x64;
  static constexpr std::uint32_t kBlockWords = 4096;  // words per Philox-seeded block

  RandomStream() = default;
  RandomStream(const StreamKey& key, StreamPurpose purpose) {
    const Philox::key_type k = philox_key(key, purpose);
    key_ = {k[0], k[1]};
  }

  // Uniform in the open interval (0, 1): 53 random bits, never exactly 0 or 1.
  double uniform() {
    // Through int64: the unsigned conversion is several times slower on x86-64.
    const auto bits = static_cast<std::int64_t>(next_word() >> 11);
    return (static_cast<double>(bits) + 0.5) * 0x1.0p-53;
  }

  // Standard normal deviate: Marsaglia & Tsang's ziggurat with 256 layers. One 64-bit word
  // per deviate in 99% of cases (layer index, sign and a 53-bit uniform), no transcendental
  // function on that path; kicks make normal deviates the hottest loop of the code.
  double normal() {
    const ZigguratTables& z = *tables_;
    while (true) {
      const std::uint64_t u = next_word();
      // Bits 0-7: layer, bit 8: sign, bits 11-63: the uniform. The common case (inside the
      // layer's rectangle) is an integer compare and one signed multiply: no sign branch,
      // which would mispredict every other deviate.
      const std::uint64_t bits = u >> 11;
      const int layer = static_cast<int>(u & 0xff);
      if (bits < z.inside[layer]) return static_cast<double>(static_cast<std::int64_t>(bits)) * z.signed_width[u & 0x1ff];
      const double sign = static_cast<double>(1 - static_cast<int>((u >> 7) & 2));
      const double x = static_cast<double>(static_cast<std::int64_t>(bits)) * 0x1.0p-53 * z.x[layer];
      if (const double r = rare_normal(layer, sign, x); r == r) return r;  // NaN: rejected, draw again
    }
  }

  // out[k] = scale * (a standard normal deviate) for k < n: the same numbers as n calls of
  // normal(), but the generator state stays in registers for the common path (the kicks draw
  // N * d deviates at a time, and this is their hot loop).
  void fill_normal(double* out, std::size_t n, double scale) {
    const ZigguratTables& z = *tables_;
    std::uint64_t s0 = block_[0], s1 = block_[1], s2 = block_[2], s3 = block_[3];
    std::uint32_t used = word_index_;
    for (std::size_t k = 0; k < n; ++k) {
      if (used == kBlockWords) {  // every 4096 words: hand over to the member path to reseed
        block_ = {s0, s1, s2, s3};
        word_index_ = used;
        out[k] = scale * normal();
        s0 = block_[0], s1 = block_[1], s2 = block_[2], s3 = block_[3];
        used = word_index_;
        continue;
      }
      const std::uint64_t u = xoshiro256pp_step(s0, s1, s2, s3);
      ++used;
      const std::uint64_t bits = u >> 11;  // as in normal()
      const int layer = static_cast<int>(u & 0xff);
      if (bits < z.inside[layer]) {
        out[k] = scale * (static_cast<double>(static_cast<std::int64_t>(bits)) * z.signed_width[u & 0x1ff]);
        continue;
      }
      const double sign = static_cast<double>(1 - static_cast<int>((u >> 7) & 2));
      const double x = static_cast<double>(static_cast<std::int64_t>(bits)) * 0x1.0p-53 * z.x[layer];
      // Rare (about 1%): the tail or a wedge. Finish this deviate as normal() would.
      block_ = {s0, s1, s2, s3};
      word_index_ = used;
      out[k] = scale * finish_normal(u, sign, x);
      s0 = block_[0], s1 = block_[1], s2 = block_[2], s3 = block_[3];
      used = word_index_;
    }
    block_ = {s0, s1, s2, s3};
    word_index_ = used;
  }

  // Exponential deviate with unit mean.
  double exponential() { return -std::log(uniform()); }

  // n <= 8 standard normal deviates keyed by `counter` alone, for draws made in any order (the
  // bridge engine's midpoints): the words of Philox blocks (counter, 0, b) for b = 0, 1 through
  // the ziggurat's fast path, one word per deviate; a word on the rare path finishes there
  // (or is redrawn) with words of the xoshiro stream seeded by block (counter, 1, 0), as normal()
  // would. One Philox call per four deviates, and no stream state kept: the stream's own state
  // is untouched.
  void normals_at(std::uint64_t counter, double* out, int n) const { normals_at_impl(counter, out, n); }
  // The same for a count N known at compile time (the bridge engine's 2 d): the loop unrolled,
  // the Philox words in registers, the rare path out of line.
  template <int N>
  void normals_at(std::uint64_t counter, double* out) const {
    static_assert(N >= 1 && N <= 8);
    normals_at_impl(counter, out, std::integral_constant<int, N>{});
  }

  // The complete state, for checkpoints.
  struct State {
    std::uint64_t counter = 0;
    std::uint32_t word_index = kBlockWords;
  };
  State state() const { return {counter_, word_index_}; }
  void restore(const State& s) {
    counter_ = s.counter;
    word_index_ = s.word_index;
    if (word_index_ < kBlockWords) {
      seed_block(counter_ - 1);
      for (std::uint32_t w = 0; w < word_index_; ++w) xoshiro_next();
    }
  }

 private:
  template <class Count>
  [[gnu::always_inline]] inline void normals_at_impl(std::uint64_t counter, double* out, Count n) const {
    const ZigguratTables& z = *tables_;
    const Philox::key_type key = {{key_[0], key_[1]}};
    Philox::ctr_type words{};
    RandomStream rare;  // seeded on first use
    bool rare_seeded = false;
    for (int k = 0; k < n; ++k) {
      if (k % 4 == 0) words = Philox()({{counter, 0, static_cast<std::uint64_t>(k / 4), 0}}, key);
      const std::uint64_t u = words[k % 4];
      const std::uint64_t bits = u >> 11;
      const int layer = static_cast<int>(u & 0xff);
      if (bits < z.inside[layer]) [[likely]] {
        out[k] = static_cast<double>(static_cast<std::int64_t>(bits)) * z.signed_width[u & 0x1ff];
        continue;
      }
      out[k] = rare_at(counter, u, rare, rare_seeded);
    }
  }
  // normals_at's rare path for word u: the stream seeded by block (counter, 1, 0) on first use.
  [[gnu::noinline]] double rare_at(std::uint64_t counter, std::uint64_t u, RandomStream& rare, bool& seeded) const {
    const ZigguratTables& z = *tables_;
    if (!seeded) {
      rare.key_ = key_;
      const Philox::ctr_type seed = Philox()({{counter, 1, 0, 0}}, Philox::key_type{{key_[0], key_[1]}});
      for (int w = 0; w < 4; ++w) rare.block_[w] = seed[w];
      if ((rare.block_[0] | rare.block_[1] | rare.block_[2] | rare.block_[3]) == 0) rare.block_[0] = 1;
      rare.counter_ = ~std::uint64_t{0};  // (never reseeded: 4096 words are far more than a vertex needs)
      rare.word_index_ = 0;
      seeded = true;
    }
    const std::uint64_t bits = u >> 11;
    const int layer = static_cast<int>(u & 0xff);
    const double sign = static_cast<double>(1 - static_cast<int>((u >> 7) & 2));
    const double x = static_cast<double>(static_cast<std::int64_t>(bits)) * 0x1.0p-53 * z.x[layer];
    return rare.finish_normal(u, sign, x);
  }
  struct ZigguratTables {
    std::array<double, 257> x;  // layer i spans heights f[i]..f[i+1] with width x[i]
    std::array<double, 257> f;  // f[i] = exp(-x[i]^2 / 2)
    // The fast path: a 53-bit uniform b gives x = b 2^-53 x[i], inside the rectangle below
    // layer i + 1 when b < inside[i] = floor(2^53 x[i+1] / x[i]); signed_width[i + 256 s] =
    // (-1)^s x[i] 2^-53 (exact: a power-of-2 scaling), so b * signed_width is that x, signed.
    std::array<std::uint64_t, 256> inside;
    std::array<double, 512> signed_width;
  };
  // Built once; immutable and shared by all streams (no state).
  static const ZigguratTables& ziggurat_tables() {
    static const ZigguratTables tables = [] {
      constexpr double R = 3.6541528853610088;      // start of the tail
      constexpr double area = 0.00492867323399;     // area of every layer
      ZigguratTables t{};
      const auto f = [](double x) { return std::exp(-0.5 * x * x); };
      t.x[0] = area / f(R);
      t.x[1] = R;
      for (int i = 1; i < 255; ++i) t.x[i + 1] = std::sqrt(-2.0 * std::log(area / t.x[i] + f(t.x[i])));
      t.x[256] = 0.0;
      for (int i = 0; i < 257; ++i) t.f[i] = f(t.x[i]);
      for (int i = 0; i < 256; ++i) {
        t.inside[i] = static_cast<std::uint64_t>(std::floor(0x1.0p53 * (t.x[i + 1] / t.x[i])));
        t.signed_width[i] = t.x[i] * 0x1.0p-53;
        t.signed_width[i + 256] = -t.x[i] * 0x1.0p-53;
      }
      return t;
    }();
    return tables;
  }

  // The ziggurat's rare path for the word that gave (layer, sign, x): the deviate, or NaN if
  // it is rejected and a new word must be drawn.
  double rare_normal(int layer, double sign, double x) {
    return ziggurat_rare_path(tables_->x, tables_->f, static_cast<std::size_t>(layer), sign, x, [this] { return uniform(); });
  }
  // Completes a deviate whose first word fell on the rare path, exactly as normal() does.
  double finish_normal(std::uint64_t u, double sign, double x) {
    if (const double r = rare_normal(static_cast<int>(u & 0xff), sign, x); r == r) return r;
    return normal();
  }

  std::uint64_t next_word() {
    if (word_index_ == kBlockWords) {
      seed_block(counter_);
      ++counter_;
      word_index_ = 0;
    }
    ++word_index_;
    return xoshiro_next();
  }
  void seed_block(std::uint64_t counter) {
    const Philox::ctr_type ctr = {{counter, 0, 0, 0}};
    const Philox::key_type key = {{key_[0], key_[1]}};
    const Philox::ctr_type out = Philox()(ctr, key);
    for (int k = 0; k < 4; ++k) block_[k] = out[k];
    if ((block_[0] | block_[1] | block_[2] | block_[3]) == 0) block_[0] = 1;  // never all zero
  }
  // xoshiro256++ (Blackman & Vigna); block_ is its state.
  std::uint64_t xoshiro_next() { return xoshiro256pp_step(block_[0], block_[1], block_[2], block_[3]); }

  const ZigguratTables* tables_ = &ziggurat_tables();
  std::array<std::uint64_t, 2> key_{};
  std::array<std::uint64_t, 4> block_{};
  std::uint64_t counter_ = 0;
  std::uint32_t word_index_ = kBlockWords;
};

}  // namespace kickgas
