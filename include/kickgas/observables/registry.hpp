#pragma once
// Observers by name. "thermo" is always constructed; the others only when asked for, so an
// observable that is not asked for costs nothing. docs/observables.md describes each.
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "kickgas/observables/common.hpp"
#include "kickgas/observables/thermo.hpp"
#include "kickgas/params.hpp"

namespace kickgas {

// Names accepted by --observables (besides "thermo", which is always on):
//   velocity      f(c) histogram and a3                        (observables/velocity.hpp)
//   rates         Gamma, p/p_E and their Enskog ratios         (observables/rates.hpp)
//   moments       B_n_m, b_n_m for n, m = 0..4                 (observables/moments.hpp)
//   collisional   collisional averages and their histograms    (observables/collisional.hpp)
//   structure     g(r), Y, Y_minus, Y_plus, <c1.c2>(r), chi_minus, <c1.c2>_dyn (observables/structure.hpp)
//   recollisions  R0, R1                                       (observables/recollisions.hpp)
//   snapshot      final positions and velocities               (observables/snapshot.hpp)
std::vector<std::string> optional_observable_names();

// thermo first, then the named observers in the order asked for (a repeated name counts once),
// then "trajectory" (observables/trajectory.hpp) when the context asks for frames
// (--trajectory-interval, --snapshot-times).
// Throws std::invalid_argument for an unknown name.
template <int D>
std::vector<std::unique_ptr<Observer<D>>> make_observers(const std::vector<std::string>& names,
                                                         const ObserverContext& ctx);

}  // namespace kickgas
