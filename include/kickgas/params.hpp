#pragma once
// Model parameters and the units that follow from them (sigma = m = T_E = 1).
#include <cstdint>
#include <string>

namespace kickgas {

enum class Lattice { Hexagonal, Square };
enum class KickScheme { Synchronous, Poisson };

struct ModelParams {
  int dim = 2;
  int N = 1000;
  double phi = 0.2;
  double alpha = 0.9;
  double kicks_per_collision = 10.0;  // K: kicks per Enskog mean free time 1/omega_E
  KickScheme kick_scheme = KickScheme::Synchronous;
  bool subtract_mean_kick = true;
  Lattice lattice = Lattice::Hexagonal;
};

// Everything derived from ModelParams. At alpha = 1 the system is not driven and T = 1 is the
// initial (and conserved) temperature; otherwise xi0 is set so that T_E (eq. T-Ensk) is 1.
struct DerivedUnits {
  bool driven = false;
  double number_density = 0.0;  // n = N / L^d
  double box_length = 0.0;      // L
  double chi_E = 1.0;           // eq. vlcs
  double omega_E = 0.0;         // eq. omega-Ensk at T = T_E = 1: per-particle collision rate
  double xi0_squared = 0.0;     // noise strength: velocity variance per component per unit time
  double kick_interval = 0.0;   // dt = 1 / (K omega_E), synchronous kicks
  double poisson_rate = 0.0;    // K omega_E kicks per particle per unit time, Poisson kicks
  // Expected injected power (whole system): N (d/2) xi0^2, times (1 - 1/N) when the mean kick
  // is removed (the removed part carries exactly 1/N of the variance).
  double injected_power = 0.0;
};

DerivedUnits derive_units(const ModelParams& p);

// Human-readable "alpha=0.5 phi=0.2 N=1000" for messages.
std::string describe(const ModelParams& p);

}  // namespace kickgas
