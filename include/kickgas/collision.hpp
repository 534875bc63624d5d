#pragma once
// The collision record and the restitution rule.
#include <cstdint>

#include "kickgas/vec.hpp"

namespace kickgas {

// One immutable record per collision; every observer reads this and recomputes nothing
// the engine already knows. Units: sigma = m = 1, time in sigma sqrt(m / T_E).
template <int D>
struct CollisionRecord {
  std::uint64_t index;  // 0-based sequence number of the collision in this replica
  double time;          // time since the start of the replica
  int i, j;             // the colliding particles
  double distance;      // centre distance at contact (1 up to round-off; checked in tests)
  Vec<D> normal;        // unit contact vector, from j to i
  Vec<D> vi_before, vj_before, vi_after, vj_after;
  double restitution;   // the alpha that was applied to this collision
  // The momentum given to i along n (m = 1): (1 + alpha)/2 |g . n| by the restitution rule,
  // plus the normal part of a collapse guard's change (a rotation of g), so that the collisional
  // virial sum(r_ij . Delta p_i) is that of the velocities actually applied.
  double impulse;

  double normal_relative_velocity() const { return (vi_before - vj_before).dot(normal); }
  // Kinetic energy lost in this collision, (1 - alpha^2) g_n^2 / 4 for m = 1.
  double energy_loss() const {
    return 0.5 * (vi_before.squaredNorm() + vj_before.squaredNorm() - vi_after.squaredNorm() -
                  vj_after.squaredNorm());
  }
};

// Smooth inelastic collision with normal restitution alpha: the normal relative velocity
// g.n becomes -alpha g.n, the tangential part and the total momentum are unchanged.
// Returns the impulse magnitude. n points from j to i, and g.n < 0 for an approaching pair.
template <int D>
inline double apply_restitution(Vec<D>& vi, Vec<D>& vj, const Vec<D>& n, double alpha) {
  const double gn = (vi - vj).dot(n);
  const double half_change = 0.5 * (1.0 + alpha) * gn;
  vi -= half_change * n;
  vj += half_change * n;
  return -half_change;
}

}  // namespace kickgas
