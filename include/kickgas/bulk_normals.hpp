#pragma once
// Normal deviates in bulk, for the synchronous kicks (N * D deviates per kick, the hottest
// loop of the explicit engine at high K): 32 xoshiro256++ lanes advanced together, and the
// ziggurat's fast path done lane-wise, its table entries read with scalar loads (AVX-512 or
// AVX2 when the processor has them, chosen at run time; a portable kernel otherwise, giving the
// same numbers). The
// ziggurat has 1024 layers, so the rare path (0.43 % of deviates: the tail and the wedges) is
// rare indeed; it is finished one deviate at a time from a scalar side lane.
//
// Like RandomStream, the stream is keyed by (seed, point, replica, purpose), and Philox at
// counter b seeds block b (the 33 lanes; 8192 deviates), so the numbers never depend on ranks
// or on the processor, and the state (block, deviates used) makes checkpoints exact: restore
// reseeds the block and regenerates the used part (at most 16 chunks of 512).
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>

#include "kickgas/rng.hpp"

namespace kickgas {

class BulkNormalStream {
 public:
  static constexpr int kLanes = 32;  // four AVX-512 registers: enough independent chains to keep the lanes busy
  static constexpr int kChunkSteps = 16;                         // steps of all lanes per chunk
  static constexpr std::uint32_t kChunk = kLanes * kChunkSteps;  // deviates per chunk
  static constexpr std::uint32_t kBlockDeviates = 8192;          // deviates per Philox-seeded block
  static constexpr std::uint32_t kBlockChunks = kBlockDeviates / kChunk;
  // The complete state, for checkpoints: blocks seeded and deviates used of the last one.
  struct State {
    std::uint64_t counter = 0;
    std::uint32_t used = kBlockDeviates;
  };

  // The fast-path kernels; all give the same numbers (tests/test_rng.cpp compares them).
  enum class Kernel { Portable, Avx2, Avx512 };
  static bool kernel_available(Kernel kernel);
  static Kernel best_kernel();  // the fastest this processor runs

  BulkNormalStream() = default;
  BulkNormalStream(const StreamKey& key, StreamPurpose purpose, Kernel kernel = best_kernel())
      : key_(philox_key(key, purpose)), kernel_(kernel) {}

  // out[k] = scale * (a standard normal deviate) for k < n. Whole chunks go straight to out
  // (the same numbers: scale times the deviate, rounded once, either way).
  void fill_normal(double* out, std::size_t n, double scale) {
    std::size_t k = take_buffered(out, n, scale);
    for (; n - k >= kChunk; k += kChunk) {
      start_chunk();
      generate_chunk(out + k, scale);
    }
    if (k < n) {
      start_chunk();
      generate_chunk(chunk_values_.data(), 1.0);
      pos_ = 0;
      take_buffered(out + k, n - k, scale);
    }
  }
  double normal() {
    double x;
    fill_normal(&x, 1, 1.0);
    return x;
  }

  State state() const { return {counter_, chunks_ * kChunk - (kChunk - pos_)}; }
  void restore(const State& s);

 private:
  // Copies up to n of the buffered chunk's unused deviates to out (scaled); how many.
  std::size_t take_buffered(double* out, std::size_t n, double scale) {
    const std::size_t m = std::min<std::size_t>(n, kChunk - pos_);
    const double* const from = chunk_values_.data() + pos_;
    for (std::size_t j = 0; j < m; ++j) out[j] = scale * from[j];
    pos_ += static_cast<std::uint32_t>(m);
    return m;
  }
  // Counts the next chunk of the block (seeding a new block first if this one is used up).
  void start_chunk() {
    if (chunks_ == kBlockChunks) {
      seed_block(counter_);
      ++counter_;
      chunks_ = 0;
    }
    ++chunks_;
    pos_ = kChunk;
  }
  void seed_block(std::uint64_t counter);
  void generate_chunk(double* out, double scale);  // the next kChunk deviates, times scale
  double finish_rare(std::uint64_t word);          // the deviate of a word off the fast path
  double side_uniform();
  std::uint64_t side_next();

  RandomStream::Philox::key_type key_{};
  Kernel kernel_ = Kernel::Portable;
  // Lane state, structure of arrays: lanes_[w][l] is word w of lane l's xoshiro256++ state.
  alignas(64) std::array<std::array<std::uint64_t, kLanes>, 4> lanes_{};
  std::array<std::uint64_t, 4> side_{};  // the scalar lane of the rare paths
  alignas(64) std::array<double, kChunk> chunk_values_{};  // a chunk, unscaled, for partial requests
  std::uint64_t counter_ = 0;            // blocks seeded
  std::uint32_t chunks_ = kBlockChunks;  // chunks used of the last block
  std::uint32_t pos_ = kChunk;           // deviates used of the last chunk (kChunk: all, or it went to out)
};

}  // namespace kickgas
