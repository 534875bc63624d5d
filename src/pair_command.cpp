// `kickgas pair`: the two-particle scene as an MPI ensemble of (point, replica) tasks, with the
// result file, merge and summary JSON of `kickgas run` (docs/pair-scene.md).
//
// It has its own small driver rather than a hook in run_command: a scene replica takes a
// fraction of a second to seconds and needs neither checkpoints nor progress messages, which
// make up most of run_command. The reduction (every outcome to every rank, merged per point in
// replica order) and the result-file writer are the same functions.
#include <mpi.h>

#include <boost/program_options.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "kickgas/pair_command.hpp"
#include "kickgas/config.hpp"
#include "kickgas/driver.hpp"
#include "kickgas/pair_scene.hpp"
#include "kickgas/result_file.hpp"
#include "kickgas/results.hpp"
#include "kickgas/serialize.hpp"

namespace po = boost::program_options;

namespace kickgas {

namespace {

enum ExitStatus { kDone = 0, kBadInput = 2, kIoError = 4 };

struct PairConfig {
  std::vector<double> alphas{0.5};
  std::vector<double> phis{0.05};
  ModelParams model;  // dim, K, kick scheme (alpha and phi per point; N = 2)
  PairSceneParams scene;
  int replicas = 1;
  int first_replica = 0;
  std::uint64_t seed = 1;
  std::string summary_json, output;
  bool quiet = false;
  bool overwrite = false;  // --overwrite: an existing --output may be replaced
  std::map<std::string, std::string> as_text;

