// Unit tests of the engine: collision rule, conservation laws, overlaps, determinism, extremes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "kickgas/collapse_guards.hpp"
#include "kickgas/pair_list.hpp"
#include "kickgas/setup.hpp"
#include "recorder.hpp"
#include "kickgas/params.hpp"

using namespace kickgas;

namespace {

using test_support::Recorder;

EngineConfig undriven(double box, double alpha) {
  EngineConfig c;
  c.box_length = box;
  c.alpha = alpha;
  c.max_window = 2.0;  // short windows, so the two-disk tests can stop after one collision
  return c;
}

double kinetic_energy(std::span<const Vec<2>> v) {
  double k = 0.0;
  for (const auto& x : v) k += 0.5 * x.squaredNorm();
  return k;
}

Vec<2> momentum(std::span<const Vec<2>> v) {
  Vec<2> p = Vec<2>::Zero();
  for (const auto& x : v) p += x;
  return p;
}

// A driven (or, at alpha = 1, elastic) system at (alpha, phi) with the model's units.
ModelParams model(int N, double phi, double alpha, double K) {
  ModelParams m;
  m.N = N;
  m.phi = phi;
  m.alpha = alpha;
  m.kicks_per_collision = K;
  return m;
}
Engine<2> model_engine(int N, double phi, double alpha, double K, std::uint64_t seed,
                       const RunControl& control = RunControl{}) {
  return initial_engine<2>(model(N, phi, alpha, K), control, StreamKey{seed, 0, 0});
}
Engine<2> driven_engine(int N, double phi, double alpha, double K, std::uint64_t seed) {
  return model_engine(N, phi, alpha, K, seed);
}
Engine<2> elastic_engine(int N, double phi, std::uint64_t seed) { return model_engine(N, phi, 1.0, 0.0, seed); }

// No two centres closer than 1 - 1e-10 (between windows, all clocks synchronised; O(N^2)).
template <int D>
::testing::AssertionResult no_overlap(const Engine<D>& e) {
  const auto x = e.positions();
  const double L = e.box_length();
  for (int i = 0; i < e.size(); ++i)
    for (int j = i + 1; j < e.size(); ++j) {
      const double d = minimum_image<D>(x[i] - x[j], L, 1.0 / L).norm();
      if (!(d > 1.0 - 1e-10))
        return ::testing::AssertionFailure() << "pair " << i << "," << j << " at distance " << d;
    }
  return ::testing::AssertionSuccess();
}

void run_collisions(Engine<2>& e, std::uint64_t n) {
  while (e.collisions() < n) e.advance_window();
}

}  // namespace

TEST(TwoDisks, HeadOnMatchesAnalyticRule) {
  for (double alpha : {1.0, 0.7, 0.0}) {
    std::vector<Vec<2>> x{{5.0, 5.0}, {8.0, 5.0}}, v{{1.0, 0.0}, {-1.0, 0.0}};
    Engine<2> e(undriven(20.0, alpha), x, v, StreamKey{});
    Recorder<2> rec;
    e.add_observer(&rec);
    run_collisions(e, 1);
    ASSERT_EQ(rec.records.size(), 1u);
    const auto& c = rec.records[0];
    EXPECT_NEAR(c.time, 1.0, 1e-14);  // gap 2 closed at relative speed 2
    EXPECT_NEAR(c.vi_after[0], -alpha, 1e-14);
    EXPECT_NEAR(c.vj_after[0], alpha, 1e-14);
    EXPECT_NEAR(c.impulse, 1.0 + alpha, 1e-14);
    EXPECT_NEAR(c.distance, 1.0, 1e-12);
  }
}

