#pragma once
// The HDF5 result file of a run (layout: docs/output-format.md). Written collectively by all
// ranks through MPI-IO, read serially (no MPI needed).
#include <mpi.h>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "kickgas/config.hpp"
#include "kickgas/results.hpp"

namespace kickgas {

// The /parameters group: the run's configuration as text, and what wrote it.
struct RunConfigParams {
  std::map<std::string, std::string> options;  // RunConfig::as_text, key -> value ("seed" included)
  std::string code_version;                    // KICKGAS_VERSION of the program that wrote the file
  std::int64_t points = 0;
  std::int64_t replicas_per_point = 0;  // 0 in a merged file whose points have different numbers
  std::int64_t first_replica = 0;       // the smallest replica number in the file
  std::uint64_t seed = 0;
  std::vector<std::string> merged_from;  // the inputs of `kickgas merge`; empty for a run
  std::string author;                    // /h5md/author name; set by read_result_file
};

RunConfigParams run_config_params(const RunConfig& cfg);
// The same from the parts, for commands with their own configuration (kickgas pair).
RunConfigParams config_params(const std::map<std::string, std::string>& options, std::uint64_t seed, int points,
                              int replicas_per_point, int first_replica);

// Where a point's random streams came from: row k used StreamKey{seed, stream_point[k],
// replicas[k].replica}. In a run's own file, seed is the run's and stream_point the point's index
// (PointResult::index); a merged file keeps what each replica had in the run that made it.
struct PointStreams {
  std::uint64_t seed = 0;
  std::vector<std::int64_t> stream_point;  // one per row
  bool operator==(const PointStreams&) const = default;
};

struct ResultFileStats {
  double seconds = 0.0;                       // wall time of the whole write, slowest rank
  std::uint64_t bytes = 0;                    // size of the file written
  std::uint64_t transfers = 0;                // raw-data writes, summed over ranks
  std::uint64_t noncollective_transfers = 0;  // of those, not done collectively by HDF5 (should be 0)
  std::string noncollective_cause;            // this rank's last such write and HDF5's reason
};

// Collective over comm: every rank passes the same points (a row for every replica of every
// point, each point reduced by merge_replicas; a row's report need only be on the rank that
// writes it) and writes the rows of the replicas it ran (ReplicaRow::rank == its rank; rows with
// a rank outside the communicator are written by rank 0). The file is written as PATH.tmp.<pid of rank 0> and renamed to PATH by rank 0 once
// complete, so PATH is never a partial file; on failure every rank throws and no PATH appears
// (an existing PATH is left as it was). Returns the same stats on every rank.
ResultFileStats write_result_file(MPI_Comm comm, const std::string& path, const RunConfig& cfg,
                                  const std::vector<PointResult>& points);
// The same from a parameters record (used by `kickgas merge`); streams, when given, has one entry
// per point (default: params.seed and each point's index).
ResultFileStats write_result_file(MPI_Comm comm, const std::string& path, const RunConfigParams& params,
                                  const std::vector<PointResult>& points,
                                  const std::vector<PointStreams>* streams = nullptr);

// Serial. Rebuilds the points in file order: each replica's series, counters and error; each
// point's `merged` (series merged in replica order, the merged histograms and notes as stored:
// per-replica histograms are not stored, so the rows' reports have none). summary_table and
// summary_json of the result print what the run printed. Throws std::runtime_error naming the
// file and the object when the file is unreadable or not a kickgas result file.
std::vector<PointResult> read_result_file(const std::string& path, RunConfigParams& params_out,
                                          std::vector<PointStreams>* streams = nullptr);

}  // namespace kickgas
