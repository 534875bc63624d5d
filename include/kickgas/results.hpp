#pragma once
// Merged results per (alpha, phi) point, the summary JSON and the summary table.
#include <map>
#include <string>
#include <vector>

#include "kickgas/observer.hpp"
#include "kickgas/params.hpp"
#include "kickgas/run.hpp"
#include "kickgas/statistics.hpp"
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

// Series names that measure the machine, not the physics: excluded from reproducibility checks.
bool is_performance_series(const std::string& name);

// Merges the replicas' reports in replica order (floating-point sums in a fixed order, so the
// result never depends on which rank ran which replica).
void merge_replicas(PointResult& point);

// Mean and standard error of every series of the point (all batches of all replicas).
std::map<std::string, Estimate> point_estimates(const PointResult& point);

// The verdicts of the point's merged data (verdicts.hpp): the summary shows a statistic whose
// error bar is not meaningful with its status instead of "+-".
Verdicts point_verdicts(const PointResult& point);

// {"points": [{"alpha", "phi", "N", "K", "replicas", "collisions", "observables": {NAME: {"mean",
// "stderr"[, "status", "reason", "stderr_meaningful"]}}}]}, written to a temporary file and renamed.
// point_members[p], when given, is added to point p's object and run_members, when not empty, as
// a top-level "run" object (JSON member lists, "key": value, ...: the driver's target-mode report).
std::string summary_json(const std::vector<PointResult>& points, const std::vector<std::string>& point_members = {},
                         const std::string& run_members = "");
void write_file_atomically(const std::string& path, const std::string& contents);
std::string summary_table(const std::vector<PointResult>& points);

}  // namespace kickgas