TEST(TwoDisks, ObliqueMatchesAnalyticRule) {
  const double alpha = 0.6, b = 0.5;
  std::vector<Vec<2>> x{{2.0, 5.0}, {5.0, 5.0 + b}}, v{{1.0, 0.0}, {0.0, 0.0}};
  Engine<2> e(undriven(20.0, alpha), x, v, StreamKey{});
  Recorder<2> rec;
  e.add_observer(&rec);
  run_collisions(e, 1);
  ASSERT_EQ(rec.records.size(), 1u);
  const auto& c = rec.records[0];
  const double t = 3.0 - std::sqrt(1.0 - b * b);
  EXPECT_NEAR(c.time, t, 1e-13);
  const Vec<2> n(-std::sqrt(1.0 - b * b), -b);  // from particle 1 (j) to particle 0 (i)
  EXPECT_NEAR((c.normal - n).norm(), 0.0, 1e-12);
  const double gn = n[0];  // g = (1, 0)
  const Vec<2> vi = Vec<2>(1.0, 0.0) - 0.5 * (1 + alpha) * gn * n;
  const Vec<2> vj = 0.5 * (1 + alpha) * gn * n;
  EXPECT_NEAR((c.vi_after - vi).norm(), 0.0, 1e-13);
  EXPECT_NEAR((c.vj_after - vj).norm(), 0.0, 1e-13);
  // Normal relative velocity reversed and scaled by alpha, tangential part unchanged.
  const Vec<2> g0 = c.vi_before - c.vj_before, g1 = c.vi_after - c.vj_after;
  EXPECT_NEAR(g1.dot(n), -alpha * g0.dot(n), 1e-13);
  const Vec<2> tangent(-n[1], n[0]);
  EXPECT_NEAR(g1.dot(tangent), g0.dot(tangent), 1e-13);
}

TEST(Conservation, DrivenMomentumStaysZero) {
  Engine<2> e = driven_engine(400, 0.3, 0.5, 10.0, 11);
  run_collisions(e, 200000);
  EXPECT_LT(momentum(e.velocities()).norm(), 1e-12 * std::sqrt(400.0));
  EXPECT_GT(e.kicks(), 100u);
}

TEST(Conservation, CollisionsConserveMomentumAndLoseTheRightEnergy) {
  Engine<2> e = driven_engine(300, 0.2, 0.3, 20.0, 5);
  Recorder<2> rec;
  e.add_observer(&rec);
  run_collisions(e, 20000);
  for (const auto& c : rec.records) {
    const Vec<2> dp = (c.vi_after + c.vj_after) - (c.vi_before + c.vj_before);
    ASSERT_LT(dp.norm(), 1e-12 * (1.0 + c.vi_before.norm() + c.vj_before.norm()));
    const double gn = c.normal_relative_velocity();
    const double expected = (1.0 - 0.09) * gn * gn / 4.0;
    ASSERT_NEAR(c.energy_loss(), expected, 1e-12 * (1.0 + c.vi_before.squaredNorm() + c.vj_before.squaredNorm()));
  }
}

TEST(Conservation, ElasticEnergyOverAMillionCollisions) {
  Engine<2> e = elastic_engine(500, 0.3, 3);
  const double k0 = kinetic_energy(e.velocities());
  run_collisions(e, 1000000);
  EXPECT_NEAR(kinetic_energy(e.velocities()) / k0, 1.0, 1e-10);
  EXPECT_LT(momentum(e.velocities()).norm(), 1e-11);
}

TEST(Overlaps, NoneAtContactOrBetweenWindows) {
  for (double phi : {0.05, 0.5, 0.75}) {
    ModelParams m;
    m.N = 200;
    m.phi = phi;
    Engine<2> e = phi == 0.05 ? elastic_engine(200, phi, 1) : driven_engine(200, phi, 0.8, 5.0, 2);
    Recorder<2> rec;
    e.add_observer(&rec);
    for (int w = 0; w < 3000; ++w) {
      e.advance_window();
      ASSERT_TRUE(no_overlap(e)) << "phi " << phi << " window " << w;
    }
    ASSERT_GT(rec.records.size(), 1000u);
    for (const auto& c : rec.records) ASSERT_NEAR(c.distance, 1.0, 1e-10);
  }
}

