// The extremes suite (ctest label "extremes"; the cases named Fast* also carry "fast" and run
// in CI). Every case either runs with its invariants - total momentum zero, no overlap beyond
// 1e-10 sigma, finite numbers, energy balance within its error - or stops with the documented
// error (docs/extremes.md). None may hang: each is bounded by a collision or time budget.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <tuple>
#include <unordered_map>

#include "kickgas/collapse_guards.hpp"
#include "kickgas/setup.hpp"
#include "kickgas/params.hpp"
#include "kickgas/results.hpp"
#include "kickgas/run.hpp"

using namespace kickgas;

namespace {

// Checks every collision record: contact distance and finite velocities.
class InvariantObserver : public Observer<2> {
 public:
  std::string name() const override { return "invariants"; }
  void on_collision(const CollisionRecord<2>& c) override {
    worst_contact = std::max(worst_contact, std::abs(c.distance - 1.0));
    finite = finite && c.vi_after.allFinite() && c.vj_after.allFinite() && std::isfinite(c.time);
    ++count;
  }
  void merge(const Observer<2>&) override {}
  void report(Report&) const override {}
  void save_state(ByteWriter&) const override {}
  void load_state(ByteReader&) override {}
  std::unique_ptr<Observer<2>> clone_empty() const override { return std::make_unique<InvariantObserver>(); }
  double worst_contact = 0.0;
  bool finite = true;
  std::uint64_t count = 0;
};

// The smallest centre distance in the system, through a hash grid of unit cells (O(N)).
double closest_pair(std::span<const Vec<2>> x, double box) {
  const int per_side = std::max(1, static_cast<int>(box));
  const double side = box / per_side;
  std::unordered_multimap<long, int> cells;
  auto key = [&](int cx, int cy) { return static_cast<long>((cx + per_side) % per_side) * per_side + (cy + per_side) % per_side; };
  for (int i = 0; i < static_cast<int>(x.size()); ++i)
    cells.emplace(key(static_cast<int>(x[i][0] / side), static_cast<int>(x[i][1] / side)), i);
  double best = 1e300;
  for (int i = 0; i < static_cast<int>(x.size()); ++i) {
    const int cx = static_cast<int>(x[i][0] / side), cy = static_cast<int>(x[i][1] / side);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy) {
        auto range = cells.equal_range(key(cx + dx, cy + dy));
        for (auto it = range.first; it != range.second; ++it) {
          if (it->second <= i) continue;
          const Vec<2> d = minimum_image<2>(x[i] - x[it->second], box, 1.0 / box);
          best = std::min(best, d.norm());
        }
      }
  }
  return best;
}

struct Case {
  double alpha, phi;
  int N;
  double K;
  GuardKind guard = GuardKind::None;
};

struct Outcome {
  bool collapsed = false;
  std::string error;
  std::uint64_t collisions = 0;
};

// Runs `collisions_per_particle` (or stops at the watchdog) and checks the invariants.
Outcome run_case(const Case& c, double collisions_per_particle, std::uint64_t seed = 1) {
  ModelParams m;
  m.N = c.N;
  m.phi = c.phi;
  m.alpha = c.alpha;
  m.kicks_per_collision = c.K;
  const StreamKey key{seed, 0, 0};
  RunControl control;
  control.guard.kind = c.guard;
  auto guard = make_collapse_guard<2>(control.guard, c.alpha, c.N, key);
  Engine<2> e = initial_engine<2>(m, control, key, guard.get());
  InvariantObserver inv;
  e.add_observer(&inv);
  Outcome out;
  const auto target = static_cast<std::uint64_t>(collisions_per_particle * c.N);
  try {
    while (e.collisions() < target) e.advance_window();
  } catch (const InelasticCollapse& err) {
    out.collapsed = true;
    out.error = err.what();
  }
  out.collisions = e.collisions();
  EXPECT_TRUE(inv.finite) << describe(m);
  EXPECT_LT(inv.worst_contact, 1e-10) << describe(m);
  Vec<2> p = Vec<2>::Zero();
  for (const auto& v : e.velocities()) {
    EXPECT_TRUE(v.allFinite());
    p += v;
  }
  EXPECT_LT(p.norm(), 1e-9 * std::sqrt(static_cast<double>(c.N))) << describe(m);
  if (!out.collapsed) {  // after the watchdog's error the clocks are not synchronised
    EXPECT_GT(closest_pair(e.positions(), e.box_length()), 1.0 - 1e-10) << describe(m);
  }
  return out;
}

}  // namespace

// alpha = 0 and 1e-9 without a guard: 400 disks at phi = 0.2 (seed 1) collapse (after 21327 and
// 20065 collisions: the watchdog's 20000 within 1e-9 time units come at once), with the
// documented error naming alpha, phi and the guard option; with the paper's modified rotation
// guard the same systems run.
TEST(FastExtremes, CompletelyInelasticCollapsesWithoutAGuard) {
  for (double alpha : {0.0, 1e-9}) {
    const Outcome o = run_case({alpha, 0.2, 400, 20.0}, 200.0);
    ASSERT_TRUE(o.collapsed) << "alpha = " << alpha << ": no collapse in " << o.collisions << " collisions";
    std::printf("  alpha = %g: collapse after %llu collisions\n", alpha, static_cast<unsigned long long>(o.collisions));
    EXPECT_NE(o.error.find("inelastic collapse (alpha="), std::string::npos) << o.error;
    EXPECT_NE(o.error.find("--collapse-guard"), std::string::npos) << o.error;
    const Outcome guarded = run_case({alpha, 0.2, 400, 20.0, GuardKind::RotationNoRecollision}, 50.0);
    EXPECT_FALSE(guarded.collapsed) << guarded.error;
  }
}

