#pragma once
// One replica: initial state, equilibration, production in batches, checkpoints.
// Knows nothing of MPI.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "kickgas/bytes.hpp"
#include "kickgas/collapse_guards.hpp"
#include "kickgas/observer.hpp"
#include "kickgas/params.hpp"
#include "kickgas/rng.hpp"

namespace kickgas {

// Which engine runs a replica: explicit kicks (engine.hpp, every drive), the noise-path engine
// (noise_path_engine.hpp, synchronous kicks only: whole blocks of kicks per window, the same
// trajectories) or the bridge engine (bridge_engine.hpp, synchronous kicks only: kick paths
// drawn by block summaries and refined where a pair test needs it; a cost that does not grow
// with K).
enum class EngineKind { Explicit, NoisePath, Bridge };

struct RunControl {
  double equilibration = 50.0;   // collisions per particle (pair collisions / N) before measuring
  double production = 200.0;     // collisions per particle measured
  int batches = 16;              // production is cut into this many batches (error bars)
  double sample_interval = 1.0;  // static samples every this many Enskog mean free times
  std::vector<std::string> observables;  // optional observers, by name (thermo is always on)
  double min_cell_side = 1.0;            // engine tuning (docs/performance.md)
  double max_cells_per_particle = 4.0;
  double pair_list_skin = 0.5;           // frequent synchronous kicks: Verlet-list skin, sigma (0: off)
  double sort_interval = 2.0;            // renumber in memory every this many collisions per particle (0: never)
  GuardParams guard;                     // collapse guard (none by default)
  std::vector<double> snapshot_times;    // trajectory frames at these Enskog mean free times after production start
  double trajectory_interval = 0.0;      // trajectory frames every this many Enskog mean free times (0: none)
  int collapse_burst_limit = 20000;      // watchdog (see EngineConfig)
  EngineKind engine = EngineKind::Explicit;
  double bridge_epsilon = 1e-12;         // bridge engine: failure probability of a "no contact" test
};

// Pair collisions a replica runs: equilibration * N, then the production's batches, each ending
// at the collision count c_start + floor(production * N / batches * (k + 1)). The one formula for
// the replica, the driver's progress and cost figures, and the summary.
std::uint64_t equilibration_collisions(const ModelParams& model, const RunControl& control);
std::uint64_t replica_collisions(const ModelParams& model, const RunControl& control);

struct ReplicaOutcome {
  Report report;                        // per-batch series and histograms of this replica
  std::uint64_t collisions = 0;         // production collisions
  std::uint64_t kicks = 0;              // production kicks (synchronous, or Poisson / N)
  double simulated_time = 0.0;          // production duration
  double wall_seconds = 0.0;            // equilibration + production (summed over restarts)
  double production_wall_seconds = 0.0; // the production batches alone (summed over restarts)
  std::uint64_t windows = 0;            // prediction windows
  std::uint64_t cell_crossings = 0;
  std::size_t engine_bytes = 0;         // engine memory at the end
  std::uint64_t frames = 0;             // trajectory frames in the report (observables/trajectory.hpp)
  double missed_contact_bound = 0.0;    // bridge engine: bound on the expected contacts missed (else 0)
  bool failed = false;
  std::string error;                    // set when the replica stopped (inelastic collapse)
};

// A replica that can be advanced in pieces, checkpointed between windows and resumed with a
// result bit-identical to an uninterrupted run.
class Replica {
 public:
  Replica(const ModelParams& model, const RunControl& control, const StreamKey& key);
  ~Replica();
  Replica(Replica&&) noexcept;
  Replica& operator=(Replica&&) noexcept;

  // Advances until the replica is finished (returns true) or should_pause() says stop
  // (checked between windows; returns false).
  bool advance(const std::function<bool()>& should_pause);
  bool finished() const;
  std::uint64_t collisions_done() const;   // equilibration + production so far
  std::uint64_t collisions_target() const;  // replica_collisions(model, control)
  ReplicaOutcome outcome() const;          // valid once finished

  // A checkpoint restarts from the last batch boundary of the production run (or from the
  // current window during equilibration), so that observers need no mid-batch state.
  void save_checkpoint(ByteWriter& out) const;
  void load_checkpoint(ByteReader& in);

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// Runs a replica to the end in one go.
ReplicaOutcome run_replica(const ModelParams& model, const RunControl& control, const StreamKey& key);

}  // namespace kickgas
