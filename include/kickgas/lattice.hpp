#pragma once
// Initial states: particles on a lattice, Maxwellian velocities at T = 1, zero total momentum.
#include <vector>

#include "kickgas/params.hpp"
#include "kickgas/rng.hpp"
#include "kickgas/vec.hpp"

namespace kickgas {

// N sites of a square or hexagonal lattice (2D; simple cubic in 3D) filling the periodic box
// of side L, with the row/column counts chosen to maximise the nearest-site distance. Throws
// std::invalid_argument when that distance is below sigma (phi too high for the lattice).
template <int D>
std::vector<Vec<D>> lattice_positions(int N, double box, Lattice kind);

// Maxwellian velocities with zero total momentum, scaled so that the centre-of-mass-frame
// temperature 2 K / (d (N - 1)) is exactly T.
template <int D>
std::vector<Vec<D>> maxwellian_velocities(int N, double T, RandomStream& stream);

}  // namespace kickgas