// Dilute gas, windows of 8 mean free times: free flights cross the box, so a pair's nearest
// periodic image changes between a particle's last collision and a prediction made at a cell
// crossing. Predicting with the image of that older time would miss collisions (overlaps of
// 0.2 sigma), so the image is the one at the prediction time.
TEST(Overlaps, NoneWhenFreeFlightsCrossTheBox) {
  Engine<2> e = elastic_engine(200, 0.02, 1);
  Recorder<2> rec;
  e.add_observer(&rec);
  const double L = e.box_length();
  double flight = 0.0;  // the longest window, times the largest speed
  for (int w = 0; w < 100; ++w) {
    const double t0 = e.time();
    double vmax = 0.0;
    for (const auto& v : e.velocities()) vmax = std::max(vmax, v.norm());
    e.advance_window();
    flight = std::max(flight, (e.time() - t0) * vmax);
    ASSERT_TRUE(no_overlap(e)) << "window " << w;
  }
  EXPECT_GT(flight, L);  // the case this test is about
  ASSERT_GT(rec.records.size(), 5000u);
  for (const auto& c : rec.records) ASSERT_NEAR(c.distance, 1.0, 1e-10);
}

TEST(Determinism, SameSeedSameTrajectoryBitForBit) {
  Engine<2> a = driven_engine(300, 0.2, 0.7, 10.0, 42);
  Engine<2> b = driven_engine(300, 0.2, 0.7, 10.0, 42);
  Engine<2> c = driven_engine(300, 0.2, 0.7, 10.0, 43);
  run_collisions(a, 30000);
  run_collisions(b, 30000);
  run_collisions(c, 30000);
  ASSERT_EQ(a.collisions(), b.collisions());
  bool same_as_other_seed = true;
  for (int i = 0; i < a.size(); ++i) {
    for (int k = 0; k < 2; ++k) {
      ASSERT_EQ(a.positions()[i][k], b.positions()[i][k]);
      ASSERT_EQ(a.velocities()[i][k], b.velocities()[i][k]);
      same_as_other_seed = same_as_other_seed && a.velocities()[i][k] == c.velocities()[i][k];
    }
  }
  EXPECT_FALSE(same_as_other_seed);
}

// The velocity distribution jumps at each synchronous kick (at alpha = 0.5, K = 10, a2 is 6%
// lower just after a kick than just before), so samples must not fall on one side of the jump
// by round-off: with the interval a whole number of kick intervals they fall midway between
// kicks, and one that falls on a kick is delivered before it (sees the pre-kick velocities).
TEST(Samples, FallMidwayBetweenKicksOrJustBeforeOne) {
  const double K = 10.0;
  const double dt = derive_units(model(200, 0.2, 0.5, K)).kick_interval;
  for (const double interval_in_kicks : {10.0, 1.5}) {
    RunControl control;
    control.sample_interval = interval_in_kicks / K;  // mean free times
    Engine<2> e = model_engine(200, 0.2, 0.5, K, 9, control);
    Recorder<2> log;
    e.add_observer(&log);
    while (e.kicks() < 400) e.advance_window();
    int samples = 0, on_kicks = 0;
    double last_kick = 0.0;
    for (std::size_t a = 0; a < log.events.size(); ++a) {
      const auto& ev = log.events[a];
      if (!ev.sample) {
        EXPECT_NEAR(ev.time - last_kick, dt, 1e-9 * dt) << "kick " << a;
        last_kick = ev.time;
        continue;
      }
      ++samples;
      const double phase = (ev.time - last_kick) / dt;  // since the last kick delivered
      if (interval_in_kicks == 10.0) {
        EXPECT_NEAR(phase, 0.5, 1e-6) << "sample at t = " << ev.time;
      } else if (std::abs(phase - 1.0) < 1e-6) {  // on a kick: delivered just before it
        ++on_kicks;
        ASSERT_LT(a + 1, log.events.size());
        EXPECT_FALSE(log.events[a + 1].sample);
        EXPECT_NEAR(log.events[a + 1].time, ev.time, 1e-9 * dt);
      } else {
        EXPECT_NEAR(phase, 0.5, 1e-6) << "sample at t = " << ev.time;
      }
    }
    // 400 kick intervals: 40 samples at 10 dt; at 1.5 dt, 266, half of them on kicks.
    EXPECT_NEAR(samples, 400.0 / interval_in_kicks, 1.0);
    if (interval_in_kicks == 1.5) {
      EXPECT_NEAR(on_kicks, samples / 2.0, 1.0);
    }
  }
}

