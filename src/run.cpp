#include "kickgas/run.hpp"

#include <chrono>
#include <memory>

#include "kickgas/engine.hpp"
#include "kickgas/lattice.hpp"
#include "kickgas/observables/registry.hpp"
#include "kickgas/observables/thermo.hpp"

namespace kickgas {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

template <int D>
ReplicaOutcome run(const ModelParams& model, const RunControl& control, const StreamKey& key) {
  const auto wall0 = Clock::now();
  const DerivedUnits units = derive_units(model);
  RandomStream init_stream(key, StreamPurpose::InitialVelocities);
  auto positions = lattice_positions<D>(model.N, units.box_length, model.lattice);
  auto velocities = maxwellian_velocities<D>(model.N, 1.0, init_stream);

  EngineConfig cfg;
  cfg.box_length = units.box_length;
  cfg.alpha = model.alpha;
  if (units.driven) {
    cfg.drive = model.kick_scheme == KickScheme::Synchronous ? DriveMode::Synchronous : DriveMode::Poisson;
    cfg.kick_interval = units.kick_interval;
    cfg.poisson_rate = units.poisson_rate;
    cfg.noise_strength_sq = units.xi0_squared;
    cfg.subtract_mean_kick = model.subtract_mean_kick;
  }
  cfg.sample_interval = control.sample_interval / units.omega_E;
  cfg.min_cell_side = control.min_cell_side;
  cfg.max_cells_per_particle = control.max_cells_per_particle;
  cfg.label = describe(model) + " replica " + std::to_string(key.replica);

  ObserverContext ctx{model, units};
  auto observers = make_observers<D>(control.observables, ctx);
  Engine<D> engine(cfg, std::move(positions), std::move(velocities), key,
                   /*policy=*/nullptr);

  ReplicaOutcome out;
  const double n = model.N;
  try {
    const auto eq_target = static_cast<std::uint64_t>(control.equilibration * n);
    while (engine.collisions() < eq_target) engine.advance_window();
    for (auto& o : observers) engine.add_observer(o.get());
    const std::uint64_t c_start = engine.collisions();
    const double t_start = engine.time();
    const std::uint64_t k_start = engine.kicks();
    const double per_batch = control.production * n / control.batches;
    for (int b = 0; b < control.batches; ++b) {
      const auto batch_wall0 = Clock::now();
      const StateView<D> s0 = engine.state();
      const double t0 = s0.time;
      const std::uint64_t c0 = engine.collisions(), k0 = engine.kicks();
      for (auto& o : observers) o->begin_batch(s0);
      const auto target = c_start + static_cast<std::uint64_t>(per_batch * (b + 1));
      while (engine.collisions() < target) engine.advance_window();
      const StateView<D> s1 = engine.state();
      const BatchInfo info{s1.time - t0, engine.collisions() - c0, engine.kicks() - k0,
                           seconds_since(batch_wall0)};
      for (auto& o : observers) o->end_batch(s1, info);
    }
    out.collisions = engine.collisions() - c_start;
    out.kicks = engine.kicks() - k_start;
    out.simulated_time = engine.time() - t_start;
  } catch (const InelasticCollapse& e) {
    out.failed = true;
    out.error = e.what();
  }
  for (const auto& o : observers) o->report(out.report);
  out.wall_seconds = seconds_since(wall0);
  out.windows = engine.windows();
  out.cell_crossings = engine.cell_crossings();
  out.engine_bytes = engine.memory_bytes();
  return out;
}

}  // namespace

ReplicaOutcome run_replica(const ModelParams& model, const RunControl& control, const StreamKey& key) {
  if (model.dim == 3) return run<3>(model, control, key);
  return run<2>(model, control, key);
}

}  // namespace kickgas
