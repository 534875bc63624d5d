#include "kickgas/config.hpp"

#include <boost/program_options.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "kickgas/checkpoint.hpp"
#include "kickgas/observables/registry.hpp"

namespace po = boost::program_options;

namespace kickgas {

namespace {

std::vector<std::string> parse_names(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) if (!item.empty()) out.push_back(item);
  return out;
}

// Frames are held in memory until the result file is written, on every rank (the outcomes are
// gathered): the estimate, at T = T_E, is refused above kTrajectoryByteLimit.
constexpr double kTrajectoryByteLimit = 1024.0 * 1024.0 * 1024.0;

void require_trajectory_fits(const RunConfig& cfg) {
  const RunControl& c = cfg.control;
  const double x = c.trajectory_interval;
  std::ostringstream allowed;
  allowed << "0 (off) or >= --sample-interval (" << c.sample_interval << "): frames are taken at the static samples";
  require("trajectory-interval", x, std::isfinite(x) && (x == 0.0 || x >= c.sample_interval), allowed.str());
  if (x == 0.0 && c.snapshot_times.empty()) return;
  if (x > 0.0 && !cfg.target_stderr.empty())
    throw UsageError("--trajectory-interval with --target-stderr: the number of replicas, and so the trajectory's memory, is not known "
                     "in advance; run the trajectory with a fixed --replicas");
  // A production of c collisions per particle lasts about 2c Enskog mean free times at T = T_E.
  const double frames = (x > 0.0 ? std::floor(2.0 * c.production / x) + 1.0 : 0.0) +
                        static_cast<double>(c.snapshot_times.size());
  const double bytes = frames * cfg.model.N * cfg.model.dim * 2.0 * sizeof(double) * cfg.replicas * cfg.points();
  if (bytes > kTrajectoryByteLimit) {
    std::ostringstream msg;
    msg << "--trajectory-interval " << x << ": about " << frames << " frames of " << cfg.model.N
        << " particles for " << cfg.replicas * cfg.points() << " replica(s) need about " << bytes / 1048576.0
        << " MiB, held in memory on every rank; allowed at most " << kTrajectoryByteLimit / 1048576.0
        << " MiB: raise the interval or run fewer replicas, points or particles";
    throw UsageError(msg.str());
  }
}

}  // namespace

ModelParams RunConfig::point_model(int p) const {
  ModelParams m = model;
  m.alpha = alphas[p / phis.size()];
  m.phi = phis[p % phis.size()];
  return m;
}

