#pragma once
// A replica's engine from its model: the configuration in kickgas units (sigma = m = T_E = 1)
// and the initial state (lattice, Maxwellian velocities at T = 1 with zero total momentum).
// One place for the replica runner, the tests and the benchmarks.
#include "kickgas/bridge_engine.hpp"
#include "kickgas/engine.hpp"
#include "kickgas/lattice.hpp"
#include "kickgas/noise_path_engine.hpp"
#include "kickgas/params.hpp"
#include "kickgas/run.hpp"

namespace kickgas {

EngineConfig engine_config(const ModelParams& model, const RunControl& control, const StreamKey& key);

// EngineT: Engine<D> (explicit kicks), NoisePathEngine<D> or BridgeEngine<D> (synchronous kicks only).
template <int D, class EngineT = Engine<D>>
EngineT initial_engine(const ModelParams& model, const RunControl& control, const StreamKey& key,
                       CollisionPolicy<D>* policy = nullptr) {
  const DerivedUnits units = derive_units(model);
  RandomStream velocity_stream(key, StreamPurpose::InitialVelocities);
  return EngineT(engine_config(model, control, key),
                 lattice_positions<D>(model.N, units.box_length, model.lattice),
                 maxwellian_velocities<D>(model.N, 1.0, velocity_stream), key, policy);
}

}  // namespace kickgas
