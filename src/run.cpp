#include "kickgas/run.hpp"

#include <chrono>
#include <memory>
#include <stdexcept>

#include "kickgas/setup.hpp"
#include "kickgas/observables/registry.hpp"
#include "kickgas/observables/trajectory.hpp"
#include "kickgas/serialize.hpp"

namespace kickgas {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

enum class Phase : std::uint8_t { Equilibration, Production, Finished };

}  // namespace

// Longest prediction window, in Enskog mean free times (see engine_config).
constexpr double kWindowMeanFreeTimes = 8.0;

EngineConfig engine_config(const ModelParams& model, const RunControl& control, const StreamKey& key) {
  const DerivedUnits units = derive_units(model);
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
  // Windows (prediction horizons) of 8 mean free times when no kick ends them sooner: longer
  // ones are cheaper to restart per collision, but predict further ahead than needed
  // (measured best between 4 and 8; docs/performance.md).
  cfg.max_window = std::min(cfg.max_window, kWindowMeanFreeTimes / units.omega_E);
  cfg.min_cell_side = control.min_cell_side;
  cfg.max_cells_per_particle = control.max_cells_per_particle;
  cfg.pair_list_skin = control.pair_list_skin;
  cfg.sort_interval = control.sort_interval;
  cfg.collapse_burst_limit = control.collapse_burst_limit;
  cfg.bridge_epsilon = control.bridge_epsilon;
  cfg.label = describe(model) + " replica " + std::to_string(key.replica);
  return cfg;
}

struct Replica::Impl {
  virtual ~Impl() = default;
  virtual bool advance(const std::function<bool()>& should_pause) = 0;
  virtual void save(ByteWriter& out) const = 0;
  virtual void load(ByteReader& in) = 0;
  Phase phase = Phase::Equilibration;
  std::uint64_t target = 0;
  std::uint64_t done = 0;
  ReplicaOutcome result;
};

namespace {

template <int D, class EngineT>
class ReplicaImpl final : public Replica::Impl {
 public:
  ReplicaImpl(const ModelParams& model, const RunControl& control, const StreamKey& key)
      : model_(model), control_(control), units_(derive_units(model)),
        guard_(make_collapse_guard<D>(control.guard, model.alpha, model.N, key)),
        engine_(initial_engine<D, EngineT>(model, control, key, guard_.get())) {
    ObserverContext ctx{model, units_, {}, control.trajectory_interval / units_.omega_E};
    for (double t : control.snapshot_times) ctx.snapshot_times.push_back(t / units_.omega_E);
    observers_ = make_observers<D>(control.observables, ctx);
    eq_target_ = equilibration_collisions(model, control);
    per_batch_ = control.production * model.N / control.batches;
    target = replica_collisions(model, control);
  }

  bool advance(const std::function<bool()>& should_pause) override {
    const auto wall0 = Clock::now();
    try {
      while (phase != Phase::Finished) {
        if (should_pause()) break;
        step();
      }
    } catch (const InelasticCollapse& e) {
      result.failed = true;
      result.error = e.what();
      finish();
    }
    wall_ += seconds_since(wall0);
    done = engine_.collisions();
    if (phase == Phase::Finished) result.wall_seconds = wall_;
    return phase == Phase::Finished;
  }

  void save(ByteWriter& w) const override {
    w.put(phase);
    w.put(wall_);
    if (phase == Phase::Finished) {
      write_outcome(w, result);
      return;
    }
    if (phase == Phase::Equilibration) {
      write_snapshot(w, engine_.snapshot());
      ByteWriter g;
      if (guard_) guard_->save_state(g);
      w.put_vector(g.bytes);
      return;
    }
    // Production: restart from the start of the current batch.
    w.put(batch_);
    w.put(c_start_); w.put(k_start_); w.put(t_start_);
    w.put(production_wall_);  // of the batches before this one
    write_snapshot(w, batch_start_engine_);
    w.put_vector(batch_start_observers_);
    w.put_vector(batch_start_guard_);
  }

  void load(ByteReader& r) override {
    phase = r.get<Phase>();
    wall_ = r.get<double>();
    if (phase == Phase::Finished) {
      result = read_outcome(r);
      done = target;
      return;
    }
    if (phase == Phase::Equilibration) {
      engine_.restore(read_snapshot<typename EngineT::Snapshot>(r));
      load_guard(r.get_vector<char>());
      done = engine_.collisions();
      return;
    }
    batch_ = r.get<int>();
    c_start_ = r.get<std::uint64_t>(); k_start_ = r.get<std::uint64_t>(); t_start_ = r.get<double>();
    production_wall_ = r.get<double>();
    batch_start_engine_ = read_snapshot<typename EngineT::Snapshot>(r);
    batch_start_observers_ = r.get_vector<char>();
    batch_start_guard_ = r.get_vector<char>();
    engine_.restore(batch_start_engine_);
    load_guard(batch_start_guard_);
    ByteReader obs(batch_start_observers_.data(), batch_start_observers_.size());
    for (auto& o : observers_) o->load_state(obs);
    for (auto& o : observers_) engine_.add_observer(o.get());
    open_batch();
    done = engine_.collisions();
  }

 private:
  void step() {
    if (phase == Phase::Equilibration) {
      if (engine_.collisions() >= eq_target_) {
        start_production();
        return;
      }
      engine_.advance_window(eq_target_);
      return;
    }
    const auto batch_end = c_start_ + static_cast<std::uint64_t>(per_batch_ * (batch_ + 1));
    if (engine_.collisions() < batch_end) {
      engine_.advance_window(batch_end);
      return;
    }
    close_batch();
    if (++batch_ == control_.batches) {
      finish();
      return;
    }
    remember_batch_start();
    open_batch();
  }