bool parse_run_options(int argc, const char* const* argv, RunConfig& cfg) {
  std::string alphas = "0.9", phis = "0.2", observables, drive = "auto", kick_scheme = "synchronous",
              lattice = "hexagonal", config_file, guard = "none", snapshot_times, target_stderr,
              engine = "explicit";
  bool keep_mean_kick = false;
  po::options_description opts("kickgas run options (units: sigma = m = T_E = 1)");
  // clang-format off
  opts.add_options()
    ("help,h", "print this help and exit")
    ("config", po::value(&config_file), "INI file with the same keys as the options (the command line wins)")
    ("alpha", po::value(&alphas)->default_value(alphas), "coefficient(s) of normal restitution, comma-separated; 0 <= alpha <= 1")
    ("phi", po::value(&phis)->default_value(phis), "packing fraction(s), comma-separated; 0 < phi <= 0.8 (2D), <= 0.5 (3D)")
    ("N", po::value(&cfg.model.N)->default_value(1000), "number of particles; 2 <= N <= 10000000")
    ("dim", po::value(&cfg.model.dim)->default_value(2), "dimension: 2 (disks) or 3 (spheres)")
    ("seed", po::value(&cfg.seed)->default_value(1), "random seed (any 64-bit unsigned integer)")
    ("replicas", po::value(&cfg.replicas)->default_value(1), "independent replicas per (alpha, phi) point; 1 <= R <= 100000")
    ("first-replica", po::value(&cfg.first_replica)->default_value(0), "number of the first replica (separate jobs run disjoint replicas); >= 0")
    ("kicks-per-collision", po::value(&cfg.model.kicks_per_collision)->default_value(10.0), "K: kicks per Enskog mean free time, dt = 1/(K omega_E); 0.01 <= K <= 100000")
    ("kick-scheme", po::value(&kick_scheme)->default_value(kick_scheme), "synchronous (all particles every dt) | poisson (each particle at its own Poisson times, rate K omega_E)")
    ("keep-mean-kick", po::bool_switch(&keep_mean_kick), "synchronous kicks: do not subtract the mean kick (total momentum then diffuses)")
    ("drive", po::value(&drive)->default_value(drive), "auto (driven iff alpha < 1) | always | never")
    ("lattice", po::value(&lattice)->default_value(lattice), "initial lattice: hexagonal | square")
    ("equilibration", po::value(&cfg.control.equilibration)->default_value(50.0), "collisions per particle (pair collisions / N) before measuring; >= 0")
    ("production", po::value(&cfg.control.production)->default_value(200.0), "collisions per particle measured; > 0")
    ("batches", po::value(&cfg.control.batches)->default_value(16), "batches per replica for the error bars; 2 <= B <= 100000")
    ("sample-interval", po::value(&cfg.control.sample_interval)->default_value(1.0), "static samples every this many Enskog mean free times; > 0 (with synchronous kicks offset by half a kick interval, so they fall between kicks)")
    ("observables", po::value(&observables)->default_value(""), "optional observables, comma-separated: velocity, rates, moments, collisional, structure, recollisions, snapshot (docs/observables.md)")
    ("snapshot-times", po::value(&snapshot_times)->default_value(""), "H5MD frames of every particle at these times, Enskog mean free times after the production start, comma-separated, increasing, >= 0 (docs/output-format.md, Particles)")
    ("trajectory-interval", po::value(&cfg.control.trajectory_interval)->default_value(0.0), "H5MD frames of every particle every this many Enskog mean free times of the production run (0: off); 0 or >= --sample-interval (docs/output-format.md, Particles)")
    ("cell-side", po::value(&cfg.control.min_cell_side)->default_value(1.0), "engine tuning: smallest cell side, sigma; 1 <= x <= 10")
    ("max-cells-per-particle", po::value(&cfg.control.max_cells_per_particle)->default_value(4.0), "engine tuning: cap on cells / N at low density; 0.1 <= x <= 100")
    ("pair-list-skin", po::value(&cfg.control.pair_list_skin)->default_value(0.5), "engine tuning: Verlet-list skin for frequent synchronous kicks, sigma (used when sqrt(2) dt <= skin / 20); 0 (off) <= x <= 2")
    ("sort-interval", po::value(&cfg.control.sort_interval)->default_value(2.0), "engine tuning: renumber the particles in memory along a space-filling curve every this many collisions per particle, from N = 16384 on; 0 (off) <= x <= 1000")
    ("engine", po::value(&engine)->default_value(engine), "explicit (every kick applied in turn; any drive) | noise-path (synchronous kicks only: blocks of kicks per window, the same trajectories; faster at large K) | bridge (synchronous kicks only: kick paths drawn by block summaries, refined where a pair test needs it; cost independent of K; docs/performance.md)")
    ("bridge-epsilon", po::value(&cfg.control.bridge_epsilon)->default_value(1e-12), "bridge engine: largest probability that a pair test's \"no contact\" is wrong; 1e-300 <= x <= 1e-3")
    ("collapse-guard", po::value(&guard)->default_value(guard), "none | rotation | rotation-no-recollision | velocity-cutoff | tc | viscoelastic (docs/collapse-guards.md)")
    ("rotation-max-angle", po::value(&cfg.control.guard.rotation_max_angle_deg)->default_value(2.5), "rotation guards: largest rotation angle, degrees; 0 < x <= 90")
    ("guard-max-alpha", po::value(&cfg.control.guard.max_alpha)->default_value(0.5), "rotation guards act only when alpha <= this (the paper, Sec. IV: for alpha <= 0.5, none above); 0 <= x <= 1")
    ("velocity-cutoff", po::value(&cfg.control.guard.velocity_cutoff)->default_value(0.0), "velocity-cutoff: elastic when |g.n| < V; viscoelastic: velocity scale V (sqrt(T_E/m) units); > 0 for those guards")
    ("tc-time", po::value(&cfg.control.guard.tc_time)->default_value(0.0), "tc: elastic when either particle collided within this time (sigma sqrt(m/T_E)); > 0 for tc")
    ("collapse-burst-limit", po::value(&cfg.control.collapse_burst_limit)->default_value(20000), "watchdog: this many collisions within 1e-9 time units is inelastic collapse (an error); 100 <= n <= 1e9")
    ("summary-json", po::value(&cfg.summary_json), "write the summary JSON here")
    ("output", po::value(&cfg.output), "write the HDF5 result file here (an existing file is refused without --overwrite)")
    ("overwrite", po::bool_switch(&cfg.overwrite), "--output may replace an existing file")
    ("target-stderr", po::value(&target_stderr), "NAME=REL[,NAME=REL...]: add replicas, in rounds, until the standard error of each named series' mean is at most REL |mean| at every point (--replicas: the first round); REL > 0")
    ("max-walltime", po::value(&cfg.max_walltime)->default_value(0.0), "seconds: replicas stop at this wall time, the finished ones are written and the exit status is 6 (0: no limit); >= 0")
    ("checkpoint-interval", po::value(&cfg.checkpoint_interval)->default_value(0.0), "seconds between checkpoints (0: only on SIGTERM/SIGUSR1); >= 0")
    ("resume", po::bool_switch(&cfg.resume), "continue from the checkpoints of an interrupted run with the same configuration")
    ("progress-interval", po::value(&cfg.progress_interval)->default_value(10.0), "seconds between progress reports on rank 0; > 0")
    ("quiet", po::bool_switch(&cfg.quiet), "no progress reports");
  // clang-format on
  po::variables_map vm;
  const std::string exit_statuses =
      "exit status: 0 done (with --target-stderr: every target reached); 2 bad input (nothing written);\n"
      "  3 a replica stopped with an error (the other results are written); 4 I/O error;\n"
      "  5 interrupted by SIGTERM/SIGUSR1 (checkpoints written: rerun with --resume);\n"
      "  6 --max-walltime reached first (the finished replicas are written, the others checkpointed:\n"
      "    rerun with --resume and a larger --max-walltime to continue), or a target not reached\n"
      "    with 100000 replicas at a point\n";
  if (!read_options(argc, argv, opts, "run", exit_statuses, vm)) return false;
  cfg.as_text = options_as_text(vm);

  cfg.alphas = parse_list("alpha", alphas);
  cfg.phis = parse_list("phi", phis);
  auto& m = cfg.model;
  require("dim", m.dim, m.dim == 2 || m.dim == 3, "2 or 3");
  for (double a : cfg.alphas) require("alpha", a, a >= 0.0 && a <= 1.0, "0 <= alpha <= 1");
  const double phi_max = m.dim == 2 ? 0.8 : 0.5;
  for (double p : cfg.phis)
    require("phi", p, p > 0.0 && p <= phi_max, m.dim == 2 ? "0 < phi <= 0.8 in 2D" : "0 < phi <= 0.5 in 3D");
  require("N", m.N, m.N >= 2 && m.N <= 10000000, "2 <= N <= 10000000");
  require("kicks-per-collision", m.kicks_per_collision,
          m.kicks_per_collision >= 0.01 && m.kicks_per_collision <= 1e5, "0.01 <= K <= 100000");
  require("replicas", cfg.replicas, cfg.replicas >= 1 && cfg.replicas <= 100000, "1 <= R <= 100000");
  require("first-replica", cfg.first_replica, cfg.first_replica >= 0, ">= 0");
  auto& c = cfg.control;
  require("equilibration", c.equilibration, c.equilibration >= 0.0 && std::isfinite(c.equilibration), ">= 0");
  require("production", c.production, c.production > 0.0 && std::isfinite(c.production), "> 0");
  require("batches", c.batches, c.batches >= 2 && c.batches <= 100000, "2 <= B <= 100000");
  require("production", c.production, c.production * m.N >= c.batches,
          "at least one collision per batch: production * N >= batches");
  require("sample-interval", c.sample_interval, c.sample_interval > 0.0 && std::isfinite(c.sample_interval), "> 0");
  require("cell-side", c.min_cell_side, c.min_cell_side >= 1.0 && c.min_cell_side <= 10.0, "1 <= x <= 10");
  require("max-cells-per-particle", c.max_cells_per_particle, c.max_cells_per_particle >= 0.1 && c.max_cells_per_particle <= 100.0, "0.1 <= x <= 100");
  require("pair-list-skin", c.pair_list_skin, c.pair_list_skin >= 0.0 && c.pair_list_skin <= 2.0, "0 (off) <= x <= 2");
  require("sort-interval", c.sort_interval, c.sort_interval >= 0.0 && c.sort_interval <= 1000.0, "0 (off) <= x <= 1000");
  require("checkpoint-interval", cfg.checkpoint_interval, cfg.checkpoint_interval >= 0.0, ">= 0");
  require("progress-interval", cfg.progress_interval, cfg.progress_interval > 0.0, "> 0");
  require("max-walltime", cfg.max_walltime, cfg.max_walltime >= 0.0 && std::isfinite(cfg.max_walltime),
          ">= 0 seconds (0: no limit)");
  if (vm.count("target-stderr")) cfg.target_stderr = parse_target_stderr(target_stderr);

  if (kick_scheme == "synchronous") m.kick_scheme = KickScheme::Synchronous;
  else if (kick_scheme == "poisson") m.kick_scheme = KickScheme::Poisson;
  else throw UsageError("--kick-scheme " + kick_scheme + ": allowed synchronous | poisson");
  m.subtract_mean_kick = !keep_mean_kick;
  if (lattice == "hexagonal") m.lattice = Lattice::Hexagonal;
  else if (lattice == "square") m.lattice = Lattice::Square;
  else throw UsageError("--lattice " + lattice + ": allowed hexagonal | square");
  if (drive == "auto") cfg.drive = DrivePolicy::Auto;
  else if (drive == "always") cfg.drive = DrivePolicy::Always;
  else if (drive == "never") cfg.drive = DrivePolicy::Never;
  else throw UsageError("--drive " + drive + ": allowed auto | always | never");
  for (double a : cfg.alphas) {
    if (a == 1.0 && cfg.drive == DrivePolicy::Always)
      throw UsageError("--alpha 1 with --drive always: a driven elastic system has no steady state "
                       "(the noise heats it without bound); use alpha < 1, or --drive auto for the "
                       "undriven elastic fluid");
    if (a < 1.0 && cfg.drive == DrivePolicy::Never)
      throw UsageError("--alpha " + std::to_string(a) + " with --drive never: an undriven inelastic "
                       "system cools forever and has no steady state; use --drive auto");
  }
  if (engine == "explicit") c.engine = EngineKind::Explicit;
  else if (engine == "noise-path") c.engine = EngineKind::NoisePath;
  else if (engine == "bridge") c.engine = EngineKind::Bridge;
  else throw UsageError("--engine " + engine + ": allowed explicit | noise-path | bridge");
  require("bridge-epsilon", c.bridge_epsilon, c.bridge_epsilon >= 1e-300 && c.bridge_epsilon <= 1e-3, "1e-300 <= x <= 1e-3");
  if (c.engine != EngineKind::Explicit) {
    if (m.kick_scheme != KickScheme::Synchronous)
      throw UsageError("--engine " + engine + " with --kick-scheme " + kick_scheme + ": the " + engine +
                       " engine needs synchronous kicks; allowed with " + engine + ": --kick-scheme synchronous "
                       "(or use --engine explicit)");
    for (double a : cfg.alphas)
      if (a == 1.0)
        throw UsageError("--engine " + engine + " with --alpha 1: the elastic fluid is not driven, and the " + engine +
                         " engine needs synchronous kicks; allowed with " + engine + ": 0 <= alpha < 1 (or use --engine explicit)");
  }
  try {
    c.guard.kind = parse_guard_kind(guard);
  } catch (const std::invalid_argument&) {
    throw UsageError("--collapse-guard " + guard +
                     ": allowed none | rotation | rotation-no-recollision | velocity-cutoff | tc | viscoelastic");
  }
  require("rotation-max-angle", c.guard.rotation_max_angle_deg,
          c.guard.rotation_max_angle_deg > 0.0 && c.guard.rotation_max_angle_deg <= 90.0, "0 < x <= 90 degrees");
  require("guard-max-alpha", c.guard.max_alpha, c.guard.max_alpha >= 0.0 && c.guard.max_alpha <= 1.0, "0 <= x <= 1");
  require("collapse-burst-limit", c.collapse_burst_limit, c.collapse_burst_limit >= 100, "100 <= n <= 1000000000");
  if (c.guard.kind == GuardKind::VelocityCutoff || c.guard.kind == GuardKind::Viscoelastic)
    require("velocity-cutoff", c.guard.velocity_cutoff,
            c.guard.velocity_cutoff > 0.0 && std::isfinite(c.guard.velocity_cutoff),
            "> 0 with --collapse-guard " + guard);
  if (c.guard.kind == GuardKind::TC)
    require("tc-time", c.guard.tc_time, c.guard.tc_time > 0.0 && std::isfinite(c.guard.tc_time), "> 0 with --collapse-guard tc");
  if (!snapshot_times.empty()) {
    c.snapshot_times = parse_list("snapshot-times", snapshot_times);
    for (std::size_t k = 0; k < c.snapshot_times.size(); ++k)
      require("snapshot-times", snapshot_times,
              c.snapshot_times[k] >= 0.0 && (k == 0 || c.snapshot_times[k] > c.snapshot_times[k - 1]),
              "increasing times >= 0");
  }
  require_trajectory_fits(cfg);
  c.observables = parse_names(observables);
  const auto known = optional_observable_names();
  for (const auto& name : c.observables) {
    bool ok = name == "thermo";
    for (const auto& k : known) ok = ok || k == name;
    if (!ok) {
      std::string list = "thermo";
      for (const auto& k : known) list += ", " + k;
      throw UsageError("--observables " + observables + ": unknown observable '" + name + "'; allowed: " + list);
    }
  }
  require_writable_parent("summary-json", cfg.summary_json);
  require_writable_parent("output", cfg.output);
  if (cfg.resume && cfg.output.empty())
    throw UsageError("--resume needs --output (checkpoints live beside the result file)");
  // A repeated command must not destroy a finished run. --resume continues a run whose result
  // file exists only when that run left checkpoints (it ran out of wall time).
  std::error_code ec;
  if (!cfg.output.empty() && !cfg.overwrite && std::filesystem::exists(cfg.output, ec) &&
      !(cfg.resume && std::filesystem::is_directory(checkpoint_dir(cfg.output), ec)))
    throw UsageError("--output " + cfg.output + ": the file exists; pass --overwrite to replace it");
  return true;
}

}  // namespace kickgas
