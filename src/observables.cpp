#include <algorithm>
#include <stdexcept>

#include "kickgas/observables/collisional.hpp"
#include "kickgas/observables/moments.hpp"
#include "kickgas/observables/rates.hpp"
#include "kickgas/observables/recollisions.hpp"
#include "kickgas/observables/registry.hpp"
#include "kickgas/observables/snapshot.hpp"
#include "kickgas/observables/structure.hpp"
#include "kickgas/observables/trajectory.hpp"
#include "kickgas/observables/velocity.hpp"

namespace kickgas {

std::vector<std::string> optional_observable_names() {
  return {"velocity", "rates", "moments", "collisional", "structure", "recollisions", "snapshot"};
}

namespace {

template <int D>
std::unique_ptr<Observer<D>> make_optional(const std::string& name, const ObserverContext& ctx) {
  if (name == "velocity") return std::make_unique<VelocityObserver<D>>();
  if (name == "rates") return std::make_unique<RatesObserver<D>>(ctx);
  if (name == "moments") return std::make_unique<MomentsObserver<D>>(ctx);
  if (name == "collisional") return std::make_unique<CollisionalObserver<D>>(ctx);
  if (name == "structure") return std::make_unique<StructureObserver<D>>(ctx);
  if (name == "recollisions") return std::make_unique<RecollisionObserver<D>>(ctx.model.N);
  if (name == "snapshot") return std::make_unique<SnapshotObserver<D>>();
  throw std::invalid_argument("unknown observable '" + name + "'");
}

}  // namespace

template <int D>
std::vector<std::unique_ptr<Observer<D>>> make_observers(const std::vector<std::string>& names,
                                                         const ObserverContext& ctx) {
  std::vector<std::unique_ptr<Observer<D>>> out;
  ThermoReference ref{ctx.model.N, ctx.units.omega_E, ctx.units.injected_power, ctx.units.driven};
  out.push_back(std::make_unique<ThermoObserver<D>>(ref));
  std::vector<std::string> made{"thermo"};
  for (const auto& name : names) {
    if (std::find(made.begin(), made.end(), name) != made.end()) continue;
    out.push_back(make_optional<D>(name, ctx));
    made.push_back(name);
  }
  if (ctx.trajectory_interval > 0.0 || !ctx.snapshot_times.empty())
    out.push_back(std::make_unique<TrajectoryObserver<D>>(ctx.trajectory_interval, ctx.snapshot_times));
  return out;
}

template std::vector<std::unique_ptr<Observer<2>>> make_observers<2>(const std::vector<std::string>&,
                                                                     const ObserverContext&);
template std::vector<std::unique_ptr<Observer<3>>> make_observers<3>(const std::vector<std::string>&,
                                                                     const ObserverContext&);

}  // namespace kickgas
