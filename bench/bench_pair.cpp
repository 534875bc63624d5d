// The two-particle scene's speed: trials per core-minute at alpha = 0, K = 100 (issue 16 asks
// for at least 10^6), on one core, at two bulk densities and with both rotation guards.
// Usage: bench_pair [TRIALS]
#include <chrono>
#include <cstdio>
#include <cstdlib>

#include "kickgas/pair_scene.hpp"

int main(int argc, char** argv) {
  using namespace kickgas;
  const std::uint64_t trials = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 1000000;
  std::printf("%-8s %-6s %-26s %14s %12s %10s\n", "alpha=0", "K", "guard", "trials/min", "<n>", "R0");
  for (double phi : {0.05, 0.2}) {
    for (GuardKind guard : {GuardKind::RotationNoRecollision, GuardKind::Rotation}) {
      ModelParams m;
      m.alpha = 0.0;
      m.phi = phi;
      m.kicks_per_collision = 100;
      PairSceneParams p;
      p.trials = trials;
      p.batches = 10;
      p.guard.kind = guard;
      const auto t0 = std::chrono::steady_clock::now();
      const ReplicaOutcome o = run_pair_replica(m, p, StreamKey{1, 0, 0});
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double n = static_cast<double>(o.collisions) / static_cast<double>(trials);
      std::printf("phi=%-4g %-6g %-26s %14.3g %12.4f %10.4f\n", phi, m.kicks_per_collision, guard_name(guard).c_str(),
                  60.0 * static_cast<double>(trials) / s, n, 1.0 - 1.0 / n);
    }
  }
  return 0;
}
