// Engine benchmark: collisions per second, ns per particle-kick and peak memory, one core.
//
// Times are wall clock and this thread's CPU time (on a loaded machine, compare the latter).
// `bench_engine --help` lists the options and cases; a --case that names none is refused.
//
//   bench_engine [--N 5041] [--collisions-per-particle 200] [--cell-side 1.0] [--max-cells-per-particle 4]
//                [--case NAME] [--sample-interval 1 (mean free times; 0: none)]
//                [--pair-list-skin S (sigma; 0: off)] [--K K (overrides the driven cases' K)]
//                [--engine explicit|noise-path|bridge] [--block-kicks M (noise-path: kicks per window)]
//                [--equilibration C (collisions per particle before timing; 20)]
//                [--dim 2|3 (the named cases' dimension; 3D cases carry their own)]
//                [--sort-interval S (collisions per particle between renumberings; 0: off)]
// Cases (issue 2): elastic phi = 0.05, 0.2, 0.5; driven alpha = 0.9, phi = 0.2 at K = 10, 100;
// frequent kicks (issue 15): alpha = 0.9, K = 1000 and 10000 at phi = 0.05 and 0.2, and 3D
// (spheres, phi = 0.2, N = 4000 unless --N is given) at K = 1000 and 10000. The noise-path and
// bridge engines run the driven cases only (synchronous kicks).
// Large systems (issue 19, memory locality; --case large runs them all, each under a minute):
// large_{elastic,K10}_{2d,3d}_N{65536,262144,1048576}, elastic or alpha = 0.9 at K = 10,
// phi = 0.2, 4 collisions per particle of equilibration and 2 timed (their own N and dim).
#include <sys/resource.h>

#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

#include "kickgas/setup.hpp"

using namespace kickgas;

namespace {

struct Case {
  const char* name;
  double alpha, phi, K;
  int dim = 2;
};

// CPU time of this thread: on a loaded machine the wall time also counts the time others run.
double thread_cpu_seconds() {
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
  double cpp = 200.0, equilibration = 20.0, cell_side = 1.0, max_cells = 4.0, sample = 1.0,
         skin = RunControl{}.pair_list_skin, K = 0.0, sort_interval = -1.0;  // (< 0: the default)
  int block_kicks = NoisePathEngine<2>::kDefaultBlockKicks;
};

template <int D, class EngineT>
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
  EngineT e = [&] {
    if constexpr (!std::is_same_v<EngineT, NoisePathEngine<D>>) {
      return initial_engine<D, EngineT>(m, control, StreamKey{1, 0, 0});
    } else {
      const DerivedUnits units = derive_units(m);
      const StreamKey key{1, 0, 0};
      RandomStream velocity_stream(key, StreamPurpose::InitialVelocities);
      return EngineT(engine_config(m, control, key), lattice_positions<D>(m.N, units.box_length, m.lattice),
                     maxwellian_velocities<D>(m.N, 1.0, velocity_stream), key, nullptr, set.block_kicks);
    }
  }();
  while (e.collisions() < static_cast<std::uint64_t>(set.equilibration * N)) e.advance_window();
  const auto c0 = e.collisions();
  const auto k0 = e.kicks();
  const auto x0 = e.cell_crossings();
  const auto w0 = e.windows();
  [[maybe_unused]] std::uint64_t early0 = 0, b0 = 0;
  if constexpr (!std::is_same_v<EngineT, Engine<D>>) early0 = e.early_ends(), b0 = e.pair_list_builds();
  const auto t0 = std::chrono::steady_clock::now();
  const double cpu0 = thread_cpu_seconds();
  while (e.collisions() < c0 + static_cast<std::uint64_t>(cpp * N)) e.advance_window();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double cpu = thread_cpu_seconds() - cpu0;
  const double coll = static_cast<double>(e.collisions() - c0);
  const double kicks = static_cast<double>(e.kicks() - k0);
  std::printf("%-28s N=%-7d coll/s=%8.4f M  ns/particle-kick=%6.1f  (CPU time: coll/s=%8.4f M  ns/particle-kick=%6.1f)  "
              "crossings/coll=%5.2f  engine=%6.1f B/particle  peak RSS=%7.1f MiB\n",
              c.name, N, coll / s / 1e6, kicks > 0 ? 1e9 * s / (N * kicks) : 0.0, coll / cpu / 1e6,
              kicks > 0 ? 1e9 * cpu / (N * kicks) : 0.0, static_cast<double>(e.cell_crossings() - x0) / coll,
              static_cast<double>(e.memory_bytes()) / N, peak_rss_mib());
  if constexpr (!std::is_same_v<EngineT, Engine<D>>)
    std::printf("%-28s   kicks/window=%.1f  windows ended early=%.3f  list builds/window=%.3f  skin=%.2f\n", "",
                kicks / static_cast<double>(e.windows() - w0),
                static_cast<double>(e.early_ends() - early0) / static_cast<double>(e.windows() - w0),
                static_cast<double>(e.pair_list_builds() - b0) / static_cast<double>(e.windows() - w0), e.pair_list_skin());
  if constexpr (std::is_same_v<EngineT, BridgeEngine<D>>)
    std::printf("%-28s   refinements/collision=%.1f  missed-contact bound=%.2g\n", "",
                static_cast<double>(e.refinements()) / static_cast<double>(e.collisions()), e.missed_contact_bound());
  std::fflush(stdout);
}

