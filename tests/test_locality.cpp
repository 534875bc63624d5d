// Renumbering the particles in memory (engine.hpp, renumber) is a relabelling and nothing else:
// a run that renumbers often gives the collisions, positions and velocities of one that never
// does (bit for bit), every record and view names particles by label, and a checkpoint taken after
// renumberings continues bit for bit. The read-ahead of large systems (engine.hpp, read_ahead)
// is a hint only: the same run bit for bit without it, and the ladder's peek at its next days
// lists every entry the next pops return.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <vector>

#include "kickgas/calendar_queue.hpp"
#include "kickgas/collapse_guards.hpp"
#include "kickgas/setup.hpp"
#include "recorder.hpp"

using namespace kickgas;

namespace {

using test_support::Recorder;

enum class Drive { Elastic, Synchronous, Poisson };

struct Setup {
  Drive drive = Drive::Elastic;
  GuardKind guard = GuardKind::None;
  double K = 10.0;  // kicks per mean free time when driven (K = 100: the pair list)
};

// A replica's engine as run_replica builds it, renumbered every `sort_interval` collisions per
// particle from N = 0 on (0: never); read_ahead as EngineConfig's.
template <int D>
struct Replica {
  Replica(int n, const Setup& s, double sort_interval, bool read_ahead = true) {
    m.dim = D;
    m.N = n;
    m.phi = 0.2;
    m.alpha = s.drive == Drive::Elastic ? 1.0 : (s.guard == GuardKind::None ? 0.8 : 0.3);
    m.kicks_per_collision = s.drive == Drive::Elastic ? 0.0 : s.K;
    m.kick_scheme = s.drive == Drive::Poisson ? KickScheme::Poisson : KickScheme::Synchronous;
    RunControl control;
    control.guard.kind = s.guard;
    control.guard.tc_time = 0.01;
    const StreamKey key{3, 0, 0};
    guard = make_collapse_guard<D>(control.guard, m.alpha, n, key);
    EngineConfig cfg = engine_config(m, control, key);
    cfg.sort_interval = sort_interval;
    cfg.sort_min_particles = 0;
    cfg.large_system_min_particles = 16384;  // (the ladder and the read-ahead at N = 20000)
    cfg.read_ahead = read_ahead;
    cfg.max_window = std::min(cfg.max_window, 0.2);  // many windows, so many renumberings
    RandomStream velocity_stream(key, StreamPurpose::InitialVelocities);
    const DerivedUnits units = derive_units(m);
    engine = std::make_unique<Engine<D>>(cfg, lattice_positions<D>(n, units.box_length, m.lattice),
                                         maxwellian_velocities<D>(n, 1.0, velocity_stream), key, guard.get());
    engine->add_observer(&recorder);
  }
  ModelParams m;
  std::unique_ptr<CollapseGuard<D>> guard;
  std::unique_ptr<Engine<D>> engine;
  Recorder<D> recorder;
};

bool is_identity(std::span<const int> labels) {
  for (std::size_t s = 0; s < labels.size(); ++s)
    if (labels[s] != static_cast<int>(s)) return false;
  return true;
}

// The same collisions (pairs and times) and the same positions and velocities by label, bit for bit.
template <int D>
void expect_same_collisions_and_state(const Replica<D>& x, const Replica<D>& y, int n, const char* what) {
  const auto& a = x.recorder.records;
  const auto& b = y.recorder.records;
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t c = 0; c < a.size(); ++c) {
    ASSERT_EQ(a[c].i, b[c].i) << what << " collision " << c;
    ASSERT_EQ(a[c].j, b[c].j) << what << " collision " << c;
    ASSERT_EQ(a[c].time, b[c].time) << what << " collision " << c;
  }
  const auto xa = x.engine->positions(), xb = y.engine->positions();
  const auto va = x.engine->velocities(), vb = y.engine->velocities();
  for (int p = 0; p < n; ++p) {
    ASSERT_EQ(xa[p], xb[p]) << what << " particle " << p;
    ASSERT_EQ(va[p], vb[p]) << what << " particle " << p;
  }
}

