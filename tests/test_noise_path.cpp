// The noise-path engine (noise_path_engine.hpp) against the explicit engine (engine.hpp): the
// same collisions from the same seed until round-off separates them, the same kick and sample
// records, exact snapshot continuation, and the same statistics (NoisePathPhysics.*, physics
// label; FastNoisePath.* in CI).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "kickgas/collapse_guards.hpp"
#include "kickgas/params.hpp"
#include "kickgas/setup.hpp"
#include "recorder.hpp"
#include "engine_comparison.hpp"

using namespace kickgas;

namespace {

using test_support::Recorder;

using engine_comparison::model;

// Runs engine e until it has `collisions` collisions (windows end exactly there).
template <class E>
void run_to(E& e, std::uint64_t collisions) {
  while (e.collisions() < collisions) e.advance_window(collisions);
}

// Both engines from the same initial state and seed; the leading collisions that agree.
template <int D>
int agreeing_collisions(const ModelParams& m, int collisions, const GuardParams& guard = {}) {
  RunControl control;
  const StreamKey key{7, 0, 0};
  auto guard_a = make_collapse_guard<D>(guard, m.alpha, m.N, key);
  auto guard_b = make_collapse_guard<D>(guard, m.alpha, m.N, key);
  Engine<D> ex = initial_engine<D>(m, control, key, guard_a.get());
  NoisePathEngine<D> np = initial_engine<D, NoisePathEngine<D>>(m, control, key, guard_b.get());
  Recorder<D> ra, rb;
  ex.add_observer(&ra);
  np.add_observer(&rb);
  run_to(ex, collisions);
  run_to(np, collisions);
  int k = 0;
  for (; k < collisions; ++k) {
    const auto& a = ra.records[k];
    const auto& b = rb.records[k];
    const bool same_pair = std::min(a.i, a.j) == std::min(b.i, b.j) && std::max(a.i, a.j) == std::max(b.i, b.j);
    if (!same_pair || std::abs(a.time - b.time) > 1e-9 * std::max(1.0, a.time)) break;
    // The records' velocities are the full ones (u + W): the same to round-off.
    const double vi = (a.i == b.i ? (a.vi_after - b.vi_after) : (a.vi_after - b.vj_after)).norm();
    if (vi > 1e-7) break;
  }
  std::printf("  d=%d alpha=%.2f phi=%.2f K=%g: %d of %d leading collisions agree (last at t = %.6f)\n", D, m.alpha,
              m.phi, m.kicks_per_collision, k, collisions, k > 0 ? ra.records[k - 1].time : 0.0);
  if (k < collisions) {
    double worst = 0.0;
    for (int q = 0; q < k; ++q) worst = std::max(worst, std::abs(ra.records[q].time - rb.records[q].time));
    std::printf("    largest time difference before: %.3g; then explicit (%d,%d) t=%.12f gn=%.3g, noise-path (%d,%d) t=%.12f gn=%.3g\n",
                worst, ra.records[k].i, ra.records[k].j, ra.records[k].time, ra.records[k].normal_relative_velocity(),
                rb.records[k].i, rb.records[k].j, rb.records[k].time, rb.records[k].normal_relative_velocity());
  }
  return k;
}

}  // namespace