// The named cases (issues 2 and 15), in the order they run.
std::vector<Case> named_cases() {
  return {
      {"elastic_phi0.05", 1.0, 0.05, 0.0}, {"elastic_phi0.2", 1.0, 0.2, 0.0},
      {"elastic_phi0.5", 1.0, 0.5, 0.0},   {"driven_a0.9_phi0.2_K10", 0.9, 0.2, 10.0},
      {"driven_a0.9_phi0.2_K100", 0.9, 0.2, 100.0}, {"driven_a0.9_phi0.05_K1000", 0.9, 0.05, 1000.0},
      {"driven_a0.9_phi0.2_K1000", 0.9, 0.2, 1000.0}, {"driven_a0.9_phi0.05_K10000", 0.9, 0.05, 10000.0},
      {"driven_a0.9_phi0.2_K10000", 0.9, 0.2, 10000.0}, {"driven3d_a0.9_phi0.2_K1000", 0.9, 0.2, 1000.0, 3},
      {"driven3d_a0.9_phi0.2_K10000", 0.9, 0.2, 10000.0, 3}};
}

// The large systems (issue 19), in the order they run: elastic or alpha = 0.9 at K = 10, phi = 0.2.
struct LargeCase {
  std::string name;
  bool elastic;
  int dim, n;
};
std::vector<LargeCase> large_cases() {
  std::vector<LargeCase> out;
  for (const bool elastic : {true, false})
    for (int d : {2, 3})
      for (int n : {65536, 262144, 1048576})
        out.push_back({std::string("large_") + (elastic ? "elastic" : "K10") + "_" + std::to_string(d) + "d_N" +
                           std::to_string(n),
                       elastic, d, n});
  return out;
}

void print_usage(std::FILE* out) {
  std::fputs(
      "bench_engine: collisions per second, ns per particle-kick and peak memory, one core.\n"
      "Without --case it runs every named case below (several minutes); the large ones only with\n"
      "--case large or their own name.\n"
      "  --case NAME                 one case (below), or 'large' for all large ones\n"
      "  --engine explicit|noise-path|bridge  (the path engines run the driven cases only)\n"
      "  --N N                       particles (5041 in 2D, 4000 in 3D)\n"
      "  --dim 2|3                   the named cases' dimension (driven3d cases carry their own)\n"
      "  --K K                       overrides the driven cases' kicks per mean free time\n"
      "  --collisions-per-particle C timed collisions per particle (200)\n"
      "  --equilibration C           collisions per particle before timing (20)\n"
      "  --sample-interval T         mean free times between static samples (1; 0: none)\n"
      "  --cell-side S  --max-cells-per-particle M  --pair-list-skin S (0: off)\n"
      "  --block-kicks M (noise-path) --sort-interval S (0: no renumbering)\n"
      "Cases:\n",
      out);
  for (const Case& c : named_cases()) std::fprintf(out, "  %s\n", c.name);
  std::fputs("  large:", out);
  for (const LargeCase& l : large_cases()) std::fprintf(out, " %s", l.name.c_str());
  std::fputs("\n", out);
}

}  // namespace

