#include <stdexcept>

#include "kickgas/observables/registry.hpp"

namespace kickgas {

std::vector<std::string> optional_observable_names() { return {}; }

template <int D>
std::vector<std::unique_ptr<Observer<D>>> make_observers(const std::vector<std::string>& names,
                                                         const ObserverContext& ctx) {
  std::vector<std::unique_ptr<Observer<D>>> out;
  ThermoReference ref{ctx.model.N, ctx.units.omega_E, ctx.units.injected_power, ctx.units.driven};
  out.push_back(std::make_unique<ThermoObserver<D>>(ref));
  for (const auto& name : names) {
    if (name == "thermo") continue;
    throw std::invalid_argument("unknown observable '" + name + "'");
  }
  return out;
}

template std::vector<std::unique_ptr<Observer<2>>> make_observers<2>(const std::vector<std::string>&,
                                                                     const ObserverContext&);
template std::vector<std::unique_ptr<Observer<3>>> make_observers<3>(const std::vector<std::string>&,
                                                                     const ObserverContext&);

}  // namespace kickgas