// The same collisions (pairs, times to 1e-9, velocities to 1e-7) as the explicit engine, for
// as long as round-off lets chaotic trajectories agree: at least the first 300 here.
// Longer (physics label): the trajectories agree until round-off has grown to 1e-9 in the
// times, after about 2000 collisions at N = 400 (measured 1977 and 1302; the printout shows the
// largest time difference before the first disagreement).
TEST(NoisePathLong, AgreeUntilRoundOffSeparates) {
  EXPECT_GE(agreeing_collisions<2>(model(2, 400, 0.2, 0.5, 100.0), 20000), 1000);
  EXPECT_GE(agreeing_collisions<2>(model(2, 400, 0.2, 0.9, 1000.0), 20000), 1000);
}
TEST(FastNoisePath, SameCollisionsAsExplicit2D) {
  EXPECT_GE(agreeing_collisions<2>(model(2, 400, 0.2, 0.9, 1000.0), 400), 300);
  EXPECT_GE(agreeing_collisions<2>(model(2, 400, 0.05, 0.9, 100.0), 400), 300);
  EXPECT_GE(agreeing_collisions<2>(model(2, 400, 0.2, 0.9, 10.0), 400), 300);
}
TEST(FastNoisePath, SameCollisionsAsExplicit3D) {
  EXPECT_GE(agreeing_collisions<3>(model(3, 500, 0.2, 0.9, 1000.0), 400), 300);
  EXPECT_GE(agreeing_collisions<3>(model(3, 500, 0.1, 0.9, 100.0), 400), 300);
}
TEST(FastNoisePath, SameCollisionsAsExplicitAtAlphaZeroWithGuard) {
  GuardParams guard;
  guard.kind = GuardKind::Rotation;
  EXPECT_GE(agreeing_collisions<2>(model(2, 400, 0.2, 0.0, 1000.0), 400, guard), 300);
  EXPECT_GE(agreeing_collisions<3>(model(3, 500, 0.2, 0.0, 1000.0), 400, guard), 300);
}

// A snapshot taken between windows (here after a batch end that cut a window short) continues
// bit-identically in a fresh engine: the same collision records, kick records and samples.
template <int D>
void check_snapshot_continuation(const ModelParams& m) {
  RunControl control;
  const StreamKey key{3, 0, 0};
  NoisePathEngine<D> a = initial_engine<D, NoisePathEngine<D>>(m, control, key);
  run_to(a, 1237);  // (an odd count: the window ends at a collision, before its last kick)
  const auto snap = a.snapshot();
  Recorder<D> ra, rb;
  a.add_observer(&ra);
  run_to(a, 3001);
  run_to(a, 5000);
  NoisePathEngine<D> b = initial_engine<D, NoisePathEngine<D>>(m, control, key);  // (restore keeps the key)
  b.restore(snap);
  b.add_observer(&rb);
  run_to(b, 3001);
  run_to(b, 5000);
  ASSERT_EQ(ra.records.size(), rb.records.size());
  for (std::size_t k = 0; k < ra.records.size(); ++k) {
    ASSERT_EQ(ra.records[k].time, rb.records[k].time) << k;
    ASSERT_EQ(ra.records[k].i, rb.records[k].i) << k;
    ASSERT_EQ(ra.records[k].j, rb.records[k].j) << k;
    ASSERT_EQ(ra.records[k].vi_after, rb.records[k].vi_after) << k;
  }
  ASSERT_EQ(ra.kicks.size(), rb.kicks.size());
  for (std::size_t k = 0; k < ra.kicks.size(); ++k) {
    ASSERT_EQ(ra.kicks[k].time, rb.kicks[k].time) << k;
    ASSERT_EQ(ra.kicks[k].energy_change, rb.kicks[k].energy_change) << k;
  }
  EXPECT_EQ(ra.sample_times, rb.sample_times);
  EXPECT_EQ(ra.sample_energy, rb.sample_energy);
  for (int i = 0; i < m.N; ++i) {
    ASSERT_EQ(a.positions()[i], b.positions()[i]) << i;
    ASSERT_EQ(a.velocities()[i], b.velocities()[i]) << i;
  }
  EXPECT_EQ(a.kicks(), b.kicks());
  EXPECT_EQ(a.time(), b.time());
}
TEST(FastNoisePath, SnapshotContinuesBitIdentically) {
  check_snapshot_continuation<2>(model(2, 400, 0.2, 0.9, 1000.0));
  check_snapshot_continuation<2>(model(2, 400, 0.05, 0.5, 100.0));
  check_snapshot_continuation<3>(model(3, 500, 0.2, 0.9, 1000.0));
}

