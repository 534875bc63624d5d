#include "kickgas/driver.hpp"

#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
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

namespace kickgas {

namespace {

// Set by SIGTERM / SIGUSR1 (a batch system's warning before the time limit). A signal handler
// can only touch a lock-free atomic, hence the one global of the program.
volatile std::sig_atomic_t g_stop_requested = 0;
extern "C" void request_stop(int) { g_stop_requested = 1; }

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

constexpr int kProgressTag = 71;
enum ExitStatus { kDone = 0, kBadInput = 2, kReplicaFailed = 3, kIoError = 4, kInterrupted = 5 };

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

std::vector<char> allgather_bytes(const std::vector<char>& mine, int ranks) {
  const int n = static_cast<int>(mine.size());
  std::vector<int> counts(ranks, 0), displs(ranks, 0);
  MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
  for (int r = 1; r < ranks; ++r) displs[r] = displs[r - 1] + counts[r - 1];
  std::vector<char> all(static_cast<std::size_t>(displs[ranks - 1] + counts[ranks - 1]));
  MPI_Allgatherv(mine.data(), n, MPI_CHAR, all.data(), counts.data(), displs.data(), MPI_CHAR, MPI_COMM_WORLD);
  return all;
}

class ProgressBoard {
 public:
  ProgressBoard(int ranks, double total, bool quiet) : per_rank_(ranks), total_(total), quiet_(quiet) {}
  void set(int rank, const Progress& p) { per_rank_[rank] = p; }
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

}  // namespace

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
  const std::uint64_t fingerprint = config_fingerprint(cfg);
  if (checkpointing && rank == 0) std::filesystem::create_directories(checkpoint_dir(cfg.output));
  MPI_Barrier(MPI_COMM_WORLD);

  // Tasks in (point, replica) order; rank r runs tasks r, r + P, r + 2P, ... The result never
  // depends on this assignment: every replica has its own random streams.
  std::vector<Task> tasks;
  double total = 0.0;
  for (int p = 0; p < cfg.points(); ++p) {
    const ModelParams m = cfg.point_model(p);
    const auto target = static_cast<std::uint64_t>(cfg.control.equilibration * m.N) +
                        static_cast<std::uint64_t>(cfg.control.production * m.N / cfg.control.batches) *
                            static_cast<std::uint64_t>(cfg.control.batches);
    for (int r = 0; r < cfg.replicas; ++r) {
      tasks.push_back({p, cfg.first_replica + r, target});
      total += static_cast<double>(target);
    }
  }
  ProgressBoard board(ranks, total, cfg.quiet);
  Progress mine;
  auto last_report = Clock::now(), last_checkpoint = Clock::now();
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

  ByteWriter outcomes;
  int exit_status = kDone;
  double done_before = 0.0;  // collisions of this rank's finished tasks
  try {
    for (std::size_t t = rank; t < tasks.size() && !g_stop_requested; t += ranks) {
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
        return g_stop_requested || seconds_since(last_report) >= cfg.progress_interval ||
               (cfg.checkpoint_interval > 0 && seconds_since(last_checkpoint) >= cfg.checkpoint_interval);
      })) {
        if (g_stop_requested) break;
        if (cfg.checkpoint_interval > 0 && seconds_since(last_checkpoint) >= cfg.checkpoint_interval) save();
        if (seconds_since(last_report) >= cfg.progress_interval) {
          report_progress(done_before + static_cast<double>(replica.collisions_done()), false);
          last_report = Clock::now();
        }
      }
      save();  // finished: the outcome, so a resumption skips this task; stopped: where it is
      if (!replica.finished()) break;
      done_before += static_cast<double>(task.target);
      outcomes.put<std::uint64_t>(t);
      write_outcome(outcomes, replica.outcome());
    }
  } catch (const UsageError& e) {
    std::cerr << "kickgas run: error: " << e.what() << "\n";
    exit_status = kBadInput;
  } catch (const std::exception& e) {
    std::cerr << "kickgas run: error on rank " << rank << ": " << e.what() << "\n";
    exit_status = kIoError;
  }
  mine.stopped = (g_stop_requested || exit_status != kDone) ? 1.0 : 0.0;
  report_progress(done_before, true);
  if (rank == 0) {
    while (!board.all_finished()) {
      board.drain();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  const double compute_seconds = seconds_since(wall0);
  int status = exit_status, worst = 0;
  if (status == kDone && g_stop_requested) status = kInterrupted;
  MPI_Allreduce(&status, &worst, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  if (worst != kDone) {
    if (rank == 0 && worst == kInterrupted)
      std::cerr << "kickgas run: interrupted; checkpoints are in " << checkpoint_dir(cfg.output)
                << " - run the same command with --resume to continue\n";
    return worst;
  }

  // Reduction: every rank gets every outcome, merged per point in replica order.
  const auto reduce0 = Clock::now();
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
  bool any_failed = false;
  for (auto& pt : points) {
    merge_replicas(pt);
    for (const auto& r : pt.replicas) any_failed = any_failed || r.outcome.failed;
  }
  const double reduce_seconds = seconds_since(reduce0);

  ResultFileStats io;
  int io_failed = 0;
  if (!cfg.output.empty()) {
    try {
      io = write_result_file(MPI_COMM_WORLD, cfg.output, cfg, points);
    } catch (const std::exception& e) {
      if (rank == 0) std::cerr << "kickgas run: error writing " << cfg.output << ": " << e.what() << "\n";
      io_failed = 1;
    }
  }
  if (rank != 0) return io_failed ? kIoError : (any_failed ? kReplicaFailed : kDone);

  std::cout << summary_table(points);
  try {
    if (!cfg.summary_json.empty()) write_file_atomically(cfg.summary_json, summary_json(points));
  } catch (const std::exception& e) {
    std::cerr << "kickgas run: error: " << e.what() << "\n";
    return kIoError;
  }
  // The run summary: cost per rank, imbalance, and the share of reduction and I/O.
  const double wall = seconds_since(wall0);
  double busy_max = 0.0, busy_sum = 0.0;
  for (const auto& p : board.ranks()) {
    busy_max = std::max(busy_max, p.busy);
    busy_sum += p.busy;
  }
  const double imbalance = busy_sum > 0 ? busy_max / (busy_sum / ranks) - 1.0 : 0.0;
  if (!cfg.quiet) {
    std::fprintf(stderr, "kickgas: run summary: %d rank(s), wall %.2f s (compute %.2f s)\n", ranks, wall,
                 compute_seconds);
    for (int r = 0; r < ranks; ++r) {
      const auto& p = board.ranks()[r];
      std::fprintf(stderr, "  rank %d: %.3g collisions in %.2f s = %.3g collisions/s\n", r, p.done, p.busy,
                   p.busy > 0 ? p.done / p.busy : 0.0);
    }
    std::fprintf(stderr, "  load imbalance (max/mean busy - 1): %.1f%%\n", 100.0 * imbalance);
    std::fprintf(stderr, "  reduction %.3f s, result file %.3f s (%.2f%% of the run); non-collective transfers: %llu\n",
                 reduce_seconds, io.seconds, 100.0 * (reduce_seconds + io.seconds) / wall,
                 static_cast<unsigned long long>(io.noncollective_transfers));
  }
  if (checkpointing && !io_failed) {
    std::error_code ec;
    std::filesystem::remove_all(checkpoint_dir(cfg.output), ec);
  }
  if (io_failed) return kIoError;
  return any_failed ? kReplicaFailed : kDone;
}

}  // namespace kickgas