  void start_production() {
    phase = Phase::Production;
    for (auto& o : observers_) engine_.add_observer(o.get());
    c_start_ = engine_.collisions();
    k_start_ = engine_.kicks();
    t_start_ = engine_.time();
    batch_ = 0;
    remember_batch_start();
    open_batch();
  }

  void remember_batch_start() {
    batch_start_engine_ = engine_.snapshot();
    ByteWriter w;
    for (const auto& o : observers_) o->save_state(w);
    batch_start_observers_ = std::move(w.bytes);
    ByteWriter g;
    if (guard_) guard_->save_state(g);
    batch_start_guard_ = std::move(g.bytes);
  }

  void load_guard(const std::vector<char>& bytes) {
    if (!guard_) return;
    ByteReader r(bytes.data(), bytes.size());
    guard_->load_state(r);
  }

  void open_batch() {
    batch_wall0_ = Clock::now();
    batch_t0_ = engine_.time();
    batch_c0_ = engine_.collisions();
    batch_k0_ = engine_.kicks();
    const StateView<D> s = engine_.state();
    for (auto& o : observers_) o->begin_batch(s);
  }

  void close_batch() {
    const StateView<D> s = engine_.state();
    const BatchInfo info{s.time - batch_t0_, engine_.collisions() - batch_c0_,
                         engine_.kicks() - batch_k0_};
    production_wall_ += seconds_since(batch_wall0_);
    for (auto& o : observers_) o->end_batch(s, info);
  }

  void finish() {
    phase = Phase::Finished;
    for (const auto& o : observers_) o->report(result.report);
    if (engine_.collisions() >= c_start_ && c_start_ > 0) {
      result.collisions = engine_.collisions() - c_start_;
      result.kicks = engine_.kicks() - k_start_;
      result.simulated_time = engine_.time() - t_start_;
    }
    result.production_wall_seconds = production_wall_;
    if (auto f = result.report.arrays.find(kFrameTime); f != result.report.arrays.end()) result.frames = f->second.size();
    result.windows = engine_.windows();
    result.cell_crossings = engine_.cell_crossings();
    result.engine_bytes = engine_.memory_bytes();
    if constexpr (requires { engine_.missed_contact_bound(); }) result.missed_contact_bound = engine_.missed_contact_bound();
    engine_.clear_observers();
  }

  ModelParams model_;
  RunControl control_;
  DerivedUnits units_;
  std::unique_ptr<CollapseGuard<D>> guard_;  // before engine_, which holds a pointer to it
  EngineT engine_;
  std::vector<std::unique_ptr<Observer<D>>> observers_;
  std::uint64_t eq_target_ = 0;
  double per_batch_ = 0.0;
  int batch_ = 0;
  std::uint64_t c_start_ = 0, k_start_ = 0;
  double t_start_ = 0.0;
  typename EngineT::Snapshot batch_start_engine_{};
  std::vector<char> batch_start_observers_, batch_start_guard_;
  Clock::time_point batch_wall0_{};
  double batch_t0_ = 0.0;
  std::uint64_t batch_c0_ = 0, batch_k0_ = 0;
  double wall_ = 0.0;
  double production_wall_ = 0.0;  // completed production batches
};

}  // namespace

Replica::Replica(const ModelParams& model, const RunControl& control, const StreamKey& key) {
  const auto make = [&]<int D>() -> std::unique_ptr<Impl> {
    switch (control.engine) {
      case EngineKind::NoisePath: return std::make_unique<ReplicaImpl<D, NoisePathEngine<D>>>(model, control, key);
      case EngineKind::Bridge: return std::make_unique<ReplicaImpl<D, BridgeEngine<D>>>(model, control, key);
      case EngineKind::Explicit: break;
    }
    return std::make_unique<ReplicaImpl<D, Engine<D>>>(model, control, key);
  };
  impl_ = model.dim == 3 ? make.template operator()<3>() : make.template operator()<2>();
}
Replica::~Replica() = default;
Replica::Replica(Replica&&) noexcept = default;
Replica& Replica::operator=(Replica&&) noexcept = default;

bool Replica::advance(const std::function<bool()>& should_pause) { return impl_->advance(should_pause); }
bool Replica::finished() const { return impl_->phase == Phase::Finished; }
std::uint64_t Replica::collisions_done() const { return impl_->done; }
std::uint64_t Replica::collisions_target() const { return impl_->target; }

std::uint64_t equilibration_collisions(const ModelParams& model, const RunControl& control) {
  return static_cast<std::uint64_t>(control.equilibration * model.N);
}

std::uint64_t replica_collisions(const ModelParams& model, const RunControl& control) {
  const double per_batch = control.production * model.N / control.batches;
  return equilibration_collisions(model, control) + static_cast<std::uint64_t>(per_batch * control.batches);
}
ReplicaOutcome Replica::outcome() const {
  if (!finished()) throw std::logic_error("replica outcome asked before it finished");
  return impl_->result;
}
void Replica::save_checkpoint(ByteWriter& out) const { impl_->save(out); }
void Replica::load_checkpoint(ByteReader& in) { impl_->load(in); }

ReplicaOutcome run_replica(const ModelParams& model, const RunControl& control, const StreamKey& key) {
  Replica r(model, control, key);
  r.advance([] { return false; });
  return r.outcome();
}

}  // namespace kickgas