TEST(FastExtremes, NearlyElasticAndElastic) {
  EXPECT_FALSE(run_case({0.999999, 0.2, 400, 10.0}, 100.0).collapsed);
  EXPECT_FALSE(run_case({1.0, 0.2, 400, 10.0}, 100.0).collapsed);
}

// Very dilute driven disks and dense elastic and driven ones run (seed 1; the dense driven
// cases at alpha = 0.9 do not collapse within 30 collisions per particle).
TEST(FastExtremes, VeryDiluteAndDense) {
  for (double phi : {0.001, 0.01}) EXPECT_FALSE(run_case({0.8, phi, 300, 10.0}, 30.0).collapsed);
  for (double phi : {0.7, 0.8}) {
    EXPECT_FALSE(run_case({1.0, phi, 400, 10.0}, 30.0).collapsed);
    const Outcome o = run_case({0.9, phi, 400, 10.0}, 30.0);
    EXPECT_FALSE(o.collapsed) << "phi = " << phi << ": " << o.error;
  }
}

TEST(FastExtremes, TwoAndThreeParticles) {
  for (int n : {2, 3})
    for (double alpha : {0.0, 0.5, 1.0}) {
      const Outcome o = run_case({alpha, 0.1, n, 50.0}, 2000.0);
      // Three disks can collapse for alpha < 7 - 4 sqrt(3) (about 0.072): at alpha = 0 the
      // documented error is a correct outcome; two disks never collapse.
      if (n == 3 && alpha == 0.0 && o.collapsed) {
        EXPECT_NE(o.error.find("inelastic collapse (alpha=0"), std::string::npos) << o.error;
      } else {
        EXPECT_FALSE(o.collapsed) << o.error;
      }
    }
}

TEST(FastExtremes, RareAndVeryFrequentKicks) {
  EXPECT_FALSE(run_case({0.7, 0.2, 300, 0.1}, 100.0).collapsed);
  EXPECT_FALSE(run_case({0.7, 0.2, 300, 1000.0}, 3.0).collapsed);
}

// The energy balance of the extreme driven cases (exactly 1 in the steady state) within 3 standard
// errors of the 10 batch means, each SE capped (seed 5): measured 0.9964 +- 0.0080 at K = 0.1 and
// 0.9944 +- 0.0208 at K = 1000 (30 collisions per particle: the kicks dominate the cost). The SE
// of 10 batches scatters by 1/sqrt(18) = 24 %, so each cap is the 0.999 quantile of that
// estimate (sqrt(chi^2_9 / 9) < 1.76) for the SE measured with this seed and the two kick
// generators: 0.0069 and 0.0080 at K = 0.1 (cap 0.014), 0.0154 and 0.0208 at K = 1000 (0.03).
TEST(FastExtremes, EnergyBalanceAtExtremeKickRates) {
  for (const auto& [K, production, max_se] : {std::tuple{0.1, 600.0, 0.014}, std::tuple{1000.0, 30.0, 0.03}}) {
    ModelParams m;
    m.N = 300;
    m.phi = 0.2;
    m.alpha = 0.7;
    m.kicks_per_collision = K;
    RunControl c;
    c.equilibration = 20;
    c.production = production;
    c.batches = 10;
    PointResult p;
    p.model = m;
    p.replicas.push_back({0, 0, run_replica(m, c, StreamKey{5, 0, 0})});
    merge_replicas(p);
    const Estimate e = point_estimates(p).at("energy_balance");
    std::printf("  K = %g: energy balance %.4f +- %.4f\n", K, e.mean, e.stderr_of_mean);
    EXPECT_NEAR(e.mean, 1.0, 3.0 * e.stderr_of_mean) << "K = " << K;
    EXPECT_LT(e.stderr_of_mean, max_se) << "K = " << K;
  }
}

// The recollision classes with two particles under noise: each collision after the first two of
// the pair repeats the previous pair with nobody in between, so every counted collision is an R0
// and none an R1, batch by batch. (The physics of R0 against the paper is in
// test_physics_driven.cpp.)
TEST(FastExtremes, TwoParticleSceneIsAllR0) {
  ModelParams m;
  m.N = 2;
  m.phi = 0.05;
  m.alpha = 0.3;
  m.kicks_per_collision = 100.0;
  RunControl c;
  c.equilibration = 50;
  c.production = 2000;
  c.batches = 10;
  c.observables = {"recollisions"};
  const ReplicaOutcome o = run_replica(m, c, StreamKey{3, 0, 0});
  ASSERT_FALSE(o.failed) << o.error;
  ASSERT_EQ(o.report.series.at("R0").size(), 10u);
  for (double x : o.report.series.at("R0")) EXPECT_EQ(x, 1.0);
  for (double x : o.report.series.at("R1")) EXPECT_EQ(x, 0.0);
}

// N = 10^6: runs, and its engine memory per particle stays near the figure measured with this
// test (docs/performance.md, Memory; bound: the 220 bytes of the large-N target, about 25 % above
// the 175-180 measured; not in CI: about a minute).
TEST(Extremes, MillionParticles) {
  ModelParams m;
  m.N = 1000000;
  m.phi = 0.2;
  m.alpha = 0.8;
  m.kicks_per_collision = 10.0;
  RunControl c;
  c.equilibration = 0.5;
  c.production = 1.0;
  c.batches = 2;
  const ReplicaOutcome o = run_replica(m, c, StreamKey{1, 0, 0});
  ASSERT_FALSE(o.failed) << o.error;
  std::printf("N = 1e6: engine memory %.1f bytes per particle\n", static_cast<double>(o.engine_bytes) / m.N);
  EXPECT_LT(static_cast<double>(o.engine_bytes) / m.N, 220.0);
}
