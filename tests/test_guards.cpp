// The rotation collapse guards on one encounter of two particles (ctest label "unit";
// docs/collapse-guards.md). After a completely inelastic collision g lies in the tangent plane,
// g.n = 0, so a rotation by a symmetric random angle turns the pair back into contact half of
// the time: the original rule (Deltour & Barrat) makes the pair recollide at once with
// probability 1/2, and again after that with probability 1/2, so an encounter has on average 2
// collisions (the paper's doubled collision frequency, start of Sec. III). The paper's modified
// rule redraws the angle until the pair separates: exactly one collision per encounter.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "kickgas/collapse_guards.hpp"
#include "kickgas/engine.hpp"

using namespace kickgas;

namespace {

template <int D>
class CollisionLog : public Observer<D> {
 public:
  std::string name() const override { return "collision-log"; }
  void on_collision(const CollisionRecord<D>& c) override { records.push_back(c); }
  void merge(const Observer<D>&) override {}
  void report(Report&) const override {}
  void save_state(ByteWriter&) const override {}
  void load_state(ByteReader&) override {}
  std::unique_ptr<Observer<D>> clone_empty() const override { return std::make_unique<CollisionLog>(); }
  std::vector<CollisionRecord<D>> records;
};

struct Encounter {
  int collisions = 0;             // collisions of the pair before it separates for good
  bool recollided_at_once = false;  // the second collision followed the first within 1e-9
  double worst_gn_after = 1.0;    // smallest g.n/|g| after a collision (approaching < 0)
};

// One oblique encounter at alpha = 0, undriven, in a box of side 20: the first collision at
// t = 3 - sqrt(3)/2, then the guard's rotations. Runs to t = 8, long before any periodic image
// can meet (the tangential relative speed is 1/2).
template <int D>
Encounter encounter(GuardKind kind, std::uint64_t seed) {
  EngineConfig cfg;
  cfg.box_length = 20.0;
  cfg.alpha = 0.0;
  cfg.max_window = 2.0;
  Vec<D> x0 = Vec<D>::Constant(5.0), x1 = Vec<D>::Constant(5.0), v0 = Vec<D>::Zero();
  x0[0] = 2.0;
  x1[1] = 5.5;  // impact parameter b = 1/2
  v0[0] = 1.0;
  GuardParams p;
  p.kind = kind;
  const StreamKey key{seed, 0, 0};
  auto guard = make_collapse_guard<D>(p, cfg.alpha, 2, key);
  Engine<D> e(cfg, {x0, x1}, {v0, Vec<D>::Zero()}, key, guard.get());
  CollisionLog<D> log;
  e.add_observer(&log);
  while (e.time() < 8.0) e.advance_window();
  Encounter out;
  out.collisions = static_cast<int>(log.records.size());
  out.recollided_at_once = log.records.size() >= 2 && log.records[1].time - log.records[0].time < 1e-9;
  for (const auto& c : log.records) {
    const Vec<D> g = c.vi_after - c.vj_after;
    out.worst_gn_after = std::min(out.worst_gn_after, g.dot(c.normal) / g.norm());
  }
  // The first collision keeps the tangential part of g = (1, 0, ...), of length 1/2, and the
  // rotation keeps |g| (a recollision then removes its small normal part).
  if (!log.records.empty()) {
    const auto& c = log.records.front();
    EXPECT_NEAR((c.vi_after - c.vj_after).norm(), 0.5, 1e-12);
  }
  return out;
}

// 2000 encounters (seeds 0..1999) with each rule.
template <int D>
void check_rules() {
  constexpr int trials = 2000;
  int at_once = 0;
  double sum = 0.0, sum_sq = 0.0;
  for (int s = 0; s < trials; ++s) {
    const Encounter o = encounter<D>(GuardKind::Rotation, static_cast<std::uint64_t>(s));
    ASSERT_GE(o.collisions, 1);
    at_once += o.recollided_at_once ? 1 : 0;
    sum += o.collisions;
    sum_sq += static_cast<double>(o.collisions) * o.collisions;
  }
  // Binomial standard error of the fraction, sqrt(p(1-p)/n) = 0.011 at p = 1/2; 4 SE.
  const double fraction = static_cast<double>(at_once) / trials;
  const double fraction_se = std::sqrt(0.25 / trials);
  // Collisions per encounter: geometric with mean 2 and variance 2, SE sqrt(2/n) = 0.032; 4 SE.
  const double mean = sum / trials;
  const double mean_se = std::sqrt((sum_sq / trials - mean * mean) / (trials - 1));
  std::printf("  %dD rotation: recollided at once %.4f +- %.4f (1/2), collisions per encounter %.3f +- %.3f (2)\n",
              D, fraction, fraction_se, mean, mean_se);
  EXPECT_NEAR(fraction, 0.5, 4.0 * fraction_se);
  EXPECT_NEAR(mean, 2.0, 4.0 * std::sqrt(2.0 / trials));
  EXPECT_LT(mean_se, 0.05);

  for (int s = 0; s < trials; ++s) {
    const Encounter o = encounter<D>(GuardKind::RotationNoRecollision, static_cast<std::uint64_t>(s));
    ASSERT_EQ(o.collisions, 1) << "seed " << s;
    EXPECT_GT(o.worst_gn_after, 0.0) << "seed " << s;  // every accepted rotation recedes
  }
}

}  // namespace

TEST(RotationGuards, OriginalRuleRecollidesHalfTheTimeModifiedRuleNever2D) { check_rules<2>(); }
TEST(RotationGuards, OriginalRuleRecollidesHalfTheTimeModifiedRuleNever3D) { check_rules<3>(); }

// Above --guard-max-alpha (0.5) the rotation is off: the plain alpha = 0.7 collision, once.
TEST(RotationGuards, InactiveAboveTheThreshold) {
  GuardParams p;
  p.kind = GuardKind::Rotation;
  auto guard = make_collapse_guard<2>(p, 0.7, 2, StreamKey{1, 0, 0});
  CollisionRecord<2> rec{};
  rec.normal = Vec<2>(1.0, 0.0);
  Vec<2> vi(0.3, 1.0), vj(-0.2, 0.5);
  const Vec<2> vi0 = vi, vj0 = vj;
  guard->after_collision(rec, vi, vj);
  EXPECT_EQ(vi, vi0);
  EXPECT_EQ(vj, vj0);
  EXPECT_EQ(guard->restitution(rec), 0.7);
}
