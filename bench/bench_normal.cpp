// Nanoseconds per normal deviate: kickgas's ziggurat on xoshiro256++ blocks (RandomStream::
// fill_normal, what the kicks use) against the libraries' own paths, Random123's Philox4x64-10
// with r123::boxmuller and std::normal_distribution over r123::Engine<Philox4x64>
// (docs/architecture.md, "Dependencies and why"). Three trials of 2000 fills of 10082 deviates.
#include <Random123/boxmuller.hpp>
#include <Random123/conventional/Engine.hpp>
#include <Random123/philox.h>

#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

#include "kickgas/rng.hpp"

namespace {

template <class Fill>
double ns_per_deviate(std::vector<double>& buf, int reps, double& sink, Fill fill) {
  const auto t0 = std::chrono::steady_clock::now();
  for (int r = 0; r < reps; ++r) {
    fill(buf);
    sink += buf[static_cast<std::size_t>(r) % buf.size()];
  }
  const auto t1 = std::chrono::steady_clock::now();
  return std::chrono::duration<double, std::nano>(t1 - t0).count() / (static_cast<double>(buf.size()) * reps);
}

}  // namespace

int main() {
  const int reps = 2000;
  std::vector<double> buf(10082);
  double sink = 0.0;
  kickgas::RandomStream stream(kickgas::StreamKey{1, 0, 0}, kickgas::StreamPurpose::SynchronousKicks);
  r123::Engine<r123::Philox4x64> engine;
  std::normal_distribution<double> normal;
  r123::Philox4x64 philox;
  const r123::Philox4x64::key_type key = {{1, 2}};
  r123::Philox4x64::ctr_type ctr = {{0, 0, 0, 0}};
  for (int trial = 0; trial < 3; ++trial) {
    const double zig = ns_per_deviate(buf, reps, sink, [&](auto& b) { stream.fill_normal(b.data(), b.size(), 1.0); });
    const double bm = ns_per_deviate(buf, reps, sink, [&](auto& b) {
      for (std::size_t i = 0; i + 4 <= b.size(); i += 4) {
        ctr[0]++;
        const auto w = philox(ctr, key);
        const auto p = r123::boxmuller(w[0], w[1]), q = r123::boxmuller(w[2], w[3]);
        b[i] = p.x;
        b[i + 1] = p.y;
        b[i + 2] = q.x;
        b[i + 3] = q.y;
      }
    });
    const double std_nd = ns_per_deviate(buf, reps, sink, [&](auto& b) {
      for (auto& x : b) x = normal(engine);
    });
    std::printf("ns per deviate: ziggurat on xoshiro blocks %.2f, Philox4x64-10 + r123::boxmuller %.2f, "
                "std::normal_distribution on r123::Engine<Philox4x64> %.2f\n", zig, bm, std_nd);
  }
  return sink == 0.125 ? 1 : 0;  // keeps the fills from being optimised away
}