TEST(Extremes, TwoParticlesWithNoise) {
  for (double alpha : {0.0, 0.5}) {
    Engine<2> e = driven_engine(2, 0.1, alpha, 50.0, 9);
    run_collisions(e, 2000);
    EXPECT_EQ(e.collisions(), 2000u);
    EXPECT_LT(momentum(e.velocities()).norm(), 1e-12);
  }
}

TEST(Extremes, CompletelyInelasticPairHasNoZeroTimeLoop) {
  // N = 2 cannot collapse: every collision must leave g.n = 0 and time must advance.
  Engine<2> e = driven_engine(2, 0.2, 0.0, 100.0, 4);
  Recorder<2> rec;
  e.add_observer(&rec);
  run_collisions(e, 5000);
  double last = -1.0;
  for (const auto& c : rec.records) {
    ASSERT_NEAR((c.vi_after - c.vj_after).dot(c.normal), 0.0, 1e-12 * (1.0 + c.impulse));
    ASSERT_GT(c.time, last);
    last = c.time;
  }
}

// The collisional virial needs the momentum actually given along n. A rotation guard changes g
// after the restitution rule, and with it the normal component: the record's impulse must be
// n.(vi_after - vi_before), and at alpha = 0 it differs from the restitution impulse |g.n|/2 in
// almost every collision (checked, so the test fails if the record keeps the rule's impulse).
TEST(Extremes, GuardedImpulseIsTheMomentumAppliedAlongTheNormal) {
  GuardParams guard;
  guard.kind = GuardKind::RotationNoRecollision;
  const StreamKey key{4, 0, 0};
  auto policy = make_collapse_guard<2>(guard, 0.0, 200, key);
  Engine<2> e = initial_engine<2>(model(200, 0.1, 0.0, 50.0), RunControl{}, key, policy.get());
  Recorder<2> rec;
  e.add_observer(&rec);
  run_collisions(e, 20000);
  int differs = 0;
  for (const auto& c : rec.records) {
    const double applied = c.normal.dot(c.vi_after - c.vi_before);
    ASSERT_NEAR(c.impulse, applied, 1e-12 * (1.0 + std::abs(applied)));
    const double rule = -0.5 * (1.0 + c.restitution) * c.normal_relative_velocity();
    if (std::abs(applied - rule) > 1e-9 * (1.0 + rule)) ++differs;
  }
  EXPECT_GT(differs, static_cast<int>(rec.records.size()) / 2);
}

// The rotation guards act for alpha <= --guard-max-alpha (the paper's Sec. IV: "for alpha <= 0.5",
// "for alpha > 0.5 no such rotation was applied").
TEST(Extremes, RotationGuardActsUpToAndIncludingItsMaxAlpha) {
  GuardParams guard;
  guard.kind = GuardKind::Rotation;
  guard.max_alpha = 0.5;
  for (double alpha : {0.5, 0.5000001}) {
    RotationGuard<2> g(guard, alpha, StreamKey{1, 0, 0}, false);
    CollisionRecord<2> r{};
    r.normal = Vec<2>(1.0, 0.0);
    Vec<2> vi(0.3, 0.7), vj(-0.2, 0.1);
    const Vec<2> gi = vi - vj;
    g.after_collision(r, vi, vj);
    if (alpha <= 0.5) EXPECT_GT((vi - vj - gi).norm(), 0.0) << "not rotated at alpha = " << alpha;
    else EXPECT_EQ((vi - vj - gi).norm(), 0.0) << "rotated at alpha = " << alpha;
  }
}

