#pragma once
// Collapse guards: small collision policies beside the restitution rule, each off unless asked
// for. They keep a constant-alpha model from inelastic collapse at small alpha, and each
// changes the physics in its own way (docs/collapse-guards.md measures how).
#include <Eigen/Geometry>  // cross products (3D rotations)

#include <cmath>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "kickgas/bytes.hpp"
#include "kickgas/collision_policy.hpp"
#include "kickgas/rng.hpp"

namespace kickgas {

enum class GuardKind { None, Rotation, RotationNoRecollision, VelocityCutoff, TC, Viscoelastic };

struct GuardParams {
  GuardKind kind = GuardKind::None;
  double rotation_max_angle_deg = 2.5;  // rotation: uniform angle in [-theta_max, theta_max]
  // rotation: applied only when alpha <= this. The paper's MD section (Sec. IV) rotates "for
  // alpha <= 0.5" and "for alpha > 0.5 no such rotation was applied"; its Sec. III says "< 0.5".
  double max_alpha = 0.5;
  double velocity_cutoff = 0.0;         // velocity-cutoff: elastic when |g.n| < this;
                                        // viscoelastic: the velocity scale v_c
  double tc_time = 0.0;                 // tc: elastic when either particle collided within t_c
};

GuardKind parse_guard_kind(const std::string& name);  // throws std::invalid_argument
std::string guard_name(GuardKind kind);

// A collision policy that can also be checkpointed (its random stream, its clocks).
template <int D>
class CollapseGuard : public CollisionPolicy<D> {
 public:
  virtual void save_state(ByteWriter&) const {}
  virtual void load_state(ByteReader&) {}
};

// Rotates the post-collision relative velocity g by a random angle, keeping the centre-of-mass
// velocity (so momentum and, for the rotation alone, energy are conserved). The original rule
// accepts any angle; at alpha = 0 half of the rotations point the pair back into contact, which
// doubles the collision frequency (paper, start of Sec. III). The paper's modified rule redraws
// the angle until the pair separates.
template <int D>
class RotationGuard final : public CollapseGuard<D> {
 public:
  RotationGuard(const GuardParams& p, double alpha, const StreamKey& key, bool forbid_recollision)
      : max_angle_(p.rotation_max_angle_deg * std::numbers::pi / 180.0),
        active_(alpha <= p.max_alpha),
        alpha_(alpha),
        forbid_recollision_(forbid_recollision),
        stream_(key, StreamPurpose::CollapseGuard) {}
  double restitution(const CollisionRecord<D>&) override { return alpha_; }
  void after_collision(const CollisionRecord<D>& rec, Vec<D>& vi, Vec<D>& vj) override {
    if (!active_) return;
    const Vec<D> centre = 0.5 * (vi + vj);
    const Vec<D> g = vi - vj;
    if (g.squaredNorm() == 0.0) return;  // nothing to rotate
    Vec<D> rotated = g;
    for (int attempt = 0; attempt < 1000; ++attempt) {
      rotated = rotate(g, max_angle_ * (2.0 * stream_.uniform() - 1.0));
      if (!forbid_recollision_ || rotated.dot(rec.normal) > 0.0) break;  // receding: accepted
    }
    vi = centre + 0.5 * rotated;
    vj = centre - 0.5 * rotated;
  }
  void save_state(ByteWriter& w) const override { w.put(stream_.state()); }
  void load_state(ByteReader& r) override { stream_.restore(r.get<RandomStream::State>()); }

 private:
  // 2D: rotation by the angle; 3D: about a random axis perpendicular to g.
  Vec<D> rotate(const Vec<D>& g, double angle) {
    if constexpr (D == 2) {
      const double c = std::cos(angle), s = std::sin(angle);
      return Vec<D>(c * g[0] - s * g[1], s * g[0] + c * g[1]);
    } else {
      Vec<D> helper = std::abs(g[0]) < 0.9 * g.norm() ? Vec<D>(1, 0, 0) : Vec<D>(0, 1, 0);
      Vec<D> e1 = g.cross(helper).normalized();
      Vec<D> e2 = g.normalized().cross(e1);
      const double phi = 2.0 * std::numbers::pi * stream_.uniform();
      const Vec<D> axis = std::cos(phi) * e1 + std::sin(phi) * e2;
      // Rodrigues' formula for a rotation about an axis perpendicular to g.
      return std::cos(angle) * g + std::sin(angle) * axis.cross(g);
    }
  }
  double max_angle_;
  bool active_;
  double alpha_;
  bool forbid_recollision_;
  RandomStream stream_;
};

// Elastic collision when the normal relative velocity is below a cutoff (Luding & McNamara).
template <int D>
class VelocityCutoffGuard final : public CollapseGuard<D> {
 public:
  VelocityCutoffGuard(double alpha, double cutoff) : alpha_(alpha), cutoff_(cutoff) {}
  double restitution(const CollisionRecord<D>& rec) override {
    return std::abs(rec.normal_relative_velocity()) < cutoff_ ? 1.0 : alpha_;
  }
  void after_collision(const CollisionRecord<D>&, Vec<D>&, Vec<D>&) override {}

