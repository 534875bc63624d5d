// The bridge engine (bridge_engine.hpp) and the law it samples (bridge_law.hpp): the block
// summaries and their Gaussian-bridge midpoints have the law of the kicks they stand for; the
// bounds hold as often as they claim; the engine's collisions are contacts of approaching pairs,
// its energy books balance, its snapshots continue exactly, and its statistics are those of the
// explicit engine at the same K (BridgePhysics.*, physics label; FastBridge.* in CI).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "kickgas/bridge_law.hpp"
#include "kickgas/collapse_guards.hpp"
#include "kickgas/params.hpp"
#include "kickgas/setup.hpp"
#include "engine_comparison.hpp"
#include "recorder.hpp"

using namespace kickgas;

namespace {

using test_support::Recorder;

// One component's path over a block of n = 2^level intervals (dt = 1, kick spread 1), every
// vertex drawn through the tree from a fresh summary: W[m], S[m] for m = 0..n.
void bridge_path(const std::vector<BridgeLevel>& levels, int level, RandomStream& rng, std::vector<double>& w,
                 std::vector<double>& s) {
  const int n = 1 << level;
  w.assign(n + 1, 0.0);
  s.assign(n + 1, 0.0);
  const auto& c = levels[level].summary_root;
  const double z0 = rng.normal(), z1 = rng.normal();
  w[n] = c[0] * z0;
  s[n] = c[2] * z0 + c[3] * z1;
  for (int l = level; l >= 1; --l) {
    const int span = 1 << l;
    for (int a = 0; a < n; a += span) {
      const auto [wm, sm] = bridge_midpoint(levels[l], 1.0, w[a], s[a], w[a + span], s[a + span], rng.normal(), rng.normal());
      w[a + span / 2] = wm;
      s[a + span / 2] = sm;
    }
  }
}

using engine_comparison::model;

template <int D>
double kinetic(std::span<const Vec<D>> v) {
  double e = 0.0;
  for (const auto& x : v) e += 0.5 * x.squaredNorm();
  return e;
}

template <int D>
double closest_pair(const StateView<D>& s) {
  double best = 1e300;
  const auto n = s.positions.size();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      best = std::min(best, minimum_image<D>(s.positions[i] - s.positions[j], s.box_length, 1.0 / s.box_length).norm());
  return best;
}

}  // namespace

// The tree's vertices have the law of a walk of independent unit kicks: Var W_m = m,
// Var S_m = sum_{i < m} i^2, Cov(W_m, S_m) = sum_{i < m} i, and S at two vertices of different
// blocks covaries as the walk's does. 20000 paths of 32 intervals; 4 SE of each (co)variance
// estimate, SE = sqrt((var_x var_y + cov^2) / trials).
TEST(FastBridge, TreeHasTheLawOfTheKicks) {
  const int level = 5, n = 1 << level, trials = 20000;
  const auto levels = bridge_levels(level, 1.0, 1.0, 2, 1e-6);
  RandomStream rng(StreamKey{3, 0, 0}, StreamPurpose::BridgeRefinements);
  std::vector<double> w, s;
  const std::vector<int> probe{1, 5, 8, 16, 23, 31};
  std::vector<double> sw2(n + 1), ss2(n + 1), sws(n + 1), s8s24 = {0.0};
  for (int t = 0; t < trials; ++t) {
    bridge_path(levels, level, rng, w, s);
    for (int m : probe) sw2[m] += w[m] * w[m], ss2[m] += s[m] * s[m], sws[m] += w[m] * s[m];
    s8s24[0] += s[8] * s[24];
  }
  auto sum_sq = [](int m) { return (m - 1.0) * m * (2.0 * m - 1.0) / 6.0; };
  for (int m : probe) {
    const double vw = m, vs = sum_sq(m), c = m * (m - 1.0) / 2.0;
    EXPECT_NEAR(sw2[m] / trials, vw, 4.0 * vw * std::sqrt(2.0 / trials)) << m;
    EXPECT_NEAR(ss2[m] / trials, vs, 4.0 * std::max(vs, 1e-12) * std::sqrt(2.0 / trials)) << m;
    EXPECT_NEAR(sws[m] / trials, c, 4.0 * std::sqrt((vw * vs + c * c) / trials)) << m;
  }
  // Cov(S_8, S_24) of the walk: sum over kicks j of (8 - 1 - j)_+ (24 - 1 - j)_+.
  double c = 0.0;
  for (int j = 0; j < 7; ++j) c += (7.0 - j) * (23.0 - j);
  EXPECT_NEAR(s8s24[0] / trials, c, 4.0 * std::sqrt((sum_sq(8) * sum_sq(24) + c * c) / trials));
}

