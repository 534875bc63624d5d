#pragma once
// One replica: initial state, equilibration, production in batches. Knows nothing of MPI.
#include <cstdint>
#include <string>
#include <vector>

#include "kickgas/observer.hpp"
#include "kickgas/params.hpp"
#include "kickgas/rng.hpp"

namespace kickgas {

struct RunControl {
  double equilibration = 50.0;   // collisions per particle (pair collisions / N) before measuring
  double production = 200.0;     // collisions per particle measured
  int batches = 16;              // production is cut into this many batches (error bars)
  double sample_interval = 1.0;  // static samples every this many Enskog mean free times
  std::vector<std::string> observables;  // optional observers, by name (thermo is always on)
  double min_cell_side = 1.0;            // engine tuning (docs/performance.md)
  double max_cells_per_particle = 4.0;
};

struct ReplicaOutcome {
  Report report;                        // per-batch series and histograms of this replica
  std::uint64_t collisions = 0;         // production collisions
  std::uint64_t kicks = 0;              // production kicks (synchronous, or Poisson / N)
  double simulated_time = 0.0;          // production duration
  double wall_seconds = 0.0;            // equilibration + production
  std::uint64_t windows = 0;            // prediction windows
  std::uint64_t cell_crossings = 0;
  std::size_t engine_bytes = 0;         // engine memory at the end
  bool failed = false;
  std::string error;                    // set when the replica stopped (inelastic collapse)
};

ReplicaOutcome run_replica(const ModelParams& model, const RunControl& control, const StreamKey& key);

}  // namespace kickgas