int main(int argc, char** argv) {
  int N = 0, dim = 2;  // N: 5041 (2D), 4000 (3D)
  Settings set;
  std::string only, engine = "explicit";
  for (int a = 1; a < argc; ++a)
    if (std::strcmp(argv[a], "--help") == 0 || std::strcmp(argv[a], "-h") == 0) return print_usage(stdout), 0;
  for (int a = 1; a < argc; a += 2) {
    const std::string k = argv[a];
    if (a + 1 == argc) {
      std::fprintf(stderr, "bench_engine: option %s needs a value (--help lists the options)\n", k.c_str());
      return 2;
    }
    if (k == "--N") N = std::atoi(argv[a + 1]);
    else if (k == "--collisions-per-particle") set.cpp = std::atof(argv[a + 1]);
    else if (k == "--cell-side") set.cell_side = std::atof(argv[a + 1]);
    else if (k == "--max-cells-per-particle") set.max_cells = std::atof(argv[a + 1]);
    else if (k == "--case") only = argv[a + 1];
    else if (k == "--sample-interval") set.sample = std::atof(argv[a + 1]);
    else if (k == "--pair-list-skin") set.skin = std::atof(argv[a + 1]);
    else if (k == "--K") set.K = std::atof(argv[a + 1]);
    else if (k == "--engine") engine = argv[a + 1];
    else if (k == "--block-kicks") set.block_kicks = std::atoi(argv[a + 1]);
    else if (k == "--equilibration") set.equilibration = std::atof(argv[a + 1]);
    else if (k == "--dim") dim = std::atoi(argv[a + 1]);
    else if (k == "--sort-interval") set.sort_interval = std::atof(argv[a + 1]);
    else { std::fprintf(stderr, "bench_engine: unknown option %s\n", k.c_str()); return 2; }
  }
  if (engine != "explicit" && engine != "noise-path" && engine != "bridge") {
    std::fprintf(stderr, "bench_engine: --engine %s: allowed explicit | noise-path | bridge\n", engine.c_str());
    return 2;
  }
  if (dim != 2 && dim != 3) {
    std::fprintf(stderr, "bench_engine: --dim %d: allowed 2 | 3\n", dim);
    return 2;
  }
  const auto run = [&](const Case& c, int n, const Settings& s) {
    if (engine != "explicit" && c.alpha == 1.0) return;  // (synchronous kicks only)
    if (c.dim == 3) {
      if (engine == "noise-path") run_case<3, NoisePathEngine<3>>(c, n, s);
      else if (engine == "bridge") run_case<3, BridgeEngine<3>>(c, n, s);
      else run_case<3, Engine<3>>(c, n, s);
    } else {
      if (engine == "noise-path") run_case<2, NoisePathEngine<2>>(c, n, s);
      else if (engine == "bridge") run_case<2, BridgeEngine<2>>(c, n, s);
      else run_case<2, Engine<2>>(c, n, s);
    }
  };
  const std::vector<Case> cases = named_cases();
  const auto known = [&](const std::string& name) {
    if (name == "large") return true;
    for (const Case& c : cases)
      if (name == c.name) return true;
    for (const LargeCase& l : large_cases())
      if (name == l.name) return true;
    return false;
  };
  if (!only.empty() && !known(only)) {
    std::fprintf(stderr, "bench_engine: --case %s: not a case (allowed: see --help)\n", only.c_str());
    return 2;
  }
  for (Case c : cases) {
    if (!(only.empty() || only == c.name)) continue;
    if (std::strncmp(c.name, "driven3d", 8) != 0) c.dim = dim;
    run(c, N > 0 ? N : (c.dim == 3 ? 4000 : 5041), set);
  }
  // The large systems: few collisions per particle after a short equilibration.
  for (const LargeCase& l : large_cases()) {
    if (only != "large" && only != l.name) continue;
    Settings s = set;
    s.equilibration = 4.0;
    s.cpp = 2.0;
    run({l.name.c_str(), l.elastic ? 1.0 : 0.9, 0.2, l.elastic ? 0.0 : 10.0, l.dim}, l.n, s);
  }
  return 0;
}
