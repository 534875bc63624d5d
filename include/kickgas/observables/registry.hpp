#pragma once
// Observers by name. "thermo" is always constructed; the others only when asked for.
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "kickgas/observables/thermo.hpp"
#include "kickgas/params.hpp"

namespace kickgas {

struct ObserverContext {
  ModelParams model;
  DerivedUnits units;
};

// Names accepted by --observables (besides "thermo", which is always on).
std::vector<std::string> optional_observable_names();

template <int D>
std::vector<std::unique_ptr<Observer<D>>> make_observers(const std::vector<std::string>& names,
                                                         const ObserverContext& ctx);

}  // namespace kickgas