template <int D>
void expect_same_run(const Setup& setup, const char* what) {
  const int n = D == 2 ? 2000 : 3000;
  Replica<D> plain(n, setup, 0.0), sorted(n, setup, 0.25);
  while (plain.engine->collisions() < 8000) {
    plain.engine->advance_window();
    sorted.engine->advance_window();
  }
  ASSERT_EQ(plain.engine->renumberings(), 0u) << what;
  ASSERT_GE(sorted.engine->renumberings(), 5u) << what;
  ASSERT_FALSE(is_identity(sorted.engine->slot_labels())) << what;
  ASSERT_EQ(sorted.engine->uses_pair_list(), setup.K >= 100.0 && setup.drive == Drive::Synchronous) << what;
  // Positions and velocities by label. The engine makes every choice by label, so they are
  // equal bit for bit (more than the round-off the relabelling would be allowed); only the
  // kicks' energy sums are added in slot order.
  expect_same_collisions_and_state(plain, sorted, n, what);
  if (setup.drive != Drive::Elastic) {
    EXPECT_NEAR(plain.recorder.kick_energy, sorted.recorder.kick_energy, 1e-9 * n) << what;
  }
}

TEST(Locality, SortedRunIsTheUnsortedRunRelabelled2D) {
  expect_same_run<2>({Drive::Elastic, GuardKind::None}, "2D elastic");
  expect_same_run<2>({Drive::Synchronous, GuardKind::None}, "2D K = 10");
  expect_same_run<2>({Drive::Poisson, GuardKind::None}, "2D Poisson");
  expect_same_run<2>({Drive::Synchronous, GuardKind::Rotation}, "2D rotation guard");
  expect_same_run<2>({Drive::Synchronous, GuardKind::TC}, "2D tc guard");
  expect_same_run<2>({Drive::Synchronous, GuardKind::None, 100.0}, "2D K = 100 (pair list)");
}

TEST(Locality, SortedRunIsTheUnsortedRunRelabelled3D) {
  expect_same_run<3>({Drive::Elastic, GuardKind::None}, "3D elastic");
  expect_same_run<3>({Drive::Synchronous, GuardKind::None}, "3D K = 10");
  expect_same_run<3>({Drive::Synchronous, GuardKind::TC}, "3D tc guard");
}

// Records and views name particles by label: in an elastic run without kicks, each particle's
// velocity now is the one its last collision record gave it.
TEST(Locality, RecordsAndViewsUseLabels) {
  Replica<2> r(2000, {}, 0.25);
  while (r.engine->collisions() < 6000) r.engine->advance_window();
  ASSERT_GE(r.engine->renumberings(), 10u);
  std::vector<Vec<2>> last(2000, Vec<2>::Constant(std::nan("")));
  for (const auto& c : r.recorder.records) {
    last[static_cast<std::size_t>(c.i)] = c.vi_after;
    last[static_cast<std::size_t>(c.j)] = c.vj_after;
  }
  const auto v = r.engine->velocities();
  int checked = 0;
  for (int p = 0; p < 2000; ++p) {
    if (std::isnan(last[p][0])) continue;
    ASSERT_EQ(v[p], last[p]) << "particle " << p;
    ++checked;
  }
  EXPECT_GT(checked, 1500);
}

