// What each observable costs: collisions per second of a driven run with no optional observable,
// with each one alone, and with all of them (one core). An observable that is not switched on is
// never constructed, so "none" is the engine alone plus the always-on thermo observer.
//   bench_observables [--N 2000] [--phi 0.2] [--production 100]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "kickgas/observables/registry.hpp"
#include "kickgas/run.hpp"

using namespace kickgas;

int main(int argc, char** argv) {
  ModelParams m;
  m.N = 2000;
  m.phi = 0.2;
  m.alpha = 0.7;
  m.kicks_per_collision = 10.0;
  RunControl c;
  c.equilibration = 10;
  c.production = 100;
  c.batches = 4;
  for (int a = 1; a + 1 < argc; a += 2) {
    const std::string k = argv[a];
    if (k == "--N") m.N = std::atoi(argv[a + 1]);
    else if (k == "--phi") m.phi = std::atof(argv[a + 1]);
    else if (k == "--production") c.production = std::atof(argv[a + 1]);
    else { std::fprintf(stderr, "bench_observables: unknown option %s\n", k.c_str()); return 2; }
  }
  std::vector<std::vector<std::string>> sets{{}};
  for (const auto& name : optional_observable_names()) sets.push_back({name});
  sets.push_back(optional_observable_names());
  double base = 0.0;
  for (const auto& set : sets) {
    c.observables = set;
    const auto t0 = std::chrono::steady_clock::now();
    const ReplicaOutcome o = run_replica(m, c, StreamKey{1, 0, 0});
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double total = (c.equilibration + c.production) * m.N;
    const double ns = 1e9 * s / total;
    if (set.empty()) base = ns;
    std::string label = set.empty() ? "none" : (set.size() > 1 ? "all" : set[0]);
    std::printf("%-14s %8.3f M collisions/s  %7.0f ns/collision  (+%5.0f ns)%s\n", label.c_str(), total / s / 1e6, ns,
                ns - base, o.failed ? "  FAILED" : "");
    std::fflush(stdout);
  }
  return 0;
}