// A block of two intervals is fixed by its ends (no spread), and one of one has no bound.
TEST(FastBridge, SmallBlocksAreExact) {
  const auto levels = bridge_levels(3, 0.7, 0.01, 3, 1e-12);
  EXPECT_EQ(levels[1].child_root[0], 0.0);
  EXPECT_EQ(levels[1].child_root[3], 0.0);
  EXPECT_EQ(levels[1].spread, 0.0);
  // Kicks 0.3 then -0.5 from W = 0.2: the middle is W = 0.5, S = dt * 0.2.
  const double dt = 0.01, wa = 0.2, k0 = 0.3, k1 = -0.5;
  const double wb = wa + k0 + k1, sb = 2 * dt * wa + dt * k0;
  const auto [wm, sm] = bridge_midpoint(levels[1], dt, wa, 0.0, wb, sb, 1.0, -2.0);
  EXPECT_NEAR(wm, wa + k0, 1e-14);
  EXPECT_NEAR(sm, dt * wa, 1e-14);
}

// The bound of an undrawn block holds at least as often as claimed: with a block failure
// probability of 0.05, materialised walks of 4 to 64 kicks exceed it in at most 5% of blocks (plus
// 3 SE of the observed fraction), in 2D and 3D (the chi-square tails differ).
template <int D>
void check_bound_failures(int level) {
  const int n = 1 << level, trials = 4000;
  const double dt = 0.5, sigma = 1.3, p = 0.05;
  const auto levels = bridge_levels(level, sigma, dt, D, p);
  RandomStream rng(StreamKey{4, 0, 0}, StreamPurpose::BridgeRefinements);
  auto draw = [&] {
    Vec<D> x;
    for (int d = 0; d < D; ++d) x[d] = rng.normal();
    return x;
  };
  int failures = 0;
  double worst_ratio = 0.0;
  for (int t = 0; t < trials; ++t) {
    std::vector<Vec<D>> w(n + 1, Vec<D>::Zero()), s(n + 1, Vec<D>::Zero());
    w[0] = draw();  // any start velocity
    for (int j = 0; j < n; ++j) {
      s[j + 1] = s[j] + dt * w[j];
      w[j + 1] = w[j] + sigma * draw();
    }
    double dev = 0.0;
    for (int m = 0; m <= n; ++m) dev = std::max(dev, (s[m] - s[0] - (m / double(n)) * (s[n] - s[0])).norm());
    const double bound = bridge_bound(levels[level], w[0], s[0], w[n], s[n]);
    failures += dev > bound;
    worst_ratio = std::max(worst_ratio, dev / bound);
  }
  const double f = double(failures) / trials;
  std::printf("  d=%d, %d intervals: block failures %d of %d (claimed at most %.2f); largest deviation / bound %.3f\n",
              D, n, failures, trials, p, worst_ratio);
  EXPECT_LE(f, p + 3.0 * std::sqrt(p * (1 - p) / trials));
}

TEST(FastBridge, BoundsHoldAsOftenAsClaimed) {
  for (int level : {2, 3, 4, 6}) {
    check_bound_failures<2>(level);
    check_bound_failures<3>(level);
  }
}

// Every collision is a contact of an approaching pair, no pair overlaps at a window end or a
// static sample, the
// kinetic energy changes by the kicks' records less the collisions' losses, and the total
// momentum stays zero; alpha = 0.9 at K = 100 and 1000, alpha = 0 with the rotation guard.
// A missed contact shows up as a pair closer than 1 at a static sample (samples every 0.05 mean
// free times here; a pass-through lasts about a mean free time, a graze at impact parameter
// 1 - 1e-3 a tenth of one).
template <int D>
struct ClosestInSamples : Recorder<D> {
  double closest = 1e300;
  void on_sample(const StateView<D>& s) override {
    Recorder<D>::on_sample(s);
    closest = std::min(closest, closest_pair<D>(s));
  }
};

