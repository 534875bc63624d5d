#pragma once
// Merged results per (alpha, phi) point, the summary JSON and the summary table.
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "kickgas/batch_correlation.hpp"
#include "kickgas/observables/structure.hpp"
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

// One series of a point over all batches of all replicas (from SeriesSums, statistics.hpp).
struct SeriesStatistics {
  Estimate estimate;
  BatchCorrelation correlation;  // the lag-1 test (batch_correlation.hpp)
  double scatter_ratio = std::numeric_limits<double>::quiet_NaN();  // replica_scatter_ratio
  std::size_t sequences = 0;  // replicas that have the series
  std::size_t longest = 0;    // batches of the longest (the result file's row width)
};

struct PointResult {
  int index = 0;
  ModelParams model;
  DerivedUnits units;
  // Every replica, ordered by replica number. After a run on several ranks, the rows of the
  // replicas another rank ran carry their counters and error but an empty report.
  std::vector<ReplicaRow> replicas;
  // The histograms and notes of all replicas. The series and arrays of all replicas, in replica
  // order, only where one process holds every row (merge_replicas without a combine).
  Report merged;
  // Filled by merge_replicas: every series' statistics, the longest replica's length of every
  // array, and (after a run) the contact fits that diagnose_contact reads.
  bool reduced = false;
  std::map<std::string, SeriesStatistics> statistics;
  std::map<std::string, std::size_t> array_widths;
  std::map<std::pair<std::string, double>, obs::ContactExponent> contact_fits;  // by (side, delta_hi)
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

// Combines the ranks' partial sums: each rank passes its own (bytes) and gets the merge of all,
// merge(a, b) being the merge of two; the driver's is a tree over MPI_COMM_WORLD.
using MergeBytes = std::function<std::vector<char>(const std::vector<char>&, const std::vector<char>&)>;
using Combine = std::function<std::vector<char>(const std::vector<char>& mine, const MergeBytes& merge)>;

// The reduction of a point (docs/architecture.md, "The reduction"): its statistics from sums over
// the rows whose reports this process holds, combined over the processes by `combine` (exact
// sums, integer counts, maxima), so the result never depends on which rank ran which replica.
// Collective when combine is: every rank calls it for the same points in the same order.
// Without one (every row in this process), it also merges the rows' series and arrays into
// `merged`, in replica order.
void merge_replicas(PointResult& point, const Combine& combine = {});

// The contact fits diagnose_contact will read (src/diagnose_contact.cpp), into point.contact_fits,
// from each side's profile sums; batches(side) visits this process's batches of that side.
// Collective through combine.
void prepare_contact_fits(PointResult& point, const std::map<std::string, obs::ContactProfileSums>& sums,
                          const std::function<obs::ContactBatches(const std::string&)>& batches,
                          const obs::CombineSums& combine);

// Whether the point has a series of that name (from any replica).
bool has_series(const PointResult& point, const std::string& name);

// Mean and standard error of every series of the point (all batches of all replicas); a point
// built by hand without merge_replicas: those of its merged series.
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
