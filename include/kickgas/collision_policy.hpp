#pragma once
// Collision policies: what restitution applies to a collision, and what (if anything) is done to
// the velocities after it. Constant restitution needs no policy at all (a null pointer), so the
// plain model pays nothing for the guards. Collapse guards implement this interface.
#include <cassert>
#include <cstdint>

#include "kickgas/collision.hpp"

namespace kickgas {

template <int D>
class CollisionPolicy {
 public:
  virtual ~CollisionPolicy() = default;
  // rec holds the pre-collision state (time, pair, normal, velocities before).
  virtual double restitution(const CollisionRecord<D>& rec) = 0;
  // May modify the post-collision velocities (momentum must be conserved).
  virtual void after_collision(const CollisionRecord<D>& rec, Vec<D>& vi, Vec<D>& vj) = 0;
};

// The collision of particles i and j (labels) at contact separation dr (from j to i), the same in
// both engines: applies the policy's restitution and change (or the constant alpha without a
// policy) to the velocities vi and vj, and returns the record the observers receive.
template <int D>
CollisionRecord<D> collide_pair(std::uint64_t index, double time, int i, int j, const Vec<D>& dr, Vec<D>& vi,
                                Vec<D>& vj, double alpha, CollisionPolicy<D>* policy) {
  const double distance = dr.norm();
  // Costly invariant checks live in debug builds (and in the tests, which check every record).
  assert(distance > 1.0 - 1e-10 && "overlap beyond 1e-10 sigma at a collision");
  CollisionRecord<D> rec;
  rec.index = index;
  rec.time = time;
  rec.i = i;
  rec.j = j;
  rec.distance = distance;
  rec.normal = dr / distance;
  rec.vi_before = vi;
  rec.vj_before = vj;
  rec.restitution = policy ? policy->restitution(rec) : alpha;
  rec.impulse = apply_restitution<D>(vi, vj, rec.normal, rec.restitution);
  if (policy) {
    policy->after_collision(rec, vi, vj);
    // A guard's rotation moves momentum along n too: the virial needs what was applied.
    rec.impulse = rec.normal.dot(vi - rec.vi_before);
  }
  rec.vi_after = vi;
  rec.vj_after = vj;
  return rec;
}

}  // namespace kickgas