// The records an observer sees: kicks every dt in time order with the collisions, kick energy
// changes summing to the change of the kinetic energy plus the collisional loss, samples midway
// between kicks at the explicit engine's times, every contact at distance 1.
TEST(FastNoisePath, RecordsInTimeOrderAndEnergyBalance) {
  const ModelParams m = model(2, 400, 0.2, 0.5, 200.0);
  RunControl control;
  const StreamKey key{5, 0, 0};
  NoisePathEngine<2> np = initial_engine<2, NoisePathEngine<2>>(m, control, key);
  Engine<2> ex = initial_engine<2>(m, control, key);
  // Events in the order observers get them: collision times, kick times and sample times.
  struct Order : Recorder<2> {
    std::vector<double> times;
    void on_collision(const CollisionRecord<2>& c) override { Recorder<2>::on_collision(c), times.push_back(c.time); }
    void on_kick(const KickRecord<2>& k) override { Recorder<2>::on_kick(k), times.push_back(k.time); }
    void on_sample(const StateView<2>& s) override { Recorder<2>::on_sample(s), times.push_back(s.time); }
  } r, rx;
  np.add_observer(&r);
  ex.add_observer(&rx);
  auto kinetic = [](std::span<const Vec<2>> v) {
    double e = 0.0;
    for (const auto& x : v) e += 0.5 * x.squaredNorm();
    return e;
  };
  const double e0 = kinetic(np.velocities());
  run_to(np, 4000);
  run_to(ex, 4000);
  EXPECT_TRUE(std::is_sorted(r.times.begin(), r.times.end()));
  const double dt = derive_units(m).kick_interval;
  for (std::size_t k = 0; k < r.kicks.size(); ++k) {
    const double expected = static_cast<double>(k + 1) * dt;
    ASSERT_NEAR(r.kicks[k].time, expected, 1e-9 * expected) << k;
  }
  double injected = 0.0, lost = 0.0;
  for (const auto& k : r.kicks) injected += k.energy_change;
  for (const auto& c : r.records) {
    lost += c.energy_loss();
    ASSERT_NEAR(c.distance, 1.0, 1e-10);
    ASSERT_LT(c.normal_relative_velocity(), 0.0);
  }
  EXPECT_NEAR(kinetic(np.velocities()) - e0, injected - lost, 1e-9 * (injected + lost));
  // The samples fall where the explicit engine's do (the same times, to round-off).
  const std::size_t samples = std::min(r.sample_times.size(), rx.sample_times.size());
  ASSERT_GT(samples, 2u);
  for (std::size_t k = 0; k < samples; ++k) EXPECT_NEAR(r.sample_times[k], rx.sample_times[k], 1e-9) << k;
}

// The noise-path engine refuses what it cannot run.
TEST(FastNoisePath, NeedsSynchronousKicks) {
  ModelParams m = model(2, 400, 0.2, 0.9, 100.0);
  m.kick_scheme = KickScheme::Poisson;
  EXPECT_THROW((initial_engine<2, NoisePathEngine<2>>(m, RunControl{}, StreamKey{})), std::invalid_argument);
  EXPECT_THROW((initial_engine<2, NoisePathEngine<2>>(model(2, 400, 0.2, 1.0, 100.0), RunControl{}, StreamKey{})),
               std::invalid_argument);
}

// CI: one point at the noise-path engine's K, 3 combined SE, 8 replicas of each engine (so that
// the slow temperature's error bar comes from the scatter of the replica means).
TEST(FastNoisePath, SameStatisticsAsExplicit) {
  engine_comparison::Plan plan;
  plan.production = 10.0;
  engine_comparison::expect_same_statistics(EngineKind::Explicit, EngineKind::NoisePath, "noise-path",
                                            model(2, 400, 0.2, 0.9, 1000.0), plan, 3.0);
}

// The grid alpha in {0, 0.5, 0.9}, phi in {0.05, 0.2}, K in {100, 1000}: 3 combined SE, each
// engine with 8 replicas of 25 collisions per particle in 5 batches (engine_comparison.hpp).
class NoisePathPhysics : public ::testing::TestWithParam<std::tuple<double, double, double>> {};
TEST_P(NoisePathPhysics, SameStatisticsAsExplicit) {
  const auto [alpha, phi, K] = GetParam();
  engine_comparison::expect_same_statistics(EngineKind::Explicit, EngineKind::NoisePath, "noise-path",
                                            model(2, 1000, phi, alpha, K), engine_comparison::Plan{}, 3.0);
}
INSTANTIATE_TEST_SUITE_P(Grid, NoisePathPhysics,
                         ::testing::Combine(::testing::Values(0.0, 0.5, 0.9), ::testing::Values(0.05, 0.2),
                                            ::testing::Values(100.0, 1000.0)));