// A snapshot taken after renumberings restores the memory order too: the continuation is bit
// for bit that of the run that was not interrupted, kick energies included.
template <int D>
void expect_exact_restore(const Setup& setup, const char* what) {
  const int n = 2000;
  Replica<D> a(n, setup, 0.25), b(n, setup, 0.25);
  while (a.engine->collisions() < 3000) a.engine->advance_window();
  const auto snap = a.engine->snapshot();
  ASSERT_FALSE(snap.slot_labels.empty()) << what;
  ByteWriter guard_state;
  if (a.guard) a.guard->save_state(guard_state);
  b.engine->restore(snap);
  if (b.guard) {
    ByteReader r(guard_state.bytes.data(), guard_state.bytes.size());
    b.guard->load_state(r);
  }
  a.recorder.kick_energy = b.recorder.kick_energy = 0.0;
  while (a.engine->collisions() < 9000) {
    a.engine->advance_window();
    b.engine->advance_window();
  }
  ASSERT_EQ(a.engine->collisions(), b.engine->collisions()) << what;
  EXPECT_EQ(a.recorder.kick_energy, b.recorder.kick_energy) << what;
  const auto xa = a.engine->positions(), xb = b.engine->positions();
  const auto va = a.engine->velocities(), vb = b.engine->velocities();
  for (int p = 0; p < n; ++p) {
    ASSERT_EQ(xa[p], xb[p]) << what << " particle " << p;
    ASSERT_EQ(va[p], vb[p]) << what << " particle " << p;
  }
  const auto la = a.engine->slot_labels(), lb = b.engine->slot_labels();
  EXPECT_TRUE(std::equal(la.begin(), la.end(), lb.begin())) << what;
}

TEST(Locality, RestoreAfterRenumberingContinuesBitForBit) {
  expect_exact_restore<2>({Drive::Synchronous, GuardKind::None}, "2D K = 10");
  expect_exact_restore<2>({Drive::Poisson, GuardKind::None}, "2D Poisson");
  expect_exact_restore<2>({Drive::Synchronous, GuardKind::None, 100.0}, "2D K = 100 (pair list)");
  expect_exact_restore<3>({Drive::Synchronous, GuardKind::TC}, "3D tc guard");
}

// Large views (the label-ordered copies of positions and velocities, engine.hpp's
// release_views) are held only while in use: a sample inside a window builds and frees them,
// state() builds them between windows and the next window frees them, and what the observers
// and state() see is still the current state.
TEST(Locality, LargeViewsAreHeldOnlyWhileUsed) {
  const int n = 300000;  // (views of 4.8 MB each: above the size kept between uses)
  ModelParams m;
  m.dim = 2;
  m.N = n;
  m.phi = 0.2;
  m.alpha = 1.0;
  m.kicks_per_collision = 0.0;
  const StreamKey key{3, 0, 0};
  EngineConfig cfg = engine_config(m, RunControl{}, key);
  ASSERT_GT(cfg.sample_interval, 0.0);
  cfg.max_window = 0.3 * cfg.sample_interval;  // a sample inside the fourth window
  RandomStream velocity_stream(key, StreamPurpose::InitialVelocities);
  Engine<2> e(cfg, lattice_positions<2>(n, derive_units(m).box_length, m.lattice),
              maxwellian_velocities<2>(n, 1.0, velocity_stream), key);
  Recorder<2> recorder;
  e.add_observer(&recorder);
  double e0 = 0.0;
  for (const auto& v : e.velocities()) e0 += 0.5 * v.squaredNorm();
  while (recorder.sample_times.empty()) e.advance_window();
  ASSERT_GE(e.renumberings(), 1u);
  ASSERT_FALSE(is_identity(e.slot_labels()));
  // Elastic: the sample saw every velocity (energy conserved to round-off).
  EXPECT_NEAR(recorder.sample_energy[0] / e0, 1.0, 1e-10);
  const std::size_t without = e.memory_bytes();
  const StateView<2> s = e.state();
  EXPECT_EQ(e.memory_bytes() - without, 2 * static_cast<std::size_t>(n) * sizeof(Vec<2>));
  double e1 = 0.0;
  for (const auto& v : s.velocities) e1 += 0.5 * v.squaredNorm();
  EXPECT_NEAR(e1 / e0, 1.0, 1e-10);
  for (const auto& x : s.positions)
    for (int k = 0; k < 2; ++k) ASSERT_TRUE(x[k] >= 0.0 && x[k] < e.box_length());
}

