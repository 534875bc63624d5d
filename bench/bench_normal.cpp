// Nanoseconds per normal deviate: the kicks' BulkNormalStream (each of its kernels this
// processor runs) and RandomStream's scalar ziggurat on xoshiro256++ blocks against the
// libraries' own paths, Random123's Philox4x64-10 with r123::boxmuller and
// std::normal_distribution over r123::Engine<Philox4x64> (docs/architecture.md, "Dependencies
// and why"). CPU time of three trials of 2000 fills of 10082 deviates (the kicks of N = 5041 disks).
#include <Random123/boxmuller.hpp>
#include <Random123/conventional/Engine.hpp>
#include <Random123/philox.h>

#include <cstdio>
#include <ctime>
#include <random>
#include <utility>
#include <vector>

#include "kickgas/bulk_normals.hpp"
#include "kickgas/rng.hpp"

namespace {

// CPU time of this thread (the machine is often shared: wall time would count the others).
double thread_cpu_ns() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e9 * static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_nsec);
}

template <class Fill>
double ns_per_deviate(std::vector<double>& buf, int reps, double& sink, Fill fill) {
  const double t0 = thread_cpu_ns();
  for (int r = 0; r < reps; ++r) {
    fill(buf);
    sink += buf[static_cast<std::size_t>(r) % buf.size()];
  }
  return (thread_cpu_ns() - t0) / (static_cast<double>(buf.size()) * reps);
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
  using Kernel = kickgas::BulkNormalStream::Kernel;
  const std::pair<Kernel, const char*> kernels[] = {{Kernel::Portable, "portable"}, {Kernel::Avx2, "AVX2"}, {Kernel::Avx512, "AVX-512"}};
  for (int trial = 0; trial < 3; ++trial) {
    std::printf("ns per deviate: bulk");
    for (const auto& [kernel, name] : kernels) {
      if (!kickgas::BulkNormalStream::kernel_available(kernel)) continue;
      kickgas::BulkNormalStream bulk(kickgas::StreamKey{1, 0, 0}, kickgas::StreamPurpose::SynchronousKicks, kernel);
      std::printf(" %s %.2f", name, ns_per_deviate(buf, reps, sink, [&](auto& b) { bulk.fill_normal(b.data(), b.size(), 1.0); }));
    }
    std::printf("; ");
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
    std::printf("scalar ziggurat on xoshiro blocks %.2f, Philox4x64-10 + r123::boxmuller %.2f, "
                "std::normal_distribution on r123::Engine<Philox4x64> %.2f\n", zig, bm, std_nd);
  }
  return sink == 0.125 ? 1 : 0;  // keeps the fills from being optimised away
}