  int points() const { return static_cast<int>(alphas.size() * phis.size()); }
  ModelParams point_model(int p) const {
    ModelParams m = model;
    m.alpha = alphas[p / phis.size()];
    m.phi = phis[p % phis.size()];
    return m;
  }
};


bool parse_pair_options(int argc, const char* const* argv, PairConfig& cfg) {
  std::string alphas = "0.5", phis = "0.05", kick_scheme = "synchronous", guard = "none", interruption = "clock",
              config_file;
  auto& sc = cfg.scene;
  po::options_description opts("kickgas pair options (units: sigma = m = T_E = 1; docs/pair-scene.md)");
  // clang-format off
  opts.add_options()
    ("help,h", "print this help and exit")
    ("config", po::value(&config_file), "INI file with the same keys as the options (the command line wins)")
    ("alpha", po::value(&alphas)->default_value(alphas), "coefficient(s) of normal restitution, comma-separated; 0 <= alpha <= 1")
    ("phi", po::value(&phis)->default_value(phis), "packing fraction(s) of the bulk, comma-separated; 0 < phi <= 0.8 (2D), <= 0.5 (3D)")
    ("dim", po::value(&cfg.model.dim)->default_value(2), "dimension: 2 (disks) or 3 (spheres)")
    ("seed", po::value(&cfg.seed)->default_value(1), "random seed (any 64-bit unsigned integer)")
    ("replicas", po::value(&cfg.replicas)->default_value(1), "independent replicas per (alpha, phi) point; 1 <= R <= 100000")
    ("first-replica", po::value(&cfg.first_replica)->default_value(0), "number of the first replica (separate jobs run disjoint replicas); >= 0")
    ("kicks-per-collision", po::value(&cfg.model.kicks_per_collision)->default_value(10.0), "K: kicks per Enskog mean free time of the bulk, dt = 1/(K omega_E); 0.01 <= K <= 100000")
    ("kick-scheme", po::value(&kick_scheme)->default_value(kick_scheme), "synchronous (both particles every dt) | poisson (each particle at its own Poisson times, rate K omega_E)")
    ("trials", po::value(&sc.trials)->default_value(100000), "trials per replica; batches <= trials <= 1e12")
    ("batches", po::value(&sc.batches)->default_value(16), "trial batches per replica for the error bars; 2 <= B <= 100000")
    ("interruption", po::value(&interruption)->default_value(interruption), "what ends a trial: clock (exponential, rate 2 x interruption-rate x omega_E) | speed-clock (each particle's Enskog rate at its own speed, times interruption-rate; follows the centre of mass) | horizon (a fixed time) | radius (the pair's distance reaches separation-radius, at most horizon)")
    ("interruption-rate", po::value(&sc.interruption_rate)->default_value(1.0), "clock: each particle's rate of collisions with the rest of the gas, in omega_E (speed-clock: a factor on the Enskog rate at its speed); 0.001 <= x <= 1000")
    ("horizon", po::value(&sc.horizon)->default_value(1.0), "horizon and radius: trial length (the cap for radius), mean free times 1/omega_E; 0 < x <= 1000")
    ("separation-radius", po::value(&sc.separation_radius)->default_value(2.0), "radius: centre distance that ends a trial, sigma; 1 < x <= 1e6")
    ("collapse-guard", po::value(&guard)->default_value(guard), "none | rotation | rotation-no-recollision | velocity-cutoff | tc | viscoelastic (docs/collapse-guards.md)")
    ("rotation-max-angle", po::value(&sc.guard.rotation_max_angle_deg)->default_value(2.5), "rotation guards: largest rotation angle, degrees; 0 < x <= 90")
    ("guard-max-alpha", po::value(&sc.guard.max_alpha)->default_value(0.5), "rotation guards act only when alpha <= this; 0 <= x <= 1")
    ("velocity-cutoff", po::value(&sc.guard.velocity_cutoff)->default_value(0.0), "velocity-cutoff: elastic when |g.n| < V; viscoelastic: velocity scale V; > 0 for those guards")
    ("tc-time", po::value(&sc.guard.tc_time)->default_value(0.0), "tc: elastic when the pair collided within this time; > 0 for tc")
    ("summary-json", po::value(&cfg.summary_json), "write the summary JSON here")
    ("output", po::value(&cfg.output), "write the HDF5 result file here (an existing file is refused without --overwrite)")
    ("overwrite", po::bool_switch(&cfg.overwrite), "--output may replace an existing file")
    ("quiet", po::bool_switch(&cfg.quiet), "no run summary on stderr");
  // clang-format on
  po::variables_map vm;
  if (!read_options(argc, argv, opts, "pair", "", vm)) return false;
  cfg.as_text = options_as_text(vm);
  cfg.as_text["command"] = "pair";  // a pair file never merges with a run file

  cfg.alphas = parse_list("alpha", alphas);
  cfg.phis = parse_list("phi", phis);
  auto& m = cfg.model;
  m.N = 2;
  require("dim", m.dim, m.dim == 2 || m.dim == 3, "2 or 3");
  for (double a : cfg.alphas) require("alpha", a, a >= 0.0 && a <= 1.0, "0 <= alpha <= 1");
  const double phi_max = m.dim == 2 ? 0.8 : 0.5;
  for (double p : cfg.phis)
    require("phi", p, p > 0.0 && p <= phi_max, m.dim == 2 ? "0 < phi <= 0.8 in 2D" : "0 < phi <= 0.5 in 3D");
  require("kicks-per-collision", m.kicks_per_collision,
          m.kicks_per_collision >= 0.01 && m.kicks_per_collision <= 1e5, "0.01 <= K <= 100000");
  require("replicas", cfg.replicas, cfg.replicas >= 1 && cfg.replicas <= 100000, "1 <= R <= 100000");
  require("first-replica", cfg.first_replica, cfg.first_replica >= 0, ">= 0");
  require("batches", sc.batches, sc.batches >= 2 && sc.batches <= 100000, "2 <= B <= 100000");
  require("trials", sc.trials, sc.trials >= static_cast<std::uint64_t>(sc.batches) && sc.trials <= 1000000000000ull,
          "batches <= trials <= 1e12");
  require("interruption-rate", sc.interruption_rate, sc.interruption_rate >= 1e-3 && sc.interruption_rate <= 1e3,
          "0.001 <= x <= 1000");
  require("horizon", sc.horizon, sc.horizon > 0.0 && sc.horizon <= 1e3, "0 < x <= 1000");
  require("separation-radius", sc.separation_radius, sc.separation_radius > 1.0 && sc.separation_radius <= 1e6,
          "1 < x <= 1e6");
  if (kick_scheme == "synchronous") m.kick_scheme = KickScheme::Synchronous;
  else if (kick_scheme == "poisson") m.kick_scheme = KickScheme::Poisson;
  else throw UsageError("--kick-scheme " + kick_scheme + ": allowed synchronous | poisson");
  if (interruption == "clock") sc.interruption = PairInterruption::Clock;
  else if (interruption == "speed-clock") sc.interruption = PairInterruption::SpeedClock;
  else if (interruption == "horizon") sc.interruption = PairInterruption::Horizon;
  else if (interruption == "radius") sc.interruption = PairInterruption::Radius;
  else throw UsageError("--interruption " + interruption + ": allowed clock | speed-clock | horizon | radius");
  try {
    sc.guard.kind = parse_guard_kind(guard);
  } catch (const std::invalid_argument&) {
    throw UsageError("--collapse-guard " + guard +
                     ": allowed none | rotation | rotation-no-recollision | velocity-cutoff | tc | viscoelastic");
  }
  require("rotation-max-angle", sc.guard.rotation_max_angle_deg,
          sc.guard.rotation_max_angle_deg > 0.0 && sc.guard.rotation_max_angle_deg <= 90.0, "0 < x <= 90 degrees");
  require("guard-max-alpha", sc.guard.max_alpha, sc.guard.max_alpha >= 0.0 && sc.guard.max_alpha <= 1.0, "0 <= x <= 1");
  if (sc.guard.kind == GuardKind::VelocityCutoff || sc.guard.kind == GuardKind::Viscoelastic)
    require("velocity-cutoff", sc.guard.velocity_cutoff,
            sc.guard.velocity_cutoff > 0.0 && std::isfinite(sc.guard.velocity_cutoff), "> 0 with --collapse-guard " + guard);
  if (sc.guard.kind == GuardKind::TC)
    require("tc-time", sc.guard.tc_time, sc.guard.tc_time > 0.0 && std::isfinite(sc.guard.tc_time), "> 0 with --collapse-guard tc");
  require_writable_parent("summary-json", cfg.summary_json);
  require_writable_parent("output", cfg.output);
  if (std::error_code ec; !cfg.output.empty() && !cfg.overwrite && std::filesystem::exists(cfg.output, ec))
    throw UsageError("--output " + cfg.output + ": the file exists; pass --overwrite to replace it");
  return true;
}


}  // namespace

std::string pair_summary_table(const std::vector<PointResult>& points) {
  const char* names[] = {"R0", "pair_collisions", "pair_alpha_eff", "pair_inelasticity_eff", "pair_deflection"};
  std::ostringstream s;
  s << std::left << std::setw(7) << "alpha" << std::setw(7) << "phi" << std::setw(7) << "K" << std::setw(5) << "R"
    << std::setw(12) << "trials";
  for (const char* n : names) s << std::setw(26) << n;
  s << "\n";
  for (const auto& pt : points) {
    const auto est = point_estimates(pt);
    std::uint64_t trials = 0;
    if (auto h = pt.merged.histograms.find("pair_n"); h != pt.merged.histograms.end()) trials = h->second.total();
    s << std::left << std::setw(7) << pt.model.alpha << std::setw(7) << pt.model.phi << std::setw(7)
      << pt.model.kicks_per_collision << std::setw(5) << pt.replicas.size() << std::setw(12) << trials;
    for (const char* n : names) {
      std::ostringstream cell;
      if (auto it = est.find(n); it != est.end())
        cell << std::setprecision(5) << it->second.mean << " +- " << std::setprecision(2) << it->second.stderr_of_mean;
      else cell << "-";
      s << std::setw(26) << cell.str();
    }
    s << "\n";
  }
  return s.str();
}

int pair_command(int argc, const char* const* argv) {
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  PairConfig cfg;
  try {
    if (!parse_pair_options(argc, argv, cfg)) return kDone;
  } catch (const UsageError& e) {
    if (rank == 0) std::cerr << "kickgas pair: error: " << e.what() << "\n";
    return kBadInput;
  }
  const auto wall0 = std::chrono::steady_clock::now();
  // Tasks in (point, replica) order, cyclic over the ranks; each replica has its own streams.
  struct Task {
    int point, replica;
  };
  std::vector<Task> tasks;
  for (int p = 0; p < cfg.points(); ++p)
    for (int r = 0; r < cfg.replicas; ++r) tasks.push_back({p, cfg.first_replica + r});
  ByteWriter outcomes;
  double busy = 0.0;
  for (std::size_t t = rank; t < tasks.size(); t += ranks) {
    const StreamKey key{cfg.seed, static_cast<std::uint32_t>(tasks[t].point), static_cast<std::uint32_t>(tasks[t].replica)};
    const ReplicaOutcome o = run_pair_replica(cfg.point_model(tasks[t].point), cfg.scene, key);
    busy += o.wall_seconds;
    outcomes.put<std::uint64_t>(t);
    write_outcome(outcomes, o);
  }
  const std::vector<char> all = allgather_bytes(outcomes.bytes, ranks);
  std::vector<PointResult> points(cfg.points());
  for (int p = 0; p < cfg.points(); ++p) {
    points[p].index = p;
    points[p].model = cfg.point_model(p);
    points[p].units = derive_units(points[p].model);
    points[p].replicas.resize(cfg.replicas);
  }
  ByteReader rd(all.data(), all.size());
  while (!rd.done()) {
    const auto t = rd.get<std::uint64_t>();
    auto& row = points[tasks[t].point].replicas[tasks[t].replica - cfg.first_replica];
    row.replica = tasks[t].replica;
    row.rank = static_cast<int>(t % static_cast<std::size_t>(ranks));
    row.outcome = read_outcome(rd);
  }
  for (auto& pt : points) merge_replicas(pt);

  int io_failed = 0;
  if (!cfg.output.empty()) {
    const RunConfigParams params =
        config_params(cfg.as_text, cfg.seed, cfg.points(), cfg.replicas, cfg.first_replica);
    try {
      write_result_file(MPI_COMM_WORLD, cfg.output, params, points);
    } catch (const std::exception& e) {
      if (rank == 0) std::cerr << "kickgas pair: error writing " << cfg.output << ": " << e.what() << "\n";
      io_failed = 1;
    }
  }
  if (rank != 0) return io_failed ? kIoError : kDone;
  std::cout << pair_summary_table(points);
  try {
    if (!cfg.summary_json.empty()) write_file_atomically(cfg.summary_json, summary_json(points));
  } catch (const std::exception& e) {
    std::cerr << "kickgas pair: error: " << e.what() << "\n";
    return kIoError;
  }
  if (!cfg.quiet) {
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    std::fprintf(stderr, "kickgas pair: %d rank(s), wall %.2f s, %.3g trials per core-minute (rank 0)\n", ranks,
                 wall, busy > 0 ? 60.0 * static_cast<double>(cfg.scene.trials) *
                                      static_cast<double>((tasks.size() + ranks - 1 - rank) / ranks) / busy
                                : 0.0);
  }
  return io_failed ? kIoError : kDone;
}

}  // namespace kickgas