TEST(Extremes, InelasticCollapseIsAClearError) {
  // alpha = 0 without a collapse guard: a many-body system collapses (here within ~1e5
  // collisions); the watchdog must turn that into an error naming the run and the particles.
  Engine<2> e = model_engine(200, 0.05, 0.0, 100.0, 4);
  try {
    run_collisions(e, 2000000);
    FAIL() << "no collapse detected";
  } catch (const InelasticCollapse& err) {
    const std::string msg = err.what();
    EXPECT_NE(msg.find("inelastic collapse (alpha=0 phi=0.05"), std::string::npos) << msg;
    EXPECT_NE(msg.find("among particles"), std::string::npos) << msg;
  }
}

// The pair list holds every pair of origins closer than 1 + skin (minimum image), once: against
// all pairs, in 2D and 3D, in boxes of 3 to 12 cells a side (every cell on a face, and most
// inside, where the neighbours are read in runs of consecutive cells), dense and sparse.
template <int D>
void expect_pairs_of_all(int n, double box, double skin, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> at(0.0, box);
  std::vector<Vec<D>> origins(static_cast<std::size_t>(n));
  for (auto& x : origins)
    for (int k = 0; k < D; ++k) x[k] = at(rng);
  PairList<D> list;
  list.set_skin(skin);
  list.build(origins, box);
  std::set<std::pair<int, int>> got, want;
  for (const auto& [i, j] : list.pairs()) {
    EXPECT_NE(i, j);
    EXPECT_TRUE(got.insert({std::min(i, j), std::max(i, j)}).second) << "pair listed twice: " << i << " " << j;
  }
  const double reach = 1.0 + skin;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      if (minimum_image<D>(origins[i] - origins[j], box, 1.0 / box).norm() < reach) want.insert({i, j});
  EXPECT_EQ(got, want) << "D " << D << " n " << n << " box " << box << " skin " << skin;
}

TEST(PairList, ListsEveryCloseOriginPairOnce) {
  for (double side : {3.0, 4.0, 5.0, 12.0})
    for (double per_cell : {0.5, 3.0}) {
      const double skin = 0.5, box = side * (1.0 + skin) + 0.01;
      expect_pairs_of_all<2>(static_cast<int>(per_cell * side * side), box, skin, 7);
      expect_pairs_of_all<3>(static_cast<int>(per_cell * side * side * side), box, skin, 8);
    }
}

// The AVX-512 scan of interior cells (pair_scan.hpp) lists the same pairs in the same order as
// the loop: random origins, dense (up to 9 per cell: runs longer than the kernel's eight lanes)
// and sparse, and a square lattice whose spacing is the reach itself, so that many distances
// equal it to the bit (the test is strict: such pairs are out).
TEST(PairList, VectorScanListsTheSamePairsInTheSameOrder) {
  if (!CellScan2D::available()) GTEST_SKIP() << "no AVX-512 here";
  const auto same_lists = [](const std::vector<Vec<2>>& origins, double box, double skin) -> std::size_t {
    PairList<2> loop, vector;
    loop.set_skin(skin);
    vector.set_skin(skin);
    loop.use_vector_scan(false);
    EXPECT_FALSE(loop.vector_scan());
    EXPECT_TRUE(vector.vector_scan());
    loop.build(origins, box);
    vector.build(origins, box);
    EXPECT_TRUE(loop.pairs() == vector.pairs()) << "n " << origins.size() << " box " << box << " skin " << skin;
    return loop.pairs().size();
  };
  std::size_t listed = 0;
  std::mt19937_64 rng(17);
  for (double side : {3.0, 5.0, 12.0})
    for (double per_cell : {0.3, 1.0, 3.0, 9.0}) {
      const double skin = 0.7, box = side * (1.0 + skin) + 0.01;
      std::uniform_real_distribution<double> at(0.0, box);
      std::vector<Vec<2>> origins(static_cast<std::size_t>(per_cell * side * side));
      for (auto& x : origins) x = Vec<2>(at(rng), at(rng));
      listed += same_lists(origins, box, skin);
    }
  const double skin = 0.5, spacing = 1.0 + skin;
  std::vector<Vec<2>> lattice;
  for (int a = 0; a < 20; ++a)
    for (int b = 0; b < 20; ++b) lattice.push_back(Vec<2>(a * spacing, b * spacing) * (1.0 - 1e-3 * (a == 3)));
  const std::size_t on_lattice = same_lists(lattice, 20 * spacing, skin);
  EXPECT_EQ(on_lattice, 20u + 19u);  // (only column 3, shrunk towards 0, has partners: column 2, and itself)
  EXPECT_GT(listed, 1000u);
}

