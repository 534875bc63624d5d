#pragma once
// Collision policies: what restitution applies to a collision, and what (if anything) is done to
// the velocities after it. Constant restitution needs no policy at all (a null pointer), so the
// plain model pays nothing for the guards. Collapse guards implement this interface.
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

}  // namespace kickgas
