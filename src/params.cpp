#include "kickgas/params.hpp"

#include <cmath>
#include <sstream>

#include "kickgas/theory.hpp"

namespace kickgas {

DerivedUnits derive_units(const ModelParams& p) {
  DerivedUnits u;
  const int d = p.dim;
  u.driven = p.alpha < 1.0;
  u.number_density = theory::number_density(p.phi, d);
  u.box_length = std::pow(p.N / u.number_density, 1.0 / d);
  u.chi_E = theory::chi_E(p.phi, d);
  u.omega_E = theory::omegaE(1.0, p.phi, d);
  if (u.driven) {
    u.xi0_squared = theory::xi0_squared_for_TE(1.0, p.alpha, p.phi, d);
    u.kick_interval = 1.0 / (p.kicks_per_collision * u.omega_E);
    u.poisson_rate = p.kicks_per_collision * u.omega_E;
    const bool removes_mean = p.kick_scheme == KickScheme::Synchronous && p.subtract_mean_kick;
    u.injected_power = p.N * 0.5 * d * u.xi0_squared * (removes_mean ? 1.0 - 1.0 / p.N : 1.0);
  }
  return u;
}

std::string describe(const ModelParams& p) {
  std::ostringstream s;
  s << "alpha=" << p.alpha << " phi=" << p.phi << " N=" << p.N << " d=" << p.dim;
  return s.str();
}

}  // namespace kickgas
