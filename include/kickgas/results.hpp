#pragma once
// Merged results per (alpha, phi) point, the summary JSON and the summary table.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "kickgas/observer.hpp"
#include "kickgas/params.hpp"
#include "kickgas/run.hpp"
#include "kickgas/statistics.hpp"
#include "kickgas/target.hpp"
#include "kickgas/verdicts.hpp"

namespace kickgas {

struct ReplicaRow {
  int replica = 0;
  int rank = 0;  // the MPI rank that ran it (it writes the replica's rows of the result file)
  ReplicaOutcome outcome;
};

struct PointResult {
  int index = 0;
  ModelParams model;
  DerivedUnits units;
  std::vector<ReplicaRow> replicas;  // ordered by replica number
  Report merged;                     // the replicas' reports merged in replica order
  std::uint64_t collisions() const;
};

// What the point cost on this machine (never part of the physics results): production
// collisions per second of production wall-clock time, and wall-clock ns per particle-kick,
// over all replicas (sums of collisions, kicks and wall seconds, then the ratio).
struct PointPerformance {
  double wall_seconds = 0.0;             // equilibration + production, summed over replicas
  double production_wall_seconds = 0.0;  // production batches, summed over replicas
  double collisions_per_second = 0.0;    // NaN without production time
  double ns_per_particle_kick = 0.0;     // NaN without kicks
};
PointPerformance point_performance(const PointResult& point);

// Merges the replicas' reports in replica order (floating-point sums in a fixed order, so the
// result never depends on which rank ran which replica).
void merge_replicas(PointResult& point);

// Mean and standard error of every series of the point (all batches of all replicas).
std::map<std::string, Estimate> point_estimates(const PointResult& point);

// The verdicts of the point's merged data (verdicts.hpp): the summary shows a statistic whose
// error bar is not meaningful with its status instead of "+-".
Verdicts point_verdicts(const PointResult& point);

// The driver's report of a `kickgas run` (docs/jobs.md): the summary JSON's "run" object and, per
// point, the cost and the --target-stderr members.
struct PointRunReport {
  double core_seconds = 0.0;  // the replicas' wall_seconds, summed
  std::uint64_t collisions_with_equilibration = 0;
  std::optional<PointTarget> target;  // in target mode
};
struct RunReport {
  bool target_mode = false;
  int rounds = 0;
  bool stopped_by_walltime = false;  // then also "machine_dependent"
  std::string note;                  // written when not empty
  std::vector<PointRunReport> points;  // one per point, in point order
};

// The summary JSON (docs/output-format.md): {"run": {...}, "points": [{"alpha", "phi", "N", "dim",
// "K", "replicas", "collisions", ["errors",] "observables": {NAME: {"mean", "stderr"[, "status",
// "reason", "stderr_meaningful"]}}[, "notes"][, the run report's members]}]}, one point per line;
// "run" and the per-point run members only when run is given. Non-finite numbers are null.
std::string summary_json(const std::vector<PointResult>& points, const std::optional<RunReport>& run = std::nullopt);
// Writes contents to a temporary file beside path and renames it to path.
void write_file_atomically(const std::string& path, const std::string& contents);
std::string summary_table(const std::vector<PointResult>& points);

}  // namespace kickgas