// The Verlet pair list (frequent kicks) must find the collisions the plain cell sweep finds:
// the same pairs in the same order, at the same times up to round-off (a pair the list offers
// before the cells make it adjacent is predicted from another reference time).
TEST(PairList, FindsTheCollisionsOfTheCellSweep) {
  RunControl cells_only;
  cells_only.pair_list_skin = 0.0;
  Engine<2> with_list = model_engine(400, 0.2, 0.9, 100.0, 11);
  Engine<2> cells = model_engine(400, 0.2, 0.9, 100.0, 11, cells_only);
  ASSERT_TRUE(with_list.uses_pair_list());
  ASSERT_FALSE(cells.uses_pair_list());
  Recorder<2> a, b;
  with_list.add_observer(&a);
  cells.add_observer(&b);
  run_collisions(with_list, 800);
  run_collisions(cells, 800);
  EXPECT_GE(with_list.pair_list_builds(), 3u);  // rebuilt along the way, not only at the start
  for (std::size_t k = 0; k < 800; ++k) {
    ASSERT_EQ(a.records[k].i, b.records[k].i) << "collision " << k;
    ASSERT_EQ(a.records[k].j, b.records[k].j) << "collision " << k;
    ASSERT_NEAR(a.records[k].time, b.records[k].time, 1e-9) << "collision " << k;
  }
}

// A snapshot carries the pair list's origins, so a restored engine tests the same candidate
// pairs and continues bit for bit. (A list rebuilt at the restart would differ only where a
// listed pair outside adjacent cells is offered early, by round-off: rare, so this test
// mostly guards the rest of the snapshot on the pair-list path.)
TEST(PairList, RestoredEngineContinuesBitForBit) {
  Engine<2> a = model_engine(400, 0.2, 0.9, 100.0, 12);
  for (int w = 0; w < 333; ++w) a.advance_window();
  const auto snap = a.snapshot();
  ASSERT_FALSE(snap.pair_list_origins.empty());
  Engine<2> b = model_engine(400, 0.2, 0.9, 100.0, 12);  // fresh: the state must come from the snapshot
  b.restore(snap);
  for (int w = 0; w < 700; ++w) {
    a.advance_window();
    b.advance_window();
  }
  ASSERT_GT(a.collisions(), snap.collisions + 100);
  ASSERT_EQ(a.collisions(), b.collisions());
  for (int i = 0; i < a.size(); ++i)
    for (int k = 0; k < 2; ++k) {
      ASSERT_EQ(a.positions()[i][k], b.positions()[i][k]);
      ASSERT_EQ(a.velocities()[i][k], b.velocities()[i][k]);
    }
}

