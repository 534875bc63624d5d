#include "kickgas/driver.hpp"

#include <mpi.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <thread>
#include <vector>

#include "kickgas/checkpoint.hpp"
#include "kickgas/config.hpp"
#include "kickgas/lattice.hpp"
#include "kickgas/result_file.hpp"
#include "kickgas/results.hpp"
#include "kickgas/run.hpp"
#include "kickgas/serialize.hpp"
#include "kickgas/target.hpp"

namespace kickgas {

namespace {

// Set by SIGTERM / SIGUSR1 (a batch system's warning before the time limit). A signal handler
// can only touch a lock-free atomic, hence the one global of the program.
volatile std::sig_atomic_t g_stop_requested = 0;
extern "C" void request_stop(int) { g_stop_requested = 1; }

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

constexpr int kProgressTag = 71;
constexpr int kReduceTag = 72;
enum ExitStatus { kDone = 0, kBadInput = 2, kReplicaFailed = 3, kIoError = 4, kInterrupted = 5, kOutOfTime = 6 };

struct Task {
  int point;
  int replica;
  std::uint64_t target;  // collisions to do (equilibration + production)
};

// What a rank tells rank 0: collisions done, busy seconds, finished (0/1), stopped (0/1).
struct Progress {
  double done = 0.0, busy = 0.0, finished = 0.0, stopped = 0.0;
};

std::string number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// Checks that every point can start: box large enough for the minimum image, lattice fits.
void validate_points(const RunConfig& cfg) {
  for (int p = 0; p < cfg.points(); ++p) {
    const ModelParams m = cfg.point_model(p);
    const DerivedUnits u = derive_units(m);
    if (u.box_length <= 2.02)
      throw UsageError("--N " + std::to_string(m.N) + " with --phi " + number(m.phi) +
                       ": box side " + number(u.box_length) +
                       " sigma is below the allowed minimum 2.02 sigma; raise N or lower phi");
    try {
      if (m.dim == 2) (void)lattice_positions<2>(m.N, u.box_length, m.lattice);
      else (void)lattice_positions<3>(m.N, u.box_length, m.lattice);
    } catch (const std::invalid_argument& e) {
      throw UsageError("--phi " + number(m.phi) + " with --lattice " +
                       (m.lattice == Lattice::Hexagonal ? "hexagonal" : "square") + ": " + e.what());
    }
  }
}


class ProgressBoard {
 public:
  ProgressBoard(int ranks, double total, bool quiet) : per_rank_(ranks), total_(total), quiet_(quiet) {}
  void set(int rank, const Progress& p) { per_rank_[rank] = p; }
  // A new round of tasks: its collisions count towards the total; no rank has finished it.
  void start_round(double collisions) {
    total_ += collisions;
    for (auto& p : per_rank_) p.finished = 0.0;
  }
  // Rank 0: takes in every progress message that has arrived.
  void drain() {
    int flag = 1;
    while (true) {
      MPI_Status st;
      MPI_Iprobe(MPI_ANY_SOURCE, kProgressTag, MPI_COMM_WORLD, &flag, &st);
      if (!flag) break;
      Progress p;
      MPI_Recv(&p, 4, MPI_DOUBLE, st.MPI_SOURCE, kProgressTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      per_rank_[st.MPI_SOURCE] = p;
    }
  }
  bool all_finished() const {
    for (std::size_t r = 1; r < per_rank_.size(); ++r)
      if (per_rank_[r].finished == 0.0) return false;
    return true;
  }
  void print(double elapsed) const {
    if (quiet_) return;
    double done = 0.0;
    for (const auto& p : per_rank_) done += p.done;
    const double rate = elapsed > 0 ? done / elapsed : 0.0;
    const double eta = rate > 0 ? (total_ - done) / rate : 0.0;
    std::fprintf(stderr, "kickgas: %5.1f%% (%.3g of %.3g collisions), %.3g collisions/s, ETA %.0f s\n",
                 100.0 * done / total_, done, total_, rate, eta);
  }
  const std::vector<Progress>& ranks() const { return per_rank_; }

 private:
  std::vector<Progress> per_rank_;
  double total_;
  bool quiet_;
};

// The merge of every rank's bytes, on every rank: a binomial tree of merges up to rank 0
// (ceil(log2 P) steps, each rank holding at most two partial sums at a time), then a broadcast.
std::vector<char> tree_combine(std::vector<char> mine, const MergeBytes& merge, int rank, int ranks) {
  for (int step = 1; step < ranks; step <<= 1) {
    if (rank & step) {
      const unsigned long long n = mine.size();
      MPI_Send(&n, 1, MPI_UNSIGNED_LONG_LONG, rank - step, kReduceTag, MPI_COMM_WORLD);
      MPI_Send(mine.data(), static_cast<int>(n), MPI_CHAR, rank - step, kReduceTag, MPI_COMM_WORLD);
      break;
    }
    if (rank + step < ranks) {
      unsigned long long n = 0;
      MPI_Recv(&n, 1, MPI_UNSIGNED_LONG_LONG, rank + step, kReduceTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      std::vector<char> theirs(n);
      MPI_Recv(theirs.data(), static_cast<int>(n), MPI_CHAR, rank + step, kReduceTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      mine = merge(mine, theirs);
    }
  }
  unsigned long long n = mine.size();
  MPI_Bcast(&n, 1, MPI_UNSIGNED_LONG_LONG, 0, MPI_COMM_WORLD);
  mine.resize(n);
  MPI_Bcast(mine.data(), static_cast<int>(n), MPI_CHAR, 0, MPI_COMM_WORLD);
  return mine;
}

// This process's peak resident memory (VmHWM), MB.
double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // ru_maxrss is in kB on Linux
}

}  // namespace

std::vector<char> allgather_bytes(const std::vector<char>& mine, int ranks) {
  const int n = static_cast<int>(mine.size());
  std::vector<int> counts(ranks, 0), displs(ranks, 0);
  MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
  for (int r = 1; r < ranks; ++r) displs[r] = displs[r - 1] + counts[r - 1];
  std::vector<char> all(static_cast<std::size_t>(displs[ranks - 1] + counts[ranks - 1]));
  MPI_Allgatherv(mine.data(), n, MPI_CHAR, all.data(), counts.data(), displs.data(), MPI_CHAR, MPI_COMM_WORLD);
  return all;
}

// The ensemble is run in rounds. Round 1 runs the configured replicas of every point. At the end
// of each round the reduction (merge_replicas, docs/architecture.md) gives every rank each point's
// statistics while each rank keeps only its own replicas' reports (the others' rows carry their
// counters alone). In target mode (--target-stderr), every rank then assesses every point from
// its merged statistics alone and adds replicas (numbered on from the last) to the
// points short of their target. Replica k of point p always has the streams (seed, p, k), and the
// decisions read only the merged statistics, so the rounds, and the numbers, never depend on the
// number of ranks. --max-walltime stops the replicas that are running (at a window boundary, with
// a checkpoint) and writes the finished ones.
int run_command(int argc, const char* const* argv) {
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  RunConfig cfg;
  try {
    if (!parse_run_options(argc, argv, cfg)) return kDone;
    validate_points(cfg);
  } catch (const UsageError& e) {
    if (rank == 0) std::cerr << "kickgas run: error: " << e.what() << "\n";
    return kBadInput;
  }
  std::signal(SIGTERM, request_stop);
  std::signal(SIGUSR1, request_stop);
  const auto wall0 = Clock::now();
  const bool checkpointing = !cfg.output.empty();
  const bool target_mode = !cfg.target_stderr.empty();
  const std::uint64_t fingerprint = config_fingerprint(cfg);
  if (checkpointing && rank == 0) std::filesystem::create_directories(checkpoint_dir(cfg.output));
  MPI_Barrier(MPI_COMM_WORLD);
  const auto out_of_time = [&] { return cfg.max_walltime > 0 && seconds_since(wall0) >= cfg.max_walltime; };

  std::vector<std::uint64_t> task_collisions(cfg.points());  // equilibration + production, per replica
  std::vector<PointResult> points(cfg.points());
  for (int p = 0; p < cfg.points(); ++p) {
    const ModelParams m = cfg.point_model(p);
    task_collisions[p] = replica_collisions(m, cfg.control);
    points[p].index = p;
    points[p].model = m;
    points[p].units = derive_units(m);
  }
  std::vector<int> planned(cfg.points(), cfg.replicas);  // replicas each point is to have
  std::vector<int> started(cfg.points(), 0);             // replicas given to a round so far

  ProgressBoard board(ranks, 0.0, cfg.quiet);
  Progress mine;
  auto last_report = Clock::now(), last_checkpoint = Clock::now();
  double done_before = 0.0;  // collisions of this rank's finished tasks, all rounds
  const auto report_progress = [&](double done_now, bool final_message) {
    Progress p = mine;
    p.done = done_now;
    p.busy = seconds_since(wall0);
    p.finished = final_message ? 1.0 : 0.0;
    if (rank == 0) {
      board.set(0, p);
      board.drain();
      board.print(seconds_since(wall0));
    } else {
      MPI_Send(&p, 4, MPI_DOUBLE, 0, kProgressTag, MPI_COMM_WORLD);
    }
  };

  int rounds = 0;
  double reduce_seconds = 0.0;
  bool stopped_by_walltime = false;
  std::vector<PointTarget> assessment(cfg.points());
  while (true) {
    // Tasks in (point, replica) order; rank r runs tasks r, r + P, r + 2P, ... of the round.
    std::vector<Task> tasks;
    double round_total = 0.0;
    for (int p = 0; p < cfg.points(); ++p)
      for (int k = started[p]; k < planned[p]; ++k) {
        tasks.push_back({p, cfg.first_replica + k, task_collisions[p]});
        round_total += static_cast<double>(task_collisions[p]);
      }
    if (tasks.empty()) break;
    started = planned;
    ++rounds;
    board.start_round(round_total);

    ByteWriter outcomes;                          // this round's finished tasks: their counters, no report
    std::map<std::size_t, Report> own_reports;    // and their reports, by task index
    int exit_status = kDone;
    bool timed_out = false;
    try {
      for (std::size_t t = rank; t < tasks.size() && !g_stop_requested; t += ranks) {
        if (out_of_time()) {
          timed_out = true;
          break;
        }
        const Task& task = tasks[t];
        const ModelParams m = cfg.point_model(task.point);
        const StreamKey key{cfg.seed, static_cast<std::uint32_t>(task.point), static_cast<std::uint32_t>(task.replica)};
        Replica replica(m, cfg.control, key);
        const std::string ckpt = checkpointing ? checkpoint_path(cfg.output, task.point, task.replica) : "";
        if (checkpointing && cfg.resume) {
          if (auto payload = read_checkpoint(ckpt, fingerprint)) {
            ByteReader rd(payload->data(), payload->size());
            replica.load_checkpoint(rd);
          }
        }
        const auto save = [&] {
          if (!checkpointing) return;
          ByteWriter w;
          replica.save_checkpoint(w);
          write_checkpoint(ckpt, fingerprint, w.bytes);
          last_checkpoint = Clock::now();
        };
        while (!replica.advance([&] {
          return g_stop_requested || out_of_time() || seconds_since(last_report) >= cfg.progress_interval ||
                 (cfg.checkpoint_interval > 0 && seconds_since(last_checkpoint) >= cfg.checkpoint_interval);
        })) {
          if (g_stop_requested || out_of_time()) break;
          if (cfg.checkpoint_interval > 0 && seconds_since(last_checkpoint) >= cfg.checkpoint_interval) save();
          if (seconds_since(last_report) >= cfg.progress_interval) {
            report_progress(done_before + static_cast<double>(replica.collisions_done()), false);
            last_report = Clock::now();
          }
        }
        save();  // finished: the outcome, so a resumption skips this task; stopped: where it is
        if (!replica.finished()) {
          timed_out = !g_stop_requested;
          break;
        }
        done_before += static_cast<double>(task.target);
        ReplicaOutcome outcome = replica.outcome();
        own_reports.emplace(t, std::move(outcome.report));
        outcome.report = Report{};
        outcomes.put<std::uint64_t>(t);
        write_outcome(outcomes, outcome);
      }
    } catch (const UsageError& e) {
      std::cerr << "kickgas run: error: " << e.what() << "\n";
      exit_status = kBadInput;
    } catch (const std::exception& e) {
      std::cerr << "kickgas run: error on rank " << rank << ": " << e.what() << "\n";
      exit_status = kIoError;
    }
    mine.stopped = (g_stop_requested || timed_out || exit_status != kDone) ? 1.0 : 0.0;
    report_progress(done_before, true);
    if (rank == 0) {
      while (!board.all_finished()) {
        board.drain();
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    }
    int status = exit_status, worst = 0;
    if (status == kDone && g_stop_requested) status = kInterrupted;
    MPI_Allreduce(&status, &worst, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    if (worst != kDone) {
      if (rank == 0 && worst == kInterrupted)
        std::cerr << "kickgas run: interrupted; checkpoints are in " << checkpoint_dir(cfg.output)
                  << " - run the same command with --resume to continue\n";
      return worst;
    }
    int any_timed_out = 0, mine_timed_out = timed_out ? 1 : 0;
    MPI_Allreduce(&mine_timed_out, &any_timed_out, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);

    // Reduction: every rank gets every row's counters (a few hundred bytes each) and keeps its own
    // rows' reports; the statistics come from the ranks' partial sums, merged up a tree.
    const auto reduce0 = Clock::now();
    const std::vector<char> all = allgather_bytes(outcomes.bytes, ranks);
    std::map<std::size_t, ReplicaRow> rows;  // by task index, i.e. in (point, replica) order
    ByteReader rd(all.data(), all.size());
    while (!rd.done()) {
      const auto t = rd.get<std::uint64_t>();
      ReplicaRow& row = rows[t];
      row.replica = tasks[t].replica;
      row.rank = static_cast<int>(t % static_cast<std::size_t>(ranks));
      row.outcome = read_outcome(rd);
      if (auto own = own_reports.find(t); own != own_reports.end()) row.outcome.report = std::move(own->second);
    }
    own_reports.clear();
    for (auto& [t, row] : rows) points[tasks[t].point].replicas.push_back(std::move(row));
    bool any_failed = false;
    const Combine combine = [&](const std::vector<char>& bytes, const MergeBytes& merge) {
      return tree_combine(bytes, merge, rank, ranks);
    };
    for (auto& pt : points) {
      merge_replicas(pt, combine);
      for (const auto& r : pt.replicas) any_failed = any_failed || r.outcome.failed;
    }
    reduce_seconds += seconds_since(reduce0);
    if (any_timed_out) {
      stopped_by_walltime = true;
      break;
    }
    if (!target_mode || any_failed) break;

    // The sync point: the same decisions on every rank, from the merged statistics alone.
    std::string refusal;
    for (const auto& t : cfg.target_stderr) {
      bool known = false;
      for (const auto& pt : points) known = known || has_series(pt, t.name);
      if (!known) {
        std::string names;
        for (const auto& [name, statistics] : points.front().statistics)
          names += (names.empty() ? "" : ", ") + name;
        refusal = "--target-stderr: unknown observable '" + t.name + "' (the series of this run: " + names +
                  "; --observables switches more on)";
        break;
      }
    }
    for (int p = 0; p < cfg.points() && refusal.empty(); ++p) {
      assessment[p] = assess_target(points[p], cfg.target_stderr);
      for (const auto& c : assessment[p].checks)
        if (!c.resolved) {
          refusal = "--target-stderr " + c.name + "=" + number(c.target) + ": at alpha=" + number(points[p].model.alpha) +
                    " phi=" + number(points[p].model.phi) + " the mean " + number(c.mean) + " is within " +
                    number(kResolvedMeanStderrs) + " standard errors (" + number(c.stderr_of_mean) +
                    ") of 0, so a relative standard error is undefined; drop it, or raise --replicas so that the "
                    "first round resolves it";
          break;
        }
      planned[p] = next_round_replicas(static_cast<int>(points[p].replicas.size()), assessment[p]);
    }
    if (!refusal.empty()) {
      if (rank == 0) {
        std::cerr << "kickgas run: error: " << refusal << "\n";
        if (checkpointing)
          std::cerr << "kickgas run: the finished replicas are kept in " << checkpoint_dir(cfg.output)
                    << ": correct --target-stderr and add --resume to reuse them\n";
      }
      return kBadInput;
    }
  }
  const double compute_seconds = seconds_since(wall0);
  bool any_failed = false;
  for (const auto& pt : points)
    for (const auto& r : pt.replicas) any_failed = any_failed || r.outcome.failed;
  if (target_mode)
    for (int p = 0; p < cfg.points(); ++p) assessment[p] = assess_target(points[p], cfg.target_stderr);

  ResultFileStats io;
  int io_failed = 0;
  if (!cfg.output.empty()) {
    try {
      RunConfigParams params = run_config_params(cfg);
      for (const auto& pt : points)
        if (static_cast<std::int64_t>(pt.replicas.size()) != params.replicas_per_point) params.replicas_per_point = 0;
      io = write_result_file(MPI_COMM_WORLD, cfg.output, params, points);
    } catch (const std::exception& e) {
      if (rank == 0) std::cerr << "kickgas run: error writing " << cfg.output << ": " << e.what() << "\n";
      io_failed = 1;
    }
  }
  // Without a wall-time cut, a target is missed only at a point that has kTargetMaxReplicas.
  bool replica_cap = false;
  if (target_mode && !stopped_by_walltime && !any_failed)
    for (const auto& a : assessment) replica_cap = replica_cap || !a.reached;
  const auto final_status = [&] {
    if (io_failed) return kIoError;
    if (any_failed) return kReplicaFailed;
    return stopped_by_walltime || replica_cap ? kOutOfTime : kDone;
  };
  // Peak memory of every rank (collective).
  const double my_peak = peak_rss_mb();
  std::vector<double> peaks(static_cast<std::size_t>(ranks));
  MPI_Gather(&my_peak, 1, MPI_DOUBLE, peaks.data(), 1, MPI_DOUBLE, 0, MPI_COMM_WORLD);
  if (rank != 0) return final_status();

  std::cout << summary_table(points);
  if (target_mode) {
    for (int p = 0; p < cfg.points(); ++p)
      for (const auto& c : assessment[p].checks)
        std::cout << "  target " << c.name << " at alpha=" << points[p].model.alpha << " phi=" << points[p].model.phi
                  << ": relative stderr " << std::setprecision(3) << c.relative << " (target " << c.target << ", "
                  << points[p].replicas.size() << " replicas) " << (c.reached ? "reached" : "NOT reached") << "\n";
  }
  RunReport report;
  report.target_mode = target_mode;
  report.rounds = rounds;
  report.stopped_by_walltime = stopped_by_walltime;
  if (stopped_by_walltime)
    report.note = "cut by --max-walltime " + number(cfg.max_walltime) +
                  " s: which replicas finished depends on the machine's speed and load, so these numbers are not "
                  "reproducible; rerun with --resume and a larger --max-walltime to continue";
  for (int p = 0; p < cfg.points(); ++p) {
    PointRunReport m;
    for (const auto& r : points[p].replicas) m.core_seconds += r.outcome.wall_seconds;
    m.collisions_with_equilibration = task_collisions[p] * points[p].replicas.size();
    if (target_mode) m.target = assessment[p];
    report.points.push_back(m);
  }
  try {
    if (!cfg.summary_json.empty()) write_file_atomically(cfg.summary_json, summary_json(points, report));
  } catch (const std::exception& e) {
    std::cerr << "kickgas run: error: " << e.what() << "\n";
    return kIoError;
  }
  // The run summary: cost per rank, imbalance, and the share of I/O.
  const double wall = seconds_since(wall0);
  double busy_max = 0.0, busy_sum = 0.0;
  for (const auto& p : board.ranks()) {
    busy_max = std::max(busy_max, p.busy);
    busy_sum += p.busy;
  }
  const double imbalance = busy_sum > 0 ? busy_max / (busy_sum / ranks) - 1.0 : 0.0;
  if (!cfg.quiet) {
    std::fprintf(stderr, "kickgas: run summary: %d rank(s), %d round(s), wall %.2f s (compute %.2f s)\n", ranks,
                 rounds, wall, compute_seconds);
    for (int r = 0; r < ranks; ++r) {
      const auto& p = board.ranks()[r];
      std::fprintf(stderr, "  rank %d: %.3g collisions in %.2f s = %.3g collisions/s, peak memory %.1f MB\n", r, p.done,
                   p.busy, p.busy > 0 ? p.done / p.busy : 0.0, peaks[static_cast<std::size_t>(r)]);
    }
    std::fprintf(stderr, "  load imbalance (max/mean busy - 1): %.1f%%\n", 100.0 * imbalance);
    double missed = 0.0;
    for (const auto& point : points)
      for (const auto& r : point.replicas) missed += r.outcome.missed_contact_bound;
    if (cfg.control.engine == EngineKind::Bridge)
      std::fprintf(stderr, "  bridge engine: expected contacts missed, at most %.3g over all replicas (--bridge-epsilon %.3g "
                   "per pair test; docs/architecture.md)\n", missed, cfg.control.bridge_epsilon);
    std::fprintf(stderr, "  reduction %.3f s, result file %.3f s (%.2f%% of the run); non-collective transfers: %llu\n",
                 reduce_seconds, io.seconds, 100.0 * (reduce_seconds + io.seconds) / wall,
                 static_cast<unsigned long long>(io.noncollective_transfers));
  }
  if (replica_cap)
    std::cerr << "kickgas run: a target is not reached with " << kTargetMaxReplicas
              << " replicas at a point (the largest number allowed); the results are written\n";
  if (stopped_by_walltime) {
    std::cerr << "kickgas run: --max-walltime " << cfg.max_walltime << " s reached after " << rounds
              << " round(s); the finished replicas are written"
              << (checkpointing ? "; the others are checkpointed in " + checkpoint_dir(cfg.output) +
                                      ": rerun with --resume (and a larger --max-walltime) to continue"
                                : "")
              << "\n";
  } else if (checkpointing && !io_failed) {
    std::error_code ec;
    std::filesystem::remove_all(checkpoint_dir(cfg.output), ec);
  }
  return final_status();
}

}  // namespace kickgas