 private:
  double alpha_, cutoff_;
};

// The TC model (Luding & McNamara 1998): a collision is elastic when either particle has
// collided within the last t_c, which stops the collision rate from diverging.
template <int D>
class TCGuard final : public CollapseGuard<D> {
 public:
  TCGuard(double alpha, double tc, int n) : alpha_(alpha), tc_(tc), last_(n, -1e300) {}
  double restitution(const CollisionRecord<D>& rec) override {
    const bool recent = rec.time - last_[rec.i] < tc_ || rec.time - last_[rec.j] < tc_;
    last_[rec.i] = last_[rec.j] = rec.time;
    return recent ? 1.0 : alpha_;
  }
  void after_collision(const CollisionRecord<D>&, Vec<D>&, Vec<D>&) override {}
  void save_state(ByteWriter& w) const override { w.put_vector(last_); }
  void load_state(ByteReader& r) override { last_ = r.get_vector<double>(); }

 private:
  double alpha_, tc_;
  std::vector<double> last_;  // time of each particle's last collision
};

// A velocity-dependent restitution that goes to 1 as the impact velocity goes to 0:
// alpha(g_n) = 1 - (1 - alpha) (1 - exp(-|g_n| / v_c)), so slow impacts are nearly elastic
// and fast ones have the nominal alpha.
template <int D>
class ViscoelasticGuard final : public CollapseGuard<D> {
 public:
  ViscoelasticGuard(double alpha, double vc) : alpha_(alpha), vc_(vc) {}
  double restitution(const CollisionRecord<D>& rec) override {
    const double gn = std::abs(rec.normal_relative_velocity());
    return 1.0 - (1.0 - alpha_) * (1.0 - std::exp(-gn / vc_));
  }
  void after_collision(const CollisionRecord<D>&, Vec<D>&, Vec<D>&) override {}

 private:
  double alpha_, vc_;
};

// The guard for a run, or nullptr for none (the plain model then pays nothing).
template <int D>
std::unique_ptr<CollapseGuard<D>> make_collapse_guard(const GuardParams& p, double alpha, int n,
                                                      const StreamKey& key) {
  switch (p.kind) {
    case GuardKind::None: return nullptr;
    case GuardKind::Rotation: return std::make_unique<RotationGuard<D>>(p, alpha, key, false);
    case GuardKind::RotationNoRecollision: return std::make_unique<RotationGuard<D>>(p, alpha, key, true);
    case GuardKind::VelocityCutoff: return std::make_unique<VelocityCutoffGuard<D>>(alpha, p.velocity_cutoff);
    case GuardKind::TC: return std::make_unique<TCGuard<D>>(alpha, p.tc_time, n);
    case GuardKind::Viscoelastic: return std::make_unique<ViscoelasticGuard<D>>(alpha, p.velocity_cutoff);
  }
  return nullptr;
}

inline GuardKind parse_guard_kind(const std::string& name) {
  if (name == "none") return GuardKind::None;
  if (name == "rotation") return GuardKind::Rotation;
  if (name == "rotation-no-recollision") return GuardKind::RotationNoRecollision;
  if (name == "velocity-cutoff") return GuardKind::VelocityCutoff;
  if (name == "tc") return GuardKind::TC;
  if (name == "viscoelastic") return GuardKind::Viscoelastic;
  throw std::invalid_argument(name);
}

inline std::string guard_name(GuardKind kind) {
  switch (kind) {
    case GuardKind::None: return "none";
    case GuardKind::Rotation: return "rotation";
    case GuardKind::RotationNoRecollision: return "rotation-no-recollision";
    case GuardKind::VelocityCutoff: return "velocity-cutoff";
    case GuardKind::TC: return "tc";
    case GuardKind::Viscoelastic: return "viscoelastic";
  }
  return "none";
}

}  // namespace kickgas