// At frequent kicks a window is prepared by the drift pass of the one before, which skips the
// outlier, cell-crossing and pair tests whose budgets the displacement bound has not reached
// (engine.hpp, moved_bound_). A restored engine always takes the full path (every test, the
// queue rebuilt from every particle), so an engine restored from its own snapshot after every
// window must follow the prepared one bit for bit: the skipped tests would have found nothing.
// K = 1000 (budgets last tens of windows) and K = 300 (a few), with list rebuilds along the way.
TEST(PairList, PreparedWindowsChangeNoTrajectory) {
  for (double K : {1000.0, 300.0}) {
    Engine<2> prepared = model_engine(1000, 0.2, 0.9, K, 21);
    Engine<2> full = model_engine(1000, 0.2, 0.9, K, 21);
    ASSERT_TRUE(prepared.uses_pair_list());
    Recorder<2> a, b;
    prepared.add_observer(&a);
    full.add_observer(&b);
    const int windows = K > 500.0 ? 6000 : 2500;
    for (int w = 0; w < windows; ++w) {
      prepared.advance_window();
      full.advance_window();
      full.restore(full.snapshot());
    }
    ASSERT_GT(a.records.size(), 1000u) << "K = " << K;
    EXPECT_GE(prepared.pair_list_builds(), 10u) << "K = " << K;
    ASSERT_EQ(a.records.size(), b.records.size()) << "K = " << K;
    for (std::size_t k = 0; k < a.records.size(); ++k) {
      ASSERT_EQ(a.records[k].i, b.records[k].i) << "K = " << K << ", collision " << k;
      ASSERT_EQ(a.records[k].j, b.records[k].j) << "K = " << K << ", collision " << k;
      ASSERT_EQ(a.records[k].time, b.records[k].time) << "K = " << K << ", collision " << k;
    }
    for (int i = 0; i < prepared.size(); ++i)
      for (int k = 0; k < 2; ++k) {
        ASSERT_EQ(prepared.positions()[i][k], full.positions()[i][k]);
        ASSERT_EQ(prepared.velocities()[i][k], full.velocities()[i][k]);
      }
  }
}

// Hard spheres (D = 3) through the same engine: elastic energy and momentum conserved, no
// overlap at any contact or at window ends (every 8th), with the 3D stencils (13 forward cells, far
// layers of 9) and, driven at K = 100, the pair list.
TEST(ThreeD, SpheresConserveAndNeverOverlap) {
  for (double K : {0.0, 100.0}) {
    ModelParams m;
    m.dim = 3;
    m.N = 500;
    m.phi = 0.3;
    m.alpha = K > 0.0 ? 0.8 : 1.0;
    m.kicks_per_collision = K;
    Engine<3> e = initial_engine<3>(m, RunControl{}, StreamKey{5, 0, 0});
    ASSERT_EQ(e.uses_pair_list(), K > 0.0);
    Recorder<3> rec;
    e.add_observer(&rec);
    double k0 = 0.0;
    for (const auto& v : e.velocities()) k0 += 0.5 * v.squaredNorm();
    for (int w = 0; e.collisions() < 20000; ++w) {
      e.advance_window();
      if (w % 8 != 0) continue;  // every 8th window: the O(N^2) check is the slow part
      ASSERT_TRUE(no_overlap(e)) << "K " << K << " window " << w;
    }
    for (const auto& c : rec.records) ASSERT_NEAR(c.distance, 1.0, 1e-10);
    Vec<3> p = Vec<3>::Zero();
    double k1 = 0.0;
    for (const auto& v : e.velocities()) {
      p += v;
      k1 += 0.5 * v.squaredNorm();
    }
    EXPECT_LT(p.norm(), 1e-12 * e.size());
    if (K == 0.0) {
      EXPECT_NEAR(k1 / k0, 1.0, 1e-10);
    }
  }
}

// The pair-list sweep must not miss a collision anywhere from dilute to dense: a missed one
// shows up as an overlap at a window end or at a later contact. (At phi = 0.05 the mean free
// time is longer, so K = 300 is needed for windows short enough to use the list.)
TEST(PairList, NoOverlapFromDiluteToDense) {
  for (double phi : {0.05, 0.5, 0.75}) {
    Engine<2> e = driven_engine(200, phi, 0.8, phi < 0.1 ? 300.0 : 100.0, 3);
    ASSERT_TRUE(e.uses_pair_list()) << "phi " << phi;
    Recorder<2> rec;
    e.add_observer(&rec);
    for (int w = 0; w < 3000; ++w) {
      e.advance_window();
      ASSERT_TRUE(no_overlap(e)) << "phi " << phi << " window " << w;
    }
    EXPECT_GE(e.pair_list_builds(), 2u) << "phi " << phi;
    ASSERT_GT(rec.records.size(), 500u) << "phi " << phi;
    for (const auto& c : rec.records) ASSERT_NEAR(c.distance, 1.0, 1e-10);
  }
}
