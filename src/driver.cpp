#include "kickgas/driver.hpp"

#include <mpi.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <vector>

#include "kickgas/config.hpp"
#include "kickgas/lattice.hpp"
#include "kickgas/results.hpp"
#include "kickgas/run.hpp"
#include "kickgas/serialize.hpp"

namespace kickgas {

namespace {

struct Task {
  int point;
  int replica;
};

// Checks that every point can start: box large enough for the minimum image, lattice fits.
void validate_points(const RunConfig& cfg) {
  for (int p = 0; p < cfg.points(); ++p) {
    const ModelParams m = cfg.point_model(p);
    const DerivedUnits u = derive_units(m);
    if (u.box_length <= 2.02)
      throw UsageError("--N " + std::to_string(m.N) + " with --phi " + std::to_string(m.phi) +
                       ": box side " + std::to_string(u.box_length) +
                       " sigma is below the allowed minimum 2.02 sigma; raise N or lower phi");
    try {
      if (m.dim == 2) (void)lattice_positions<2>(m.N, u.box_length, m.lattice);
      else (void)lattice_positions<3>(m.N, u.box_length, m.lattice);
    } catch (const std::invalid_argument& e) {
      throw UsageError("--phi " + std::to_string(m.phi) + ": " + e.what());
    }
  }
}

std::vector<char> gather_bytes(const std::vector<char>& mine, int rank, int ranks, std::vector<int>& counts) {
  const int n = static_cast<int>(mine.size());
  counts.assign(ranks, 0);
  MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  std::vector<int> displs(ranks, 0);
  std::vector<char> all;
  if (rank == 0) {
    for (int r = 1; r < ranks; ++r) displs[r] = displs[r - 1] + counts[r - 1];
    all.resize(displs[ranks - 1] + counts[ranks - 1]);
  }
  MPI_Gatherv(mine.data(), n, MPI_CHAR, all.data(), counts.data(), displs.data(), MPI_CHAR, 0,
              MPI_COMM_WORLD);
  return all;
}

}  // namespace

int run_command(int argc, const char* const* argv) {
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  RunConfig cfg;
  try {
    if (!parse_run_options(argc, argv, cfg)) return 0;
    validate_points(cfg);
  } catch (const UsageError& e) {
    if (rank == 0) std::cerr << "kickgas run: error: " << e.what() << "\n";
    return 2;
  }

  // Tasks in (point, replica) order; rank r runs tasks r, r + P, r + 2P, ...
  std::vector<Task> tasks;
  for (int p = 0; p < cfg.points(); ++p)
    for (int r = 0; r < cfg.replicas; ++r) tasks.push_back({p, cfg.first_replica + r});
  ByteWriter mine;
  const auto wall0 = std::chrono::steady_clock::now();
  for (std::size_t t = rank; t < tasks.size(); t += ranks) {
    const ModelParams m = cfg.point_model(tasks[t].point);
    const StreamKey key{cfg.seed, static_cast<std::uint32_t>(tasks[t].point),
                        static_cast<std::uint32_t>(tasks[t].replica)};
    const ReplicaOutcome out = run_replica(m, cfg.control, key);
    mine.put<std::uint64_t>(t);
    write_outcome(mine, out);
    if (rank == 0 && !cfg.quiet) {
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
      std::fprintf(stderr, "kickgas: rank 0 finished task %zu/%zu (%s replica %d) at %.1f s\n", t + 1,
                   tasks.size(), describe(m).c_str(), tasks[t].replica, s);
    }
  }
  std::vector<int> counts;
  const std::vector<char> all = gather_bytes(mine.bytes, rank, ranks, counts);
  if (rank != 0) return 0;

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
    row.outcome = read_outcome(rd);
  }
  bool any_failed = false;
  for (auto& pt : points) {
    merge_replicas(pt);
    for (const auto& r : pt.replicas) any_failed = any_failed || r.outcome.failed;
  }
  std::cout << summary_table(points);
  try {
    if (!cfg.summary_json.empty()) write_file_atomically(cfg.summary_json, summary_json(points));
  } catch (const std::exception& e) {
    std::cerr << "kickgas run: error: " << e.what() << "\n";
    return 4;
  }
  return any_failed ? 3 : 0;
}

}  // namespace kickgas