// LadderQueue::for_each_on_day, what the engine's read-ahead reads: the live nodes it lists for
// a fine day are a superset of the entries popped from that day (exactly those, less the ones
// updated since, plus the ones inserted into the day since), and the pops come day by day.
// Checked for the days up to 6 ahead, peeked when they come within reach (days of a coarse day
// not yet spread list nothing and are not checked), with updates in
// between: every pop removes its particle or moves it later (as an event does), and every
// fourth also moves another particle (a collision's partner), making its old node stale.
TEST(Locality, LadderPeekListsTheNextPops) {
  const int n = 20000;
  std::mt19937_64 rng(7);
  std::exponential_distribution<double> wait(1.0);
  std::vector<double> key(n);
  for (auto& k : key) k = wait(rng);
  const double limit = 5.0;
  LadderQueue q;
  q.reset(n);
  q.rebuild(n, [&](int i) { return key[static_cast<std::size_t>(i)]; }, limit);
  constexpr int kAhead = 6;
  std::map<std::int64_t, std::set<int>> listed;   // fine day -> live particles when peeked
  std::map<std::int64_t, std::set<int>> changed;  // fine day -> particles updated after the peek
  std::int64_t peeked = std::numeric_limits<std::int64_t>::min(), last_day = -1;
  std::uint64_t pops = 0, checked = 0, stale_seen = 0, outside = 0;
  std::uniform_int_distribution<int> anyone(0, n - 1);
  const auto update = [&](int i, double k) {
    for (auto& [day, set] : listed) changed[day].insert(i);  // (its node there, if any, is stale)
    key[static_cast<std::size_t>(i)] = k;
    q.update(i, k, limit);
  };
  while (!q.empty()) {
    const int i = q.top();
    const double t = q.top_key();
    const std::int64_t today = q.today();
    ASSERT_GE(today, last_day) << "pop " << pops;
    listed.erase(listed.begin(), listed.lower_bound(today));
    changed.erase(changed.begin(), changed.lower_bound(today));
    last_day = today;
    if (peeked < today) peeked = today - 1;
    for (; peeked < today + kAhead; ++peeked) {
      std::set<int> set;
      const bool in_fine_level = q.for_each_on_day(peeked + 1, [&](int p, double k, bool live) {
        if (live) {
          EXPECT_EQ(k, key[static_cast<std::size_t>(p)]);
          set.insert(p);
        } else {
          ++stale_seen;
        }
      });
      if (in_fine_level) listed[peeked + 1] = std::move(set);
      else ++outside;
    }
    ASSERT_EQ(t, key[static_cast<std::size_t>(i)]);
    const auto day = listed.find(today);
    if (day != listed.end() && !changed[today].count(i)) {
      ASSERT_TRUE(day->second.count(i)) << "pop " << pops << ": particle " << i << " not listed for its day";
      ++checked;
    }
    update(i, t + 0.05 + wait(rng));
    if (pops % 4 == 0) {
      const int j = anyone(rng);
      update(j, std::max(t, key[static_cast<std::size_t>(j)]) + 0.1 * wait(rng));
    }
    ++pops;
  }
  EXPECT_GT(pops, 50000u);  // (until the keys pass the limit)
  EXPECT_GT(checked, pops / 2);  // (most pops come from days peeked before any update reached them)
  EXPECT_GT(stale_seen, 0u);
  EXPECT_GT(outside, 0u);  // (the pops went through several coarse days)
}

// The read-ahead changes no trajectory: large systems (the ladder queue) with and without it.
template <int D>
void expect_same_without_read_ahead(const Setup& setup, const char* what) {
  const int n = 20000;
  Replica<D> with(n, setup, 0.25, true), without(n, setup, 0.25, false);
  ASSERT_TRUE(with.engine->reads_ahead()) << what;
  ASSERT_FALSE(without.engine->reads_ahead()) << what;
  while (with.engine->collisions() < 60000) {
    with.engine->advance_window();
    without.engine->advance_window();
  }
  ASSERT_GE(with.engine->renumberings(), 1u) << what;
  expect_same_collisions_and_state(with, without, n, what);
}

TEST(Locality, ReadAheadChangesNoTrajectory) {
  expect_same_without_read_ahead<2>({Drive::Elastic, GuardKind::None}, "2D elastic");
  expect_same_without_read_ahead<2>({Drive::Poisson, GuardKind::None}, "2D Poisson");
  expect_same_without_read_ahead<3>({Drive::Synchronous, GuardKind::None}, "3D K = 10");
}

}  // namespace
