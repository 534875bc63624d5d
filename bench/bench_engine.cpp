// Engine benchmark: collisions per second, ns per particle-kick and peak memory, one core.
//
//   bench_engine [--N 5041] [--collisions-per-particle 200] [--cell-side 1.0] [--max-cells-per-particle 4]
//                [--case NAME] [--sample-interval 1 (mean free times; 0: none)]
//                [--pair-list-skin S (sigma; 0: off)] [--K K (overrides the driven cases' K)]
//                [--dim 2|3] [--equilibrate 20 (collisions per particle)] [--sort-interval S (0: off)]
// Cases (issue 2): elastic phi = 0.05, 0.2, 0.5; driven alpha = 0.9, phi = 0.2 at K = 10, 100;
// frequent kicks (issue 15): alpha = 0.9, K = 1000 at phi = 0.05 and 0.2.
// Large systems (issue 19, memory locality; --case large runs them all, each under a minute):
// large_{elastic,K10}_{2d,3d}_N{65536,262144,1048576}, elastic or alpha = 0.9 at K = 10,
// phi = 0.2, 4 collisions per particle of equilibration and 2 timed (their own N and dim).
#include <sys/resource.h>
#include <time.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "kickgas/setup.hpp"

using namespace kickgas;

namespace {

struct Case {
  const char* name;
  double alpha, phi, K;
};

// The thread's CPU time: on a loaded machine wall time also counts the time spent descheduled.
double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double peak_rss_mib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

struct Settings {
  double cpp, equilibrate, cell_side, max_cells, sample, skin, K, sort_interval;
};

template <int D>
void run_case(const Case& c, int N, const Settings& set) {
  const double cpp = set.cpp, K = set.K;
  ModelParams m;
  m.dim = D;
  m.N = N;
  m.phi = c.phi;
  m.alpha = c.alpha;
  m.kicks_per_collision = (K > 0.0 && c.K > 0.0) ? K : c.K;
  RunControl control;  // as a run: static samples every mean free time
  control.min_cell_side = set.cell_side;
  control.max_cells_per_particle = set.max_cells;
  control.sample_interval = set.sample;
  control.pair_list_skin = set.skin;
  if (set.sort_interval >= 0.0) control.sort_interval = set.sort_interval;
  Engine<D> e = initial_engine<D>(m, control, StreamKey{1, 0, 0});
  while (e.collisions() < static_cast<std::uint64_t>(set.equilibrate * N)) e.advance_window();
  const auto c0 = e.collisions();
  const auto k0 = e.kicks();
  const auto x0 = e.cell_crossings();
  const auto t0 = std::chrono::steady_clock::now();
  const double cpu0 = cpu_seconds();
  while (e.collisions() < c0 + static_cast<std::uint64_t>(cpp * N)) e.advance_window();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double cpu = cpu_seconds() - cpu0;
  const double coll = static_cast<double>(e.collisions() - c0);
  const double kicks = static_cast<double>(e.kicks() - k0);
  std::printf("%-28s N=%-7d coll/s=%7.3f M  per CPU s=%7.3f M  ns/particle-kick=%6.1f  crossings/coll=%5.2f  "
              "engine=%6.1f B/particle  peak RSS=%7.1f MiB\n",
              c.name, N, coll / s / 1e6, coll / cpu / 1e6, kicks > 0 ? 1e9 * s / (N * kicks) : 0.0,
              static_cast<double>(e.cell_crossings() - x0) / coll, static_cast<double>(e.memory_bytes()) / N,
              peak_rss_mib());
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  int N = 5041, dim = 2;
  Settings set{200.0, 20.0, 1.0, 4.0, 1.0, RunControl{}.pair_list_skin, 0.0, -1.0};
  std::string only;
  for (int a = 1; a + 1 < argc; a += 2) {
    const std::string k = argv[a];
    if (k == "--N") N = std::atoi(argv[a + 1]);
    else if (k == "--collisions-per-particle") set.cpp = std::atof(argv[a + 1]);
    else if (k == "--equilibrate") set.equilibrate = std::atof(argv[a + 1]);
    else if (k == "--cell-side") set.cell_side = std::atof(argv[a + 1]);
    else if (k == "--max-cells-per-particle") set.max_cells = std::atof(argv[a + 1]);
    else if (k == "--case") only = argv[a + 1];
    else if (k == "--sample-interval") set.sample = std::atof(argv[a + 1]);
    else if (k == "--pair-list-skin") set.skin = std::atof(argv[a + 1]);
    else if (k == "--K") set.K = std::atof(argv[a + 1]);
    else if (k == "--dim") dim = std::atoi(argv[a + 1]);
    else if (k == "--sort-interval") set.sort_interval = std::atof(argv[a + 1]);
    else { std::fprintf(stderr, "bench_engine: unknown option %s\n", k.c_str()); return 2; }
  }
  const std::vector<Case> cases = {
      {"elastic_phi0.05", 1.0, 0.05, 0.0}, {"elastic_phi0.2", 1.0, 0.2, 0.0},
      {"elastic_phi0.5", 1.0, 0.5, 0.0},   {"driven_a0.9_phi0.2_K10", 0.9, 0.2, 10.0},
      {"driven_a0.9_phi0.2_K100", 0.9, 0.2, 100.0}, {"driven_a0.9_phi0.05_K1000", 0.9, 0.05, 1000.0},
      {"driven_a0.9_phi0.2_K1000", 0.9, 0.2, 1000.0}};
  const auto run = [&](const Case& c, int n, int d, const Settings& s) {
    if (d == 3) run_case<3>(c, n, s);
    else run_case<2>(c, n, s);
  };
  for (const auto& c : cases)
    if (only.empty() || only == c.name) run(c, N, dim, set);
  // The large systems: few collisions per particle after a short equilibration.
  static const std::vector<std::string> large_names = [] {
    std::vector<std::string> out;
    for (const char* drive : {"elastic", "K10"})
      for (int d : {2, 3})
        for (int n : {65536, 262144, 1048576})
          out.push_back(std::string("large_") + drive + "_" + std::to_string(d) + "d_N" + std::to_string(n));
    return out;
  }();
  for (const auto& name : large_names) {
    if (only != "large" && only != name) continue;
    const bool elastic = name.find("elastic") != std::string::npos;
    const int d = name.find("_3d_") != std::string::npos ? 3 : 2;
    const int n = std::atoi(name.c_str() + name.rfind('N') + 1);
    Settings s = set;
    s.equilibrate = 4.0;
    s.cpp = 2.0;
    run({name.c_str(), elastic ? 1.0 : 0.9, 0.2, elastic ? 0.0 : 10.0}, n, d, s);
  }
  return 0;
}