template <int D>
void check_books(const ModelParams& m, double collisions_per_particle, const GuardParams& guard = {}) {
  RunControl control;
  control.sample_interval = 0.05;
  const StreamKey key{9, 0, 0};
  auto policy = make_collapse_guard<D>(guard, m.alpha, m.N, key);
  BridgeEngine<D> e = initial_engine<D, BridgeEngine<D>>(m, control, key, policy.get());
  ClosestInSamples<D> r;
  e.add_observer(&r);
  const double e0 = kinetic<D>(e.velocities());
  double closest = 1e300;
  const auto target = static_cast<std::uint64_t>(collisions_per_particle * m.N);
  int windows = 0;
  while (e.collisions() < target) {
    e.advance_window(target);
    if (++windows % 50 == 0) closest = std::min(closest, closest_pair<D>(e.state()));
  }
  closest = std::min(closest, closest_pair<D>(e.state()));
  double lost = 0.0;
  for (const auto& c : r.records) {
    lost += c.energy_loss();
    ASSERT_NEAR(c.distance, 1.0, 1e-9);
    ASSERT_LT(c.normal_relative_velocity(), 0.0);
  }
  Vec<D> p = Vec<D>::Zero();
  for (const auto& v : e.velocities()) p += v;
  std::printf("  d=%d alpha=%.2f K=%g: %zu collisions, %llu windows of up to %d kicks, %llu refinements, "
              "%llu probabilistic tests (missed-contact bound %.2g), closest pair %.12f (in %zu samples %.12f)\n",
              D, m.alpha, m.kicks_per_collision, r.records.size(), static_cast<unsigned long long>(e.windows()),
              e.window_kicks(), static_cast<unsigned long long>(e.refinements()),
              static_cast<unsigned long long>(e.probabilistic_tests()), e.missed_contact_bound(), closest,
              r.sample_times.size(), r.closest);
  EXPECT_GT(closest, 1.0 - 1e-9);
  EXPECT_GT(r.sample_times.size(), 20u);
  EXPECT_GT(r.closest, 1.0 - 1e-9);
  EXPECT_NEAR(kinetic<D>(e.velocities()) - e0, r.kick_energy - lost, 1e-9 * (r.kick_energy + lost + e0));
  EXPECT_LT(p.norm(), 1e-9 * std::sqrt(2 * e0));
  EXPECT_GT(e.probabilistic_tests(), 0u);
  EXPECT_LE(e.missed_contact_bound(), 1e-12 * static_cast<double>(e.probabilistic_tests()) * (1 + 1e-12));
}

TEST(FastBridge, BooksBalance2D) {
  check_books<2>(model(2, 400, 0.2, 0.9, 100.0), 10.0);
  check_books<2>(model(2, 400, 0.2, 0.9, 1000.0), 5.0);
  GuardParams g;
  g.kind = GuardKind::Rotation;
  check_books<2>(model(2, 400, 0.2, 0.0, 1000.0), 5.0, g);
}

TEST(FastBridge, BooksBalance3D) { check_books<3>(model(3, 500, 0.2, 0.9, 1000.0), 3.0); }

// A snapshot taken between windows continues bit-identically, also after a batch end inside a
// window (an early end, then one interval to the next kick) and with halves kept.
TEST(FastBridge, SnapshotContinuesExactly) {
  const ModelParams m = model(2, 400, 0.2, 0.5, 300.0);
  const StreamKey key{5, 0, 0};
  BridgeEngine<2> a = initial_engine<2, BridgeEngine<2>>(m, RunControl{}, key);
  while (a.collisions() < 1234) a.advance_window(1234);  // ends early, at a collision
  a.advance_window();
  const auto snap = a.snapshot();
  BridgeEngine<2> b = initial_engine<2, BridgeEngine<2>>(m, RunControl{}, key);
  b.restore(snap);
  Recorder<2> ra, rb;
  a.add_observer(&ra);
  b.add_observer(&rb);
  for (int w = 0; w < 200; ++w) a.advance_window(), b.advance_window();
  ASSERT_GT(ra.records.size(), 100u);
  ASSERT_EQ(ra.records.size(), rb.records.size());
  for (std::size_t k = 0; k < ra.records.size(); ++k) {
    ASSERT_EQ(ra.records[k].time, rb.records[k].time) << k;
    ASSERT_EQ(ra.records[k].i, rb.records[k].i) << k;
  }
  for (int i = 0; i < m.N; ++i) ASSERT_EQ(a.positions()[i], b.positions()[i]) << i;
  EXPECT_GT(a.early_ends(), 0u);
}

// The pair list decides only which pairs are tested, not the contacts found (the vertices are
// keyed by particle and vertex, whatever order a search draws them in): a list with a wider skin,
// and so other origins and other builds, gives the same collisions bit for bit. (A skin of at
// most 1 sigma keeps the windows: their excursion limit is half of max(skin, 1).) In general this
// holds to round-off only: a list build inside a window restarts the predictions from its time,
// so lists built mid-window at other times can move a contact time by an ulp; here they do not.
TEST(FastBridge, CollisionsDoNotDependOnTheList) {
  const ModelParams m = model(2, 400, 0.2, 0.9, 100.0);
  const StreamKey key{7, 0, 0};
  RunControl wide;
  wide.pair_list_skin = 1.0;
  BridgeEngine<2> a = initial_engine<2, BridgeEngine<2>>(m, RunControl{}, key);
  BridgeEngine<2> b = initial_engine<2, BridgeEngine<2>>(m, wide, key);
  Recorder<2> ra, rb;
  a.add_observer(&ra);
  b.add_observer(&rb);
  for (int w = 0; w < 300; ++w) a.advance_window(), b.advance_window();
  ASSERT_GT(ra.records.size(), 500u);
  ASSERT_NE(a.pair_list_builds(), b.pair_list_builds());  // (the lists differ)
  ASSERT_EQ(ra.records.size(), rb.records.size());
  for (std::size_t k = 0; k < ra.records.size(); ++k) {
    ASSERT_EQ(ra.records[k].time, rb.records[k].time) << k;
    ASSERT_EQ(ra.records[k].i, rb.records[k].i) << k;
    ASSERT_EQ(ra.records[k].j, rb.records[k].j) << k;
  }
  for (int i = 0; i < m.N; ++i) ASSERT_EQ(a.positions()[i], b.positions()[i]) << i;
}

// The bridge engine refuses what it cannot run.
TEST(FastBridge, NeedsSynchronousKicks) {
  ModelParams m = model(2, 400, 0.2, 0.9, 100.0);
  m.kick_scheme = KickScheme::Poisson;
  EXPECT_THROW((initial_engine<2, BridgeEngine<2>>(m, RunControl{}, StreamKey{})), std::invalid_argument);
}

namespace {
engine_comparison::Plan bridge_plan(double production) {
  engine_comparison::Plan plan;
  plan.production = production;
  plan.observables = {"recollisions", "moments", "collisional"};
  return plan;
}
}  // namespace

// CI: one point at high K, 3 combined SE, 8 replicas of each engine (so that the slow
// temperature's error bar comes from the scatter of the replica means).
TEST(FastBridge, SameStatisticsAsExplicit) {
  engine_comparison::expect_same_statistics(EngineKind::Explicit, EngineKind::Bridge, "bridge",
                                            model(2, 400, 0.2, 0.9, 1000.0), bridge_plan(10.0), 3.0);
}

// The grid alpha in {0, 0.5, 0.9}, phi in {0.05, 0.2}, K in {100, 1000}: 3 combined SE, each
// engine with 8 replicas of 25 collisions per particle in 5 batches (engine_comparison.hpp).
class BridgePhysics : public ::testing::TestWithParam<std::tuple<double, double, double>> {};
TEST_P(BridgePhysics, SameStatisticsAsExplicit) {
  const auto [alpha, phi, K] = GetParam();
  engine_comparison::expect_same_statistics(EngineKind::Explicit, EngineKind::Bridge, "bridge",
                                            model(2, 1000, phi, alpha, K), bridge_plan(25.0), 3.0);
}
INSTANTIATE_TEST_SUITE_P(Grid, BridgePhysics,
                         ::testing::Combine(::testing::Values(0.0, 0.5, 0.9), ::testing::Values(0.05, 0.2),
                                            ::testing::Values(100.0, 1000.0)));

// Spheres: alpha in {0, 0.5, 0.9} at phi = 0.2, K = 1000, N = 1000, the same two-stage comparison.
class BridgePhysics3D : public ::testing::TestWithParam<double> {};
TEST_P(BridgePhysics3D, SameStatisticsAsExplicit) {
  engine_comparison::expect_same_statistics(EngineKind::Explicit, EngineKind::Bridge, "bridge",
                                            model(3, 1000, 0.2, GetParam(), 1000.0), bridge_plan(25.0), 3.0);
}
INSTANTIATE_TEST_SUITE_P(Grid, BridgePhysics3D, ::testing::Values(0.0, 0.5, 0.9));
