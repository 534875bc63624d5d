// Unit tests of the optional observers (docs/observables.md): each formula on hand-made records,
// histogram counts, merging two halves equals the whole, clone_empty, checkpoint state, the
// registry, Report.arrays, and the finite-N references against kinetic theory.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "kickgas/heavy_tails.hpp"
#include "kickgas/observables/collisional.hpp"
#include "kickgas/observables/microcanonical.hpp"
#include "kickgas/observables/moments.hpp"
#include "kickgas/observables/rates.hpp"
#include "kickgas/observables/recollisions.hpp"
#include "kickgas/observables/registry.hpp"
#include "kickgas/observables/snapshot.hpp"
#include "kickgas/observables/structure.hpp"
#include "kickgas/observables/trajectory.hpp"
#include "kickgas/observables/velocity.hpp"
#include "kickgas/results.hpp"
#include "kickgas/run.hpp"
#include "kickgas/serialize.hpp"
#include "kickgas/results.hpp"
#include "kickgas/theory.hpp"
#include "kickgas/verdicts.hpp"

using namespace kickgas;

namespace {

using V2 = Vec<2>;

ObserverContext context(int N, double phi, double alpha) {
  ModelParams m;
  m.N = N;
  m.phi = phi;
  m.alpha = alpha;
  return {m, derive_units(m), {}};
}

// A toy system that produces a self-consistent stream of records: random pairs collide with the
// restitution rule along a random approaching normal, synchronous kicks with the mean removed.
// Positions are random in the box (they only matter to the static samples).
struct Toy {
  int N;
  double L;
  std::vector<V2> pos, vel;
  double t = 0.0;
  std::uint64_t index = 0;
  std::mt19937_64 rng;

  Toy(int n, double box, std::uint64_t seed) : N(n), L(box), pos(n), vel(n), rng(seed) {
    std::normal_distribution<double> normal;
    std::uniform_real_distribution<double> u(0.0, box);
    for (int i = 0; i < n; ++i) {
      pos[i] = V2(u(rng), u(rng));
      vel[i] = V2(normal(rng), normal(rng));
    }
  }
  StateView<2> state() const { return {t, L, pos, vel}; }
  CollisionRecord<2> collide(int i, int j, double alpha) {
    std::uniform_real_distribution<double> angle(0.0, 2.0 * std::numbers::pi);
    const double a = angle(rng);
    V2 n(std::cos(a), std::sin(a));
    if ((vel[i] - vel[j]).dot(n) > 0.0) n = -n;
    CollisionRecord<2> r;
    r.index = index++;
    r.time = t;
    r.i = i;
    r.j = j;
    r.distance = 1.0;
    r.normal = n;
    r.vi_before = vel[i];
    r.vj_before = vel[j];
    r.restitution = alpha;
    r.impulse = apply_restitution<2>(vel[i], vel[j], n, alpha);
    r.vi_after = vel[i];
    r.vj_after = vel[j];
    return r;
  }
  KickRecord<2> kick(double amplitude) {
    std::normal_distribution<double> normal(0.0, amplitude);
    std::vector<V2> dv(N);
    V2 mean = V2::Zero();
    for (auto& d : dv) {
      d = V2(normal(rng), normal(rng));
      mean += d;
    }
    mean /= N;
    KickRecord<2> k{t, 0.0, V2::Zero()};
    for (int i = 0; i < N; ++i) {
      const V2 d = dv[i] - mean;
      k.energy_change += vel[i].dot(d) + 0.5 * d.squaredNorm();
      k.momentum_change += d;
      vel[i] += d;
    }
    return k;
  }
};

// Feeds one batch of `collisions` collisions among particles [lo, hi) to the observers, with a
// kick every 7 events and a static sample every 11.
void feed_batch(Toy& toy, const std::vector<Observer<2>*>& observers, int collisions, double alpha, int lo,
                int hi) {
  const StateView<2> s0 = toy.state();
  const double t0 = toy.t;
  for (auto* o : observers) o->begin_batch(s0);
  std::uniform_int_distribution<int> pick(lo, hi - 1);
  std::uint64_t kicks = 0;
  for (int c = 0; c < collisions; ++c) {
    toy.t += 0.01;
    int i = pick(toy.rng), j = pick(toy.rng);
    while (j == i) j = pick(toy.rng);
    const auto rec = toy.collide(i, j, alpha);
    for (auto* o : observers) o->on_collision(rec);
    if (c % 7 == 3) {
      const auto k = toy.kick(0.05);
      ++kicks;
      for (auto* o : observers) o->on_kick(k);
    }
    if (c % 11 == 5)
      for (auto* o : observers) o->on_sample(toy.state());
  }
  toy.t += 0.01;
  const BatchInfo info{toy.t - t0, static_cast<std::uint64_t>(collisions), kicks};
  for (auto* o : observers) o->end_batch(toy.state(), info);
}

std::vector<std::unique_ptr<Observer<2>>> all_optional(const ObserverContext& ctx) {
  return make_observers<2>(optional_observable_names(), ctx);
}

Report report_of(const Observer<2>& o) {
  Report r;
  o.report(r);
  return r;
}

void expect_same(const Report& a, const Report& b, const std::string& who) {
  EXPECT_EQ(a.series, b.series) << who;
  EXPECT_EQ(a.histograms, b.histograms) << who;
  EXPECT_EQ(a.arrays.size(), b.arrays.size()) << who;
  for (const auto& [k, v] : a.arrays) {
    auto it = b.arrays.find(k);
    ASSERT_TRUE(it != b.arrays.end()) << who << " " << k;
    ASSERT_EQ(v.size(), it->second.size()) << who << " " << k;
    for (std::size_t x = 0; x < v.size(); ++x)  // NaN (empty bins) equals NaN here
      EXPECT_TRUE(v[x] == it->second[x] || (std::isnan(v[x]) && std::isnan(it->second[x]))) << who << " " << k;
  }
  EXPECT_EQ(a.notes, b.notes) << who;
}

std::vector<Observer<2>*> raw(const std::vector<std::unique_ptr<Observer<2>>>& v) {
  std::vector<Observer<2>*> out;
  for (const auto& o : v) out.push_back(o.get());
  return out;
}

// A record with given velocities and normal (alpha applied).
CollisionRecord<2> record(int i, int j, V2 vi, V2 vj, V2 n, double alpha, double time) {
  CollisionRecord<2> r;
  r.index = 0;
  r.time = time;
  r.i = i;
  r.j = j;
  r.distance = 1.0;
  r.normal = n;
  r.vi_before = vi;
  r.vj_before = vj;
  r.restitution = alpha;
  r.impulse = apply_restitution<2>(vi, vj, n, alpha);
  r.vi_after = vi;
  r.vj_after = vj;
  return r;
}

const std::vector<double>& series(const Report& r, const std::string& name) {
  static const std::vector<double> empty;
  auto it = r.series.find(name);
  EXPECT_TRUE(it != r.series.end()) << "missing series " << name;
  return it == r.series.end() ? empty : it->second;
}
double only(const Report& r, const std::string& name) {
  const auto& s = series(r, name);
  EXPECT_EQ(s.size(), 1u) << name;
  return s.empty() ? std::nan("") : s[0];
}

}  // namespace

// ---- Merging, cloning, checkpoint state --------------------------------------------------------

// Merging two halves equals the whole: one instance of every observer sees two batches, two
// instances see one batch each and are merged. The batches use disjoint particles, so that state
// carried from batch to batch (the recollision history) plays no part.
TEST(ObserverMerge, TwoHalvesEqualTheWhole) {
  const auto ctx = context(40, 0.1, 0.7);
  Toy toy_whole(40, 30.0, 11), toy_halves(40, 30.0, 11);
  auto whole = all_optional(ctx), first = all_optional(ctx), second = all_optional(ctx);
  feed_batch(toy_whole, raw(whole), 400, 0.7, 0, 20);
  feed_batch(toy_whole, raw(whole), 300, 0.7, 20, 40);
  feed_batch(toy_halves, raw(first), 400, 0.7, 0, 20);
  feed_batch(toy_halves, raw(second), 300, 0.7, 20, 40);
  ASSERT_EQ(whole.size(), 1 + optional_observable_names().size());
  for (std::size_t k = 0; k < whole.size(); ++k) {
    first[k]->merge(*second[k]);
    expect_same(report_of(*first[k]), report_of(*whole[k]), whole[k]->name());
  }
}

TEST(ObserverMerge, RefusesAnotherKind) {
  const auto ctx = context(10, 0.1, 0.7);
  auto obs = all_optional(ctx);
  for (std::size_t a = 1; a < obs.size(); ++a) {
    const std::size_t b = a + 1 < obs.size() ? a + 1 : 1;
    EXPECT_THROW(obs[a]->merge(*obs[b]), std::logic_error) << obs[a]->name();
  }
}

TEST(ObserverMerge, CloneEmptyIsEmptyAndOfTheSameKind) {
  const auto ctx = context(20, 0.1, 0.7);
  Toy toy(20, 30.0, 3);
  auto obs = all_optional(ctx);
  feed_batch(toy, raw(obs), 100, 0.7, 0, 20);
  for (const auto& o : obs) {
    const auto c = o->clone_empty();
    EXPECT_EQ(c->name(), o->name());
    const Report r = report_of(*c);
    EXPECT_TRUE(r.series.empty()) << o->name();
    EXPECT_TRUE(r.arrays.empty()) << o->name();
    for (const auto& [k, h] : r.histograms) EXPECT_EQ(h.total(), 0u) << o->name() << " " << k;
  }
}

// A checkpoint at a batch boundary, loaded into a fresh instance, continues exactly like the
// uninterrupted observer (cross-batch state: histograms, recollision history, the snapshot).
TEST(ObserverMerge, SavedStateContinuesExactly) {
  const auto ctx = context(30, 0.1, 0.6);
  Toy toy_a(30, 30.0, 5), toy_b(30, 30.0, 5);
  auto straight = all_optional(ctx), before = all_optional(ctx), after = all_optional(ctx);
  feed_batch(toy_a, raw(straight), 300, 0.6, 0, 30);
  feed_batch(toy_a, raw(straight), 300, 0.6, 0, 30);
  feed_batch(toy_b, raw(before), 300, 0.6, 0, 30);
  ByteWriter w;
  for (const auto& o : before) o->save_state(w);
  ByteReader rd(w.bytes.data(), w.bytes.size());
  for (auto& o : after) o->load_state(rd);
  EXPECT_TRUE(rd.done());
  feed_batch(toy_b, raw(after), 300, 0.6, 0, 30);
  for (std::size_t k = 0; k < straight.size(); ++k)
    expect_same(report_of(*after[k]), report_of(*straight[k]), straight[k]->name());
}

// ---- Registry and Report -----------------------------------------------------------------------

TEST(Registry, ThermoAlwaysFirstOthersOnlyWhenAsked) {
  const auto ctx = context(20, 0.1, 0.7);
  const auto none = make_observers<2>({}, ctx);
  ASSERT_EQ(none.size(), 1u);
  EXPECT_EQ(none[0]->name(), "thermo");
  const auto some = make_observers<2>({"moments", "thermo", "moments", "recollisions"}, ctx);
  ASSERT_EQ(some.size(), 3u);
  EXPECT_EQ(some[0]->name(), "thermo");
  EXPECT_EQ(some[1]->name(), "moments");
  EXPECT_EQ(some[2]->name(), "recollisions");
  EXPECT_THROW(make_observers<2>({"nonsense"}, ctx), std::invalid_argument);
  const auto every = make_observers<3>(optional_observable_names(), context(20, 0.1, 0.7));
  ASSERT_EQ(every.size(), 1 + optional_observable_names().size());
  for (std::size_t k = 1; k < every.size(); ++k) EXPECT_EQ(every[k]->name(), optional_observable_names()[k - 1]);
}

TEST(ReportArrays, MergeAppendsAndSerialisationRoundTrips) {
  Report a, b;
  a.arrays["x"] = {1.0, 2.0};
  b.arrays["x"] = {3.0};
  b.arrays["y"] = {4.0};
  a.merge(b);
  EXPECT_EQ(a.arrays["x"], (std::vector<double>{1.0, 2.0, 3.0}));
  EXPECT_EQ(a.arrays["y"], (std::vector<double>{4.0}));
  a.series["s"] = {0.5};
  a.notes["s"] = "note";
  a.histograms["h"] = Histogram(0.0, 1.0, 4);
  a.histograms["h"].add(0.3);
  ByteWriter w;
  write_report(w, a);
  ByteReader rd(w.bytes.data(), w.bytes.size());
  const Report c = read_report(rd);
  EXPECT_TRUE(rd.done());
  EXPECT_EQ(c.arrays, a.arrays);
  EXPECT_EQ(c.series, a.series);
  EXPECT_EQ(c.notes, a.notes);
  EXPECT_EQ(c.histograms, a.histograms);
}

// ---- Formulas on hand-made records ---------------------------------------------------------------

// State: velocities (1,0), (-1,0), (0,0): P = 0, K = 1, T = 2K/(d(N-1)) = 1/2, v0 = 1, so c = v.
TEST(Collisional, HeadOnAndObliqueCollisionsByHand) {
  const auto ctx = context(3, 0.1, 1.0);
  CollisionalObserver<2> obs(ctx);
  std::vector<V2> pos{V2(0, 0), V2(5, 0), V2(10, 0)}, vel{V2(1, 0), V2(-1, 0), V2(0, 0)};
  obs.begin_batch({0.0, 20.0, pos, vel});
  // Head on: g = (2, 0), n = (-1, 0) (from j to i), elastic.
  obs.on_collision(record(0, 1, V2(1, 0), V2(-1, 0), V2(-1, 0), 1.0, 0.5));
  obs.end_batch({1.0, 20.0, pos, vel}, {1.0, 1, 0});
  Report r = report_of(obs);
  EXPECT_DOUBLE_EQ(only(r, "g2_coll"), 4.0);
  EXPECT_DOUBLE_EQ(only(r, "G2_coll"), 0.0);
  EXPECT_DOUBLE_EQ(only(r, "gstar2_coll"), 4.0);
  EXPECT_DOUBLE_EQ(only(r, "gn2_coll"), 4.0);
  EXPECT_DOUBLE_EQ(only(r, "c1sq_coll"), 1.0);
  EXPECT_DOUBLE_EQ(only(r, "c1c2_coll"), -1.0);
  EXPECT_DOUBLE_EQ(only(r, "c1starc2star_coll"), -1.0);
  EXPECT_DOUBLE_EQ(only(r, "cos_psi12_coll"), -1.0);
  EXPECT_NEAR(only(r, "psi12_deg_coll"), 180.0, 1e-12);
  EXPECT_DOUBLE_EQ(only(r, "b_coll"), 0.0);
  EXPECT_DOUBLE_EQ(only(r, "sqrt1mb2_coll"), 1.0);
  EXPECT_DOUBLE_EQ(only(r, "c1c2_over_g_coll"), -0.5);
  EXPECT_DOUBLE_EQ(only(r, "c1c2_over_gcos_coll"), -0.5);
  for (const char* cut : {"_cut0p1", "_cut0p03", "_cut0p01", "_cut0p003"})  // g_n = 2 is above every cutoff
    EXPECT_DOUBLE_EQ(only(r, std::string("c1c2_over_gcos_coll") + cut), -0.5) << cut;

  // Oblique, perpendicular velocities: c1 = (1, 0), c2 = (0, 1); g = (1, -1), |g| = sqrt 2.
  // n at angle: cos theta = 0.8 means g.n = -0.8 sqrt2; n = -(0.8 g^ + 0.6 g^perp).
  CollisionalObserver<2> ob2(ctx);
  std::vector<V2> v2{V2(1, 0), V2(0, 1), V2(-1, -1)};  // P = 0, K = 2, T = 1, v0 = sqrt 2
  ob2.begin_batch({0.0, 20.0, pos, v2});
  const V2 ghat = V2(1, -1) / std::sqrt(2.0), gperp(ghat[1], -ghat[0]);
  const V2 n = -(0.8 * ghat + 0.6 * gperp);
  ob2.on_collision(record(0, 1, V2(1, 0), V2(0, 1), n, 0.5, 0.5));
  ob2.end_batch({1.0, 20.0, pos, v2}, {1.0, 1, 0});
  r = report_of(ob2);
  const double s2 = 0.5;  // 1/v0^2
  EXPECT_NEAR(only(r, "b_coll"), 0.6, 1e-14);
  EXPECT_NEAR(only(r, "sqrt1mb2_coll"), 0.8, 1e-14);
  EXPECT_NEAR(only(r, "cos_psi12_coll"), 0.0, 1e-14);
  EXPECT_NEAR(only(r, "psi12_deg_coll"), 90.0, 1e-12);
  EXPECT_NEAR(only(r, "g2_coll"), 2.0 * s2, 1e-14);
  EXPECT_NEAR(only(r, "G2_coll"), 0.5 * s2, 1e-14);
  EXPECT_NEAR(only(r, "c1sq_coll"), 1.0 * s2, 1e-14);
  EXPECT_NEAR(only(r, "gn2_coll"), 0.64 * 2.0 * s2, 1e-14);
  // g*^2 = g^2 - (1 - alpha^2) g_n^2 and c1*.c2* = c1.c2 + (1 - alpha^2) g_n^2 / 4.
  EXPECT_NEAR(only(r, "gstar2_coll"), (2.0 - 0.75 * 1.28) * s2, 1e-14);
  EXPECT_NEAR(only(r, "c1starc2star_coll"), 0.25 * 0.75 * 1.28 * s2, 1e-14);
  // Histogram counts: one entry each, two for P_v.
  EXPECT_EQ(r.histograms.at("P_b").total(), 1u);
  EXPECT_EQ(r.histograms.at("P_v").total(), 2u);
  const auto b_bin = static_cast<std::size_t>(only(r, "b_coll") * 50.0);  // 50 bins on [0, 1)
  EXPECT_EQ(r.histograms.at("P_b").counts[b_bin], 1u);
  EXPECT_EQ(r.histograms.at("P_cos_psi12").counts[50], 1u);  // cos psi = 0: bin [0, 0.02)
}

// c1.c2/|g_n|: the plain mean, and below each cutoff x_c of the scan 1/g_n replaced by 2/x_c
// (physical units, x_c in units of v_E).
TEST(Collisional, CutoffScanOfTheInverseNormalSpeed) {
  const auto ctx = context(3, 0.1, 1.0);
  CollisionalObserver<2> obs(ctx);
  std::vector<V2> pos(3, V2::Zero()), vel{V2(1, 0), V2(-1, 0), V2(0, 0)};  // v0 = 1
  obs.begin_batch({0.0, 20.0, pos, vel});
  // g = (2, 0); normal nearly perpendicular: g.n = -0.05 = -0.035 v_E, below 0.1 v_E only.
  const double gn = 0.05;
  const V2 n(-gn / 2.0, -std::sqrt(1.0 - gn * gn / 4.0));
  obs.on_collision(record(0, 1, V2(1, 0), V2(-1, 0), n, 1.0, 0.5));
  obs.end_batch({1.0, 20.0, pos, vel}, {1.0, 1, 0});
  const Report r = report_of(obs);
  const double cut = 0.1 * std::sqrt(2.0);
  EXPECT_NEAR(only(r, "c1c2_over_gcos_coll"), -1.0 / gn, 1e-9);
  EXPECT_NEAR(only(r, "c1c2_over_gcos_coll_cut0p1"), -1.0 * 2.0 / cut, 1e-12);
  for (const char* cut_name : {"_cut0p03", "_cut0p01", "_cut0p003"})
    EXPECT_NEAR(only(r, std::string("c1c2_over_gcos_coll") + cut_name), -1.0 / gn, 1e-9) << cut_name;
}

TEST(Moments, ReducedMomentsByHand) {
  const int N = 4;
  const auto ctx = context(N, 0.1, 0.5);
  MomentsObserver<2> obs(ctx);
  std::vector<V2> pos(N, V2::Zero()), vel{V2(1, 0), V2(-1, 0), V2(0, 1), V2(0, -1)};  // T = 2/3
  obs.begin_batch({0.0, 20.0, pos, vel});
  // Two collisions: v12 = 2 with |cos| = 0.5, and v12 = 1 with |cos| = 1 (head on).
  const V2 n1 = -V2(0.5, std::sqrt(0.75));
  obs.on_collision(record(0, 1, V2(1, 0), V2(-1, 0), n1, 0.5, 1.0));
  obs.on_collision(record(2, 3, V2(0, 0.5), V2(0, -0.5), V2(0, -1), 0.5, 2.0));
  const double dt = 3.0;
  obs.end_batch({dt, 20.0, pos, vel}, {dt, 2, 0});
  const Report r = report_of(obs);
  const double omega_ratio = 2.0 * 2 / (N * dt) / ctx.units.omega_E;
  const double vE = std::sqrt(2.0), cut = 0.1 * vE;
  for (int n = 0; n < 5; ++n)
    for (int m = 0; m < 5; ++m) {
      const double k = n - 1, l = m - 1;
      const double avg = 0.5 * (std::pow(2.0, k) * std::pow(0.5, l) + 1.0);
      const double B = omega_ratio * avg / (std::pow(vE, k) * theory::coll_avg_E_gn_cosm(n - 1, m - 1, 2));
      const std::string nm = std::to_string(n) + "_" + std::to_string(m);
      EXPECT_NEAR(only(r, "B_" + nm), B, 1e-12 * std::abs(B)) << nm;
      if (m == 0) {  // g_n = 1 is above every cutoff: the scan agrees with the plain mean
        for (const char* suffix : {"_cut0p1", "_cut0p03", "_cut0p01", "_cut0p003"})
          EXPECT_NEAR(only(r, "B_" + nm + suffix), B, 1e-12 * std::abs(B)) << nm << suffix;
      }
      // b_nm / B_nm = (T_E/T)^{n/2}: the n-th power of b_1m / B_1m.
      const double t_half = only(r, "b_1_" + std::to_string(m)) / only(r, "B_1_" + std::to_string(m));
      EXPECT_NEAR(only(r, "b_" + nm) / only(r, "B_" + nm), std::pow(t_half, n), 1e-12) << nm;
    }
  EXPECT_NEAR(only(r, "B_1_1"), omega_ratio, 1e-14);
  for (const char* f : {"frac_gn_below_0p1", "frac_gn_below_0p03", "frac_gn_below_0p01", "frac_gn_below_0p003"})
    EXPECT_DOUBLE_EQ(only(r, f), 0.0) << f;
  EXPECT_GT(1.0, cut);  // both collisions have g_n = 1, above the cutoff
  // P_log10_gn: both at log10(1 / v_E) = -0.1505, bin (7 - 0.1505) * 20 = 136.
  const Histogram& h = r.histograms.at("P_log10_gn");
  EXPECT_EQ(h.total(), 2u);
  EXPECT_EQ(h.counts.at(136), 2u);
  // P_log10_g: v12 = 1 in bin 136 and v12 = 2 at log10(2 / v_E) = +0.1505, bin 7.1505 * 20 = 143.
  const Histogram& hg = r.histograms.at("P_log10_g");
  EXPECT_EQ(hg.total(), 2u);
  EXPECT_EQ(hg.counts.at(136), 1u);
  EXPECT_EQ(hg.counts.at(143), 1u);
}

// b_nm = (T_E/T)^{n/2} B_nm at a known constant temperature (elastic: nothing dissipated).
TEST(Moments, LowerCaseMomentsUseTheMeasuredTemperature) {
  const int N = 3;
  const auto ctx = context(N, 0.1, 1.0);
  MomentsObserver<2> obs(ctx);
  std::vector<V2> pos(N, V2::Zero()), vel{V2(2, 0), V2(-2, 0), V2(0, 0)};  // K = 4, T = 2
  obs.begin_batch({0.0, 20.0, pos, vel});
  obs.on_collision(record(0, 1, V2(2, 0), V2(-2, 0), V2(-1, 0), 1.0, 1.0));
  obs.end_batch({2.0, 20.0, pos, vel}, {2.0, 1, 0});
  const Report r = report_of(obs);
  for (int n = 0; n < 5; ++n) {
    const std::string nm = std::to_string(n) + "_2";
    EXPECT_NEAR(only(r, "b_" + nm), std::pow(0.5, 0.5 * n) * only(r, "B_" + nm), 1e-12) << nm;
  }
}

// The m = 0 moments: the plain mean of v12^n/|v12.n|, and the cutoff scan, in which a collision
// with |v12.n| below x_c v_E contributes v12^n 2/(x_c v_E) instead; the fractions below each
// cutoff; the histogram of log10(|v12.n|/v_E). Five collisions, one in each band between the
// cutoffs 0.1, 0.03, 0.01, 0.003 v_E, and one at |v12.n| = 0 exactly.
TEST(Moments, CutoffScanOfTheHeavyTailedMoments) {
  const int N = 3;
  const auto ctx = context(N, 0.1, 1.0);
  MomentsObserver<2> obs(ctx);
  std::vector<V2> pos(N, V2::Zero()), vel{V2(1, 0), V2(-1, 0), V2(0, 0)};
  obs.begin_batch({0.0, 20.0, pos, vel});
  const double vE = std::sqrt(2.0);
  const std::vector<double> x{0.5, 0.05, 0.02, 0.005, 0.0012};  // |v12.n| / v_E, one per band
  for (double xi : x) {  // v12 = 2: g.n = -x v_E
    const double gn = xi * vE;
    obs.on_collision(record(0, 1, V2(1, 0), V2(-1, 0), V2(-gn / 2.0, -std::sqrt(1.0 - gn * gn / 4.0)), 1.0, 1.0));
  }
  obs.end_batch({1.0, 20.0, pos, vel}, {1.0, 5, 0});
  const Report r = report_of(obs);
  const double C = 5.0, omega_ratio = 2.0 * C / (N * 1.0) / ctx.units.omega_E;
  const std::vector<double> cutoffs{0.1, 0.03, 0.01, 0.003};
  const std::vector<std::string> labels{"0p1", "0p03", "0p01", "0p003"};
  for (int n = 0; n < 5; ++n) {
    const double norm = std::pow(vE, n - 1) * theory::coll_avg_E_gn_cosm(n - 1, -1, 2);
    const std::string nm = "B_" + std::to_string(n) + "_0";
    double plain = 0.0;
    for (double xi : x) plain += std::pow(2.0, n) / (xi * vE);
    const double B = omega_ratio * plain / C / norm;
    EXPECT_NEAR(only(r, nm), B, 1e-12 * B) << nm;
    EXPECT_NEAR(only(r, "b_" + std::to_string(n) + "_0"), std::pow(2.0, 0.5 * n) * B, 1e-12 * B) << nm;  // T = 1/2
    for (std::size_t j = 0; j < cutoffs.size(); ++j) {
      double sum = 0.0;
      for (double xi : x) sum += std::pow(2.0, n) * (xi >= cutoffs[j] ? 1.0 / (xi * vE) : 2.0 / (cutoffs[j] * vE));
      const double Bc = omega_ratio * sum / C / norm;
      EXPECT_NEAR(only(r, nm + "_cut" + labels[j]), Bc, 1e-12 * Bc) << nm << " cut " << labels[j];
    }
    EXPECT_TRUE(r.notes.count(nm)) << nm;
  }
  for (std::size_t j = 0; j < cutoffs.size(); ++j)  // 4, 3, 2, 1 of the 5 below
    EXPECT_DOUBLE_EQ(only(r, "frac_gn_below_" + labels[j]), static_cast<double>(4 - j) / C) << labels[j];
  // log10 x = -0.301, -1.301, -1.699, -2.301, -2.921: bins floor((log10 x + 7) * 20).
  const Histogram& h = r.histograms.at("P_log10_gn");
  EXPECT_EQ(h.total(), 5u);
  EXPECT_EQ(h.underflow + h.overflow, 0u);
  for (int bin : {133, 113, 106, 93, 81}) EXPECT_EQ(h.counts.at(static_cast<std::size_t>(bin)), 1u) << bin;

  // |v12.n| = 0 exactly: the plain mean is infinite, the scan finite, the histogram's underflow.
  MomentsObserver<2> grazing(ctx);
  grazing.begin_batch({0.0, 20.0, pos, vel});
  grazing.on_collision(record(0, 1, V2(1, 0), V2(-1, 0), V2(0, -1), 1.0, 1.0));
  grazing.end_batch({1.0, 20.0, pos, vel}, {1.0, 1, 0});
  const Report g = report_of(grazing);
  EXPECT_TRUE(std::isinf(only(g, "B_0_0")));
  EXPECT_TRUE(std::isfinite(only(g, "B_0_0_cut0p003")));
  EXPECT_DOUBLE_EQ(only(g, "frac_gn_below_0p003"), 1.0);
  EXPECT_EQ(g.histograms.at("P_log10_gn").underflow, 1u);
}

TEST(Rates, DissipationAndPressureByHand) {
  const int N = 4;
  const double alpha = 0.5, phi = 0.1;
  const auto ctx = context(N, phi, alpha);
  RatesObserver<2> obs(ctx);
  std::vector<V2> pos(N, V2::Zero()), vel{V2(1, 0), V2(-1, 0), V2(0, 1), V2(0, -1)};
  obs.begin_batch({0.0, 20.0, pos, vel});
  const auto rec = record(0, 1, V2(1, 0), V2(-1, 0), V2(-1, 0), alpha, 1.0);  // g_n = 2
  obs.on_collision(rec);
  const double dt = 2.0;
  obs.end_batch({dt, 20.0, pos, vel}, {dt, 1, 0});
  const Report r = report_of(obs);
  const double loss = 0.25 * (1 - alpha * alpha) * 4.0;  // (1 - alpha^2) g_n^2 / 4
  const double Gamma = 2.0 * loss / (2.0 * N * dt);
  EXPECT_NEAR(only(r, "Gamma"), Gamma, 1e-14);
  EXPECT_NEAR(only(r, "Gamma_over_GammaE"), Gamma / theory::Gamma_E(1.0, alpha, phi, 2), 1e-12);
  // T(t): K = 2 until t = 1, then K = 2 - loss; T = K / (N - 1) in 2D.
  const double T = (2.0 * 1.0 + (2.0 - loss) * 1.0) / dt / (N - 1.0);
  EXPECT_NEAR(only(r, "Gamma_over_GammaE_T"), Gamma / theory::Gamma_E(T, alpha, phi, 2), 1e-12);
  const double Z = 1.0 + 1.0 * rec.impulse / (2.0 * N * T * dt);
  const double ZE = theory::Z_E(alpha, phi, 2);
  EXPECT_NEAR(only(r, "p_over_pE"), Z * T / ZE, 1e-12);
  EXPECT_NEAR(only(r, "pex_over_pexE"), (Z - 1.0) * T / (ZE - 1.0), 1e-12);
}

TEST(Rates, NoDissipationSeriesWhenUndriven) {
  const auto ctx = context(3, 0.1, 1.0);
  RatesObserver<2> obs(ctx);
  std::vector<V2> pos(3, V2::Zero()), vel{V2(1, 0), V2(-1, 0), V2(0, 0)};
  obs.begin_batch({0.0, 20.0, pos, vel});
  obs.on_collision(record(0, 1, V2(1, 0), V2(-1, 0), V2(-1, 0), 1.0, 1.0));
  obs.end_batch({1.0, 20.0, pos, vel}, {1.0, 1, 0});
  const Report r = report_of(obs);
  EXPECT_EQ(r.series.count("Gamma"), 0u);
  EXPECT_EQ(r.series.count("p_over_pE"), 1u);
}

// Recollision classes on hand-made sequences. Warm-up collisions give every particle two
// recorded collisions first (0-4, 1-5, 2-6, 3-7, then 0-5, 1-4, 2-7, 3-6: no pair repeats).
TEST(Recollisions, ClassesByHand) {
  auto run = [](const std::vector<std::pair<int, int>>& sequence) {
    RecollisionObserver<2> obs(8);
    std::vector<V2> none;
    obs.begin_batch({0.0, 20.0, none, none});
    const std::vector<std::pair<int, int>> warm{{0, 4}, {1, 5}, {2, 6}, {3, 7}, {0, 5}, {1, 4}, {2, 7}, {3, 6}};
    std::vector<std::pair<int, int>> all = warm;
    all.insert(all.end(), sequence.begin(), sequence.end());
    for (const auto& [i, j] : all) {
      CollisionRecord<2> c{};
      c.i = i;
      c.j = j;
      obs.on_collision(c);
    }
    obs.end_batch({1.0, 20.0, none, none}, {1.0, all.size(), 0});
    const Report r = report_of(obs);
    return std::make_pair(r.series.at("R0"), r.series.at("R1"));
  };
  // No warm-up collision qualifies (before it, a particle has fewer than two recorded
  // collisions), every collision of the tested sequence does. R = count / qualified.
  {
    const auto [R0, R1] = run({{0, 1}, {0, 1}});  // second 0-1: R0
    EXPECT_DOUBLE_EQ(R0[0], 1.0 / 2.0);
    EXPECT_DOUBLE_EQ(R1[0], 0.0);
  }
  {
    const auto [R0, R1] = run({{0, 1}, {0, 2}, {0, 1}});  // 0 had one collision (with 2), 1 none: R1
    EXPECT_DOUBLE_EQ(R0[0], 0.0);
    EXPECT_DOUBLE_EQ(R1[0], 1.0 / 3.0);
  }
  {
    const auto [R0, R1] = run({{0, 1}, {2, 3}, {0, 1}});  // others' collisions do not matter: R0
    EXPECT_DOUBLE_EQ(R0[0], 1.0 / 3.0);
    EXPECT_DOUBLE_EQ(R1[0], 0.0);
  }
  {
    const auto [R0, R1] = run({{0, 1}, {0, 2}, {1, 3}, {0, 1}});  // both had one: neither
    EXPECT_DOUBLE_EQ(R0[0], 0.0);
    EXPECT_DOUBLE_EQ(R1[0], 0.0);
  }
  {
    const auto [R0, R1] = run({{0, 1}, {0, 2}, {0, 3}, {0, 1}});  // two in between: neither
    EXPECT_DOUBLE_EQ(R0[0], 0.0);
    EXPECT_DOUBLE_EQ(R1[0], 0.0);
  }
  {
    const auto [R0, R1] = run({{0, 1}, {1, 2}, {1, 0}});  // order of i, j is irrelevant: R1
    EXPECT_DOUBLE_EQ(R0[0], 0.0);
    EXPECT_DOUBLE_EQ(R1[0], 1.0 / 3.0);
  }
}

TEST(Recollisions, CollisionsWithoutKnownHistoryDoNotCount) {
  RecollisionObserver<2> obs(4);
  std::vector<V2> none;
  obs.begin_batch({0.0, 20.0, none, none});
  for (int k = 0; k < 3; ++k) {
    CollisionRecord<2> c{};
    c.i = 0;
    c.j = 1;
    obs.on_collision(c);  // the third qualifies (both have two recorded) and is R0
  }
  obs.end_batch({1.0, 20.0, none, none}, {1.0, 3, 0});
  const Report r = report_of(obs);
  EXPECT_DOUBLE_EQ(r.series.at("R0")[0], 1.0);
}

// Static g(r): pair counts against a brute-force count, the normalisation, the approaching /
// receding split and <c1.c2>(r).
TEST(Structure, PairCountsNormalisationAndSplit) {
  const int N = 300;
  const double L = 40.0;  // 10 cells of side 4 per dimension
  const auto ctx = context(N, 0.1, 0.8);
  Toy toy(N, L, 17);
  StructureObserver<2> obs(ctx);
  obs.begin_batch(toy.state());
  obs.on_sample(toy.state());
  obs.on_sample(toy.state());  // two samples: the normalisation divides by 2
  obs.end_batch(toy.state(), {1.0, 0, 0});
  const Report r = report_of(obs);
  const auto& g = r.arrays.at("g_r");
  const auto& gm = r.arrays.at("g_r_minus");
  const auto& gp = r.arrays.at("g_r_plus");
  const auto& cc = r.arrays.at("c1c2_r");
  ASSERT_EQ(g.size(), 150u);
  // Brute force.
  std::vector<double> count(150, 0.0), minus(150, 0.0), dot(150, 0.0);
  V2 V = V2::Zero();
  for (const auto& v : toy.vel) V += v;
  V /= N;
  double sum2 = 0.0;
  for (const auto& v : toy.vel) sum2 += (v - V).squaredNorm();
  const double T = sum2 / (2.0 * (N - 1));
  for (int i = 0; i < N; ++i)
    for (int j = i + 1; j < N; ++j) {
      V2 dr = toy.pos[i] - toy.pos[j];
      for (int k = 0; k < 2; ++k) dr[k] -= L * std::round(dr[k] / L);
      const double rr = dr.norm();
      if (rr >= 4.0) continue;
      const int bin = std::max(0, static_cast<int>((rr - 1.0) / 0.02));
      count[bin] += 1;
      if ((toy.vel[i] - toy.vel[j]).dot(dr) < 0) minus[bin] += 1;
      dot[bin] += (toy.vel[i] - V).dot(toy.vel[j] - V) / (2.0 * T);
    }
  const double pairs = 0.5 * N * (N - 1.0) * 2.0;
  int compared = 0;
  for (int k = 0; k < 150; ++k) {
    const double r0 = 1.0 + 0.02 * k, r1 = r0 + 0.02;
    const double ideal = pairs * std::numbers::pi * (r1 * r1 - r0 * r0) / (L * L);
    EXPECT_NEAR(g[k], 2.0 * count[k] / ideal, 1e-12) << k;
    EXPECT_NEAR(gm[k], 2.0 * 2.0 * minus[k] / ideal, 1e-12) << k;
    EXPECT_NEAR(0.5 * (gm[k] + gp[k]), g[k], 1e-12) << k;
    if (count[k] > 0) {
      EXPECT_NEAR(cc[k], dot[k] / count[k], 1e-12) << k;
      ++compared;
    } else {
      EXPECT_TRUE(std::isnan(cc[k])) << k;
    }
  }
  EXPECT_GT(compared, 20);
  // Contact value: the quadratic fit through the 50 bins of 0.002 on [1, 1.1), and through the
  // first 15 for the fit-range systematic; the fine bins hold the coarse bins' pairs.
  const auto& fine = r.arrays.at("g_contact_fine");
  ASSERT_EQ(fine.size(), 50u);
  double fine_pairs = 0.0;
  std::vector<double> x(50);
  for (int k = 0; k < 50; ++k) {
    x[k] = 0.002 * (k + 0.5);
    const double r0 = 1.0 + 0.002 * k, r1 = r0 + 0.002;
    fine_pairs += fine[k] * pairs * std::numbers::pi * (r1 * r1 - r0 * r0) / (L * L) / 2.0;
  }
  EXPECT_NEAR(fine_pairs, count[0] + count[1] + count[2] + count[3] + count[4], 1e-9);
  EXPECT_GT(fine_pairs, 20.0);
  const auto w = obs::intercept_weights(x, 2);
  double Y = 0.0;
  for (int k = 0; k < 50; ++k) Y += w[k] * fine[k];
  EXPECT_NEAR(only(r, "Y"), Y, 1e-12);
  x.resize(15);
  const auto wn = obs::intercept_weights(x, 2);
  double Yn = 0.0;
  for (int k = 0; k < 15; ++k) Yn += wn[k] * fine[k];
  EXPECT_NEAR(only(r, "Y_fit_systematic"), Yn - Y, 1e-12);
  EXPECT_EQ(only(r, "static_samples"), 2.0);
}

// Pairs placed by hand at chosen distances from contact land in the right bins of the fine and
// logarithmic grids, in the histograms and in n(delta); g is normalised by the shell volumes.
TEST(Structure, NearContactGridsByHand) {
  const int N = 16;
  const double L = 100.0;
  // delta = r - 1 of pairs 0..7 (particles 2k, 2k+1); pair 0 overlaps by round-off.
  const std::vector<double> delta{-1e-13, 5e-8, 3e-7, 2.5e-5, 0.0041, 0.051, 0.0999, 0.15};
  const std::vector<int> log_row{0, 0, 3, 12, 24, 29, 30, -1}, fine_bin{0, 0, 0, 0, 2, 25, 49, -1};
  std::vector<V2> pos(N), vel(N);
  for (int k = 0; k < 8; ++k) {
    pos[2 * k] = V2(5.0 + 10.0 * k, 50.0);
    pos[2 * k + 1] = V2(5.0 + 10.0 * k + 1.0 + delta[k], 50.0);
    const double sign = k % 2 == 0 ? 1.0 : -1.0;  // even pairs approach, odd ones recede
    vel[2 * k] = V2(sign, 0.1 * k);
    vel[2 * k + 1] = V2(-sign, 0.0);
  }
  const StateView<2> s{0.0, L, pos, vel};
  StructureObserver<2> obs(context(N, 0.1, 0.8));
  obs.begin_batch(s);
  obs.on_sample(s);
  obs.on_sample(s);
  obs.on_sample(s);
  obs.end_batch(s, {1.0, 0, 0});
  const Report r = report_of(obs);
  const double samples = 3.0, ideal_pairs = 0.5 * N * (N - 1.0) * samples / (L * L);
  std::vector<double> log_count(31, 0.0), log_minus(31, 0.0), fine_count(50, 0.0);
  for (int k = 0; k < 7; ++k) {
    log_count[log_row[k]] += samples;
    if (k % 2 == 0) log_minus[log_row[k]] += samples;
    fine_count[fine_bin[k]] += samples;
  }
  const auto& lg = r.arrays.at("g_contact_log");
  const auto& lgm = r.arrays.at("g_contact_log_minus");
  const auto& lgp = r.arrays.at("g_contact_log_plus");
  ASSERT_EQ(lg.size(), 31u);
  for (int k = 0; k < 31; ++k) {
    const double a = k == 0 ? 0.0 : std::pow(10.0, -7.0 + (k - 1) / 5.0), b = std::pow(10.0, -7.0 + k / 5.0);
    const double ideal = ideal_pairs * std::numbers::pi * ((1 + b) * (1 + b) - (1 + a) * (1 + a));
    EXPECT_NEAR(lg[k] * ideal, log_count[k], 1e-6 * samples) << k;
    EXPECT_NEAR(lgm[k] * ideal, 2.0 * log_minus[k], 1e-6 * samples) << k;
    EXPECT_NEAR(0.5 * (lgm[k] + lgp[k]), lg[k], 1e-9 * lg[k] + 1e-12) << k;
  }
  const auto& fg = r.arrays.at("g_contact_fine");
  ASSERT_EQ(fg.size(), 50u);
  for (int k = 0; k < 50; ++k) {
    const double r0 = 1.0 + 0.002 * k, r1 = r0 + 0.002;
    EXPECT_NEAR(fg[k] * ideal_pairs * std::numbers::pi * (r1 * r1 - r0 * r0), fine_count[k], 1e-9) << k;
  }
  const Histogram& h = r.histograms.at("contact_pairs_log");
  const Histogram& hm = r.histograms.at("contact_pairs_log_minus");
  EXPECT_EQ(h.underflow, 6u);   // pairs 0 and 1, three samples
  EXPECT_EQ(hm.underflow, 3u);  // pair 0
  EXPECT_EQ(h.overflow, 0u);
  EXPECT_EQ(h.total(), 21u);
  for (int k = 1; k < 31; ++k) EXPECT_EQ(static_cast<double>(h.counts[k - 1]), log_count[k]) << k;
  for (int k = 1; k < 31; ++k) EXPECT_EQ(static_cast<double>(hm.counts[k - 1]), log_minus[k]) << k;
  // n(delta) = 2 (pairs with r - 1 < delta) / N per sample.
  const std::vector<std::pair<std::string, int>> within{{"n_contact_1em6", 3}, {"n_contact_1em5", 3},
                                                        {"n_contact_1em4", 4}, {"n_contact_1em3", 4},
                                                        {"n_contact_1em2", 5}, {"n_contact_1em1", 7}};
  for (const auto& [name, pairs] : within) EXPECT_DOUBLE_EQ(only(r, name), 2.0 * pairs / N) << name;
}

// Rows of a known power law g = A delta^-gamma (flat below the row flat_below) times a factor per
// batch: the fitted exponent is exact (the leave-one-batch-out profiles have the same shape, so
// the jackknife error vanishes), and the range runs down from delta = 0.01 to the lowest bin with
// 20 pairs.
Report power_law_report(double gamma, int batches, int lowest_full_row, int flat_below = 0) {
  Report r;
  r.histograms["contact_pairs_log"] = obs::contact_log_histogram();
  r.histograms["contact_pairs_log_minus"] = obs::contact_log_histogram();
  auto& rows = r.arrays["g_contact_log"];
  for (int b = 0; b < batches; ++b) {
    r.series["static_samples"].push_back(100.0 + b);
    for (int k = 0; k < 31; ++k) {
      const double centre = std::pow(10.0, -7.0 + (std::max(k, flat_below) - 0.5) / 5.0);
      rows.push_back(k == 0 ? 1.0 : 3.0 * (1.0 + 0.1 * b) * std::pow(centre, -gamma));
    }
  }
  for (int k = 1; k < 31; ++k) {
    r.histograms["contact_pairs_log"].counts[k - 1] = k >= lowest_full_row ? 1000 : 19;
    r.histograms["contact_pairs_log_minus"].counts[k - 1] = k >= lowest_full_row ? 400 : 5;
  }
  return r;
}

TEST(Structure, ContactExponentOfAPowerLaw) {
  for (double gamma : {0.0, 0.3, 0.5}) {
    const auto e = obs::fit_contact_exponent(power_law_report(gamma, 8, 6), "");
    ASSERT_TRUE(e.resolved);
    EXPECT_NEAR(e.exponent, gamma, 1e-12);
    EXPECT_LT(e.stderr_of_exponent, 1e-10);
    EXPECT_EQ(e.bins, 20);  // rows 6..25
    EXPECT_NEAR(e.delta_lo, 1e-6, 1e-18);
    EXPECT_NEAR(e.delta_hi, 1e-2, 1e-14);
    EXPECT_EQ(e.pairs, 20u * 1000u);
    EXPECT_EQ(e.batches, 8u);
  }
  // Fewer than a decade of bins with 20 pairs: unresolved. Missing inputs: unresolved.
  EXPECT_FALSE(obs::fit_contact_exponent(power_law_report(0.3, 8, 22), "").resolved);
  EXPECT_FALSE(obs::fit_contact_exponent(Report{}, "").resolved);
}

TEST(Structure, ContactVerdicts) {
  auto verdicts = [](const Report& r) {
    PointResult p;
    p.merged = r;
    p.merged.series["Y"] = {1.0, 1.1, 0.9, 1.0};
    p.merged.series["Y_fit_systematic"] = {0.01, -0.01, 0.0, 0.02};
    p.merged.series["Y_minus"] = p.merged.series["Y"];
    Verdicts v;
    diagnose_contact(p, v);
    return v;
  };
  const Verdicts flat = verdicts(power_law_report(0.0, 8, 6));
  EXPECT_TRUE(has_status(flat.at("Y"), "converged"));
  EXPECT_TRUE(flat.at("Y").stderr_meaningful);
  EXPECT_NE(flat.at("Y").reason.find("fit-range systematic"), std::string::npos);
  EXPECT_TRUE(has_status(flat.at("Y_minus"), "unresolved"));  // no g_contact_log_minus rows
  EXPECT_FALSE(flat.at("Y_minus").stderr_meaningful);
  EXPECT_EQ(flat.count("Y_plus"), 0u);  // no Y_plus series
  const Verdicts steep = verdicts(power_law_report(0.4, 8, 6));
  for (const char* name : {"Y", "Y_fit_systematic"}) {
    EXPECT_TRUE(has_status(steep.at(name), "divergent")) << name;
    EXPECT_FALSE(steep.at(name).stderr_meaningful) << name;
    EXPECT_NE(steep.at(name).reason.find("local exponent 0.400"), std::string::npos) << steep.at(name).reason;
    EXPECT_NE(steep.at(name).reason.find("1e-06 <= r - sigma < 0.01"), std::string::npos) << steep.at(name).reason;
  }
  // Rising over [1e-6, 1e-2) but flat over its lowest two decades (below 1e-4, row 16).
  const Verdicts narrow = verdicts(power_law_report(0.4, 8, 6, 16));
  EXPECT_TRUE(has_status(narrow.at("Y"), "narrow plateau"));
  EXPECT_FALSE(narrow.at("Y").stderr_meaningful);
  EXPECT_TRUE(verdicts(Report{}).empty());  // no contact profile: no verdict
}

// A box under 3 r_max per side has too few cells: all pairs are visited directly. The pair
// count agrees with an independent count (the large-box test above checks the cell list).
TEST(Structure, SmallBoxesUseAllPairs) {
  const int N = 60;
  const double L = 11.9;
  Toy small(N, L, 29);
  StructureObserver<2> obs(context(N, 0.1, 0.8));
  obs.begin_batch(small.state());
  obs.on_sample(small.state());
  obs.end_batch(small.state(), {1.0, 0, 0});
  double expected = 0.0;
  for (int i = 0; i < N; ++i)
    for (int j = i + 1; j < N; ++j) {
      V2 dr = small.pos[i] - small.pos[j];
      for (int k = 0; k < 2; ++k) dr[k] -= L * std::round(dr[k] / L);
      if (dr.norm() < 4.0) expected += 1;
    }
  const Report r = report_of(obs);
  const auto& g = r.arrays.at("g_r");
  double total = 0.0;
  for (int k = 0; k < 150; ++k) {
    const double r0 = 1.0 + 0.02 * k, r1 = r0 + 0.02;
    total += g[k] * 0.5 * N * (N - 1.0) * std::numbers::pi * (r1 * r1 - r0 * r0) / (L * L);
  }
  EXPECT_GT(expected, 50.0);
  EXPECT_NEAR(total, expected, 1e-9 * expected);
}

TEST(Structure, ContactFitIsExactForAQuadratic) {
  std::vector<double> x(10);
  for (int k = 0; k < 10; ++k) x[k] = 0.02 * (k + 0.5);
  const auto w = obs::intercept_weights(x, 2);
  double v = 0.0;
  for (int k = 0; k < 10; ++k) v += w[k] * (1.7 - 3.0 * x[k] + 5.0 * x[k] * x[k]);
  EXPECT_NEAR(v, 1.7, 1e-12);
  const auto w1 = obs::intercept_weights(x, 1);
  double v1 = 0.0;
  for (int k = 0; k < 10; ++k) v1 += w1[k] * (0.3 + 2.0 * x[k]);
  EXPECT_NEAR(v1, 0.3, 1e-12);
}

// Dynamic chi_minus and <c1.c2>_dyn on hand-made collisions.
TEST(Structure, DynamicContactValuesByHand) {
  const int N = 4;
  const double alpha = 0.5, phi = 0.1;
  const auto ctx = context(N, phi, alpha);
  StructureObserver<2> obs(ctx);
  std::vector<V2> pos(N, V2::Zero()), vel{V2(1, 0), V2(-1, 0), V2(0, 1), V2(0, -1)};
  obs.begin_batch({0.0, 20.0, pos, vel});
  const auto r1 = record(0, 1, V2(1, 0), V2(-1, 0), V2(-1, 0), alpha, 1.0);  // g_n = 2, c1.c2 = -1 v0^-2
  obs.on_collision(r1);
  const double dt = 2.0;
  obs.end_batch({dt, 20.0, pos, vel}, {dt, 1, 0});
  const Report r = report_of(obs);
  const double omega = 2.0 / (N * dt);
  const double n = theory::number_density(phi, 2);
  EXPECT_NEAR(only(r, "chi_minus"), 2.0 * omega / (2.0 * std::numbers::pi * n) * 0.5, 1e-12);
  for (const char* cut : {"_cut0p1", "_cut0p03", "_cut0p01", "_cut0p003"}) {  // g_n = 2: above every cutoff
    EXPECT_NEAR(only(r, std::string("chi_minus") + cut), only(r, "chi_minus"), 1e-12) << cut;
    EXPECT_NEAR(only(r, std::string("c1c2_dyn") + cut), only(r, "c1c2_dyn"), 1e-12) << cut;
  }
  // T before the collision: K = 2, T = 2/3, v0^2 = 4/3. c1.c2 = -1/v0^2, g_n(reduced) = 2/v0.
  const double v0sq = 4.0 / 3.0;
  EXPECT_NEAR(only(r, "c1c2_dyn_minus"), -1.0 / v0sq, 1e-12);
  // + (1 - alpha)/4 <g_n>/<1/g_n> = (1 - alpha)/4 g_n^2 (one collision).
  EXPECT_NEAR(only(r, "c1c2_dyn"), -1.0 / v0sq + 0.25 * (1 - alpha) * 4.0 / v0sq, 1e-12);
}

TEST(Velocity, HistogramAndSixthCumulantByHand) {
  VelocityObserver<2> obs;
  // Speeds (CM frame, V = 0): four particles at |u| = 1, two at |u| = 2.
  std::vector<V2> pos(6, V2::Zero()),
      vel{V2(1, 0), V2(-1, 0), V2(0, 1), V2(0, -1), V2(2, 0), V2(-2, 0)};
  obs.begin_batch({0.0, 20.0, pos, vel});
  obs.on_sample({0.0, 20.0, pos, vel});
  obs.end_batch({1.0, 20.0, pos, vel}, {1.0, 0, 0});
  const Report r = report_of(obs);
  const double v2 = (4 * 1.0 + 2 * 4.0) / 6, v4 = (4 * 1.0 + 2 * 16.0) / 6, v6 = (4 * 1.0 + 2 * 64.0) / 6;
  const double a2 = v4 / (8.0 * (v2 / 2) * (v2 / 2)) - 1.0;
  EXPECT_NEAR(only(r, "a3"), 1.0 + 3.0 * a2 - 4.0 * v6 / (4.0 * 6.0 * v2 * v2 * v2), 1e-14);
  // c = |u| / sqrt(2 T_s), T_s = sum u^2 / (d N) = 1: c = 1/sqrt2 (4 of them) and sqrt2 (2).
  const Histogram& h = r.histograms.at("f_c");
  EXPECT_EQ(h.total(), 6u);
  EXPECT_EQ(h.counts[static_cast<std::size_t>(std::sqrt(0.5) / 0.04)], 4u);
  EXPECT_EQ(h.counts[static_cast<std::size_t>(std::sqrt(2.0) / 0.04)], 2u);
}

// a2 and a3 reduce each static sample by its own temperature: two samples of the same shape at
// temperatures 1 and 4 give the one-sample values. Pooled moments would not (here a2 = +0.02 pooled
// against -0.25 per sample), so the test fails on a pooled estimator.
TEST(Velocity, CumulantsNormalisePerSample) {
  std::vector<V2> pos(6, V2::Zero()),
      vel{V2(1, 0), V2(-1, 0), V2(0, 1), V2(0, -1), V2(2, 0), V2(-2, 0)}, hot(vel);
  for (auto& v : hot) v *= 2.0;
  auto run = [&](bool two) {
    VelocityObserver<2> velocity;
    ThermoObserver<2> thermo(ThermoReference{6, 1.0, 0.0, false});
    for (Observer<2>* o : {static_cast<Observer<2>*>(&velocity), static_cast<Observer<2>*>(&thermo)}) {
      o->begin_batch({0.0, 20.0, pos, vel});
      o->on_sample({0.0, 20.0, pos, vel});
      if (two) o->on_sample({0.5, 20.0, pos, hot});
      o->end_batch({1.0, 20.0, pos, vel}, {1.0, 0, 0});
    }
    return std::pair{only(report_of(thermo), "a2"), only(report_of(velocity), "a3")};
  };
  const auto [a2_one, a3_one] = run(false);
  const auto [a2_two, a3_two] = run(true);
  const double v2 = 2.0, v4 = 6.0;  // <u^2>, <u^4> of one sample
  EXPECT_NEAR(a2_one, v4 / (8.0 * (v2 / 2) * (v2 / 2)) - 1.0, 1e-14);
  EXPECT_NEAR(a2_two, a2_one, 1e-14);
  EXPECT_NEAR(a3_two, a3_one, 1e-14);
}

// a3 vanishes for the Maxwellian: its sixth moment is d(d+2)(d+4)/8.
TEST(Velocity, SixthCumulantOfAGaussianSampleIsSmall) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal;
  const int n = 200000;
  std::vector<V2> pos(n, V2::Zero()), vel(n);
  for (auto& v : vel) v = V2(normal(rng), normal(rng));
  VelocityObserver<2> obs;
  obs.begin_batch({0.0, 20.0, pos, vel});
  obs.on_sample({0.0, 20.0, pos, vel});
  obs.end_batch({1.0, 20.0, pos, vel}, {1.0, 0, 0});
  // Standard error of a3 for n Gaussian vectors is about sqrt(3/n) (a few 1e-3 here).
  EXPECT_NEAR(only(report_of(obs), "a3"), 0.0, 0.02);
}

TEST(Snapshot, KeepsTheLastStateAndMergesInTimeOrder) {
  SnapshotObserver<2> first, second;
  std::vector<V2> pos{V2(1, 2), V2(3, 4)}, vel{V2(5, 6), V2(7, 8)};
  first.end_batch({1.0, 10.0, pos, vel}, {1.0, 0, 0});
  pos[0] = V2(9, 9);
  first.end_batch({2.0, 10.0, pos, vel}, {1.0, 0, 0});
  Report r = report_of(first);
  EXPECT_EQ(r.arrays.at("snapshot_x"), (std::vector<double>{9, 3}));
  EXPECT_EQ(r.arrays.at("snapshot_vy"), (std::vector<double>{6, 8}));
  EXPECT_EQ(r.arrays.at("snapshot_time"), (std::vector<double>{2.0}));
  EXPECT_TRUE(r.series.empty());
  second.end_batch({3.0, 10.0, vel, pos}, {1.0, 0, 0});
  first.merge(second);
  r = report_of(first);
  EXPECT_EQ(r.arrays.at("snapshot_x"), (std::vector<double>{5, 7}));
  EXPECT_EQ(r.arrays.at("snapshot_time"), (std::vector<double>{3.0}));
  // Two replicas' reports: one row each.
  Report both = report_of(first);
  both.merge(report_of(second));
  EXPECT_EQ(both.arrays.at("snapshot_time").size(), 2u);
  EXPECT_EQ(both.arrays.at("snapshot_x").size(), 4u);
  // Nothing taken, nothing reported.
  EXPECT_TRUE(report_of(SnapshotObserver<2>()).arrays.empty());
}

// Frames at the first synchronised state at or after 0, X, 2X, ... and each requested time, one per
// state; positions wrapped into [0, L); step = collisions since the production start.
TEST(Trajectory, FramesAtDueStatesWrappedAndCounted) {
  TrajectoryObserver<2> obs(1.0, {0.25, 2.5});
  const double L = 10.0;
  std::vector<V2> pos{V2(1, 2), V2(-0.5, 10.25)}, vel{V2(5, 6), V2(7, 8)};
  const CollisionRecord<2> rec{};
  obs.begin_batch({100.0, L, pos, vel});  // production start: t = 0, due (0)
  obs.on_collision(rec);
  obs.on_sample({100.3, L, pos, vel});     // t = 0.3: due (0.25)
  obs.on_sample({100.6, L, pos, vel});     // t = 0.6: nothing due
  obs.on_collision(rec);
  obs.on_collision(rec);
  obs.on_sample({103.1, L, pos, vel});     // t = 3.1: covers 1, 2, 2.5 and 3 in one frame
  obs.end_batch({103.1, L, pos, vel}, {3.1, 3, 0});  // the same state: nothing due
  const Report r = report_of(obs);
  ASSERT_EQ(r.arrays.at(kFrameTime).size(), 3u);
  EXPECT_NEAR(r.arrays.at(kFrameTime)[0], 0.0, 1e-12);
  EXPECT_NEAR(r.arrays.at(kFrameTime)[1], 0.3, 1e-12);
  EXPECT_NEAR(r.arrays.at(kFrameTime)[2], 3.1, 1e-12);
  EXPECT_EQ(r.arrays.at(kFrameStep), (std::vector<double>{0, 1, 3}));
  const auto& x = r.arrays.at(kFramePosition);
  ASSERT_EQ(x.size(), 3u * 2u * 2u);
  EXPECT_EQ(x[0], 1.0);
  EXPECT_EQ(x[1], 2.0);
  EXPECT_EQ(x[2], 9.5);    // -0.5 wrapped
  EXPECT_EQ(x[3], 0.25);   // 10.25 wrapped
  for (double v : x) EXPECT_TRUE(v >= 0.0 && v < L);
  EXPECT_EQ(r.arrays.at(kFrameVelocity)[2], 7.0);
  EXPECT_TRUE(is_frame_array(kFramePosition));
  EXPECT_FALSE(is_frame_array("snapshot_x"));
  // Nothing asked for, nothing taken.
  TrajectoryObserver<2> none(0.0, {});
  none.begin_batch({0.0, L, pos, vel});
  EXPECT_TRUE(report_of(none).arrays.empty());
}

// A checkpoint at a batch boundary continues exactly; a later part merged after an earlier one
// follows it.
TEST(Trajectory, SavedStateContinuesAndMergeAppends) {
  const double L = 10.0;
  std::vector<V2> pos{V2(1, 2)}, vel{V2(3, 4)};
  const CollisionRecord<2> rec{};
  auto first_batch = [&](TrajectoryObserver<2>& o) {
    o.begin_batch({0.0, L, pos, vel});
    o.on_collision(rec);
    o.on_sample({1.0, L, pos, vel});
    o.end_batch({1.5, L, pos, vel}, {1.5, 1, 0});
  };
  auto second_batch = [&](TrajectoryObserver<2>& o) {
    o.begin_batch({1.5, L, pos, vel});
    o.on_collision(rec);
    o.on_sample({2.0, L, pos, vel});
    o.end_batch({3.0, L, pos, vel}, {1.5, 1, 0});
  };
  TrajectoryObserver<2> straight(1.0, {}), before(1.0, {}), after(1.0, {});
  first_batch(straight);
  second_batch(straight);
  first_batch(before);
  ByteWriter w;
  before.save_state(w);
  ByteReader rd(w.bytes.data(), w.bytes.size());
  after.load_state(rd);
  EXPECT_TRUE(rd.done());
  second_batch(after);
  EXPECT_EQ(report_of(after).arrays, report_of(straight).arrays);
  EXPECT_EQ(report_of(straight).arrays.at(kFrameStep), (std::vector<double>{0, 1, 2, 2}));
  TrajectoryObserver<2> merged(1.0, {}), later(1.0, {});
  first_batch(merged);
  second_batch(later);
  merged.merge(later);
  EXPECT_EQ(report_of(merged).arrays.at(kFrameTime).size(), 2u + 2u);
}

// ---- Finite-N references -----------------------------------------------------------------------

TEST(Microcanonical, TendToMolecularChaosForLargeN) {
  for (int d : {2, 3}) {
    const int N = 10000000;
    EXPECT_NEAR(microcanonical::coll_g_power(2.0, N, d), theory::coll_g_squared(0.0, d), 1e-5);
    EXPECT_NEAR(microcanonical::coll_G_squared(N, d), theory::coll_G_squared(0.0, d), 1e-5);
    EXPECT_NEAR(microcanonical::coll_c1_squared(N, d), theory::coll_c1_squared(0.0, d), 1e-5);
    EXPECT_NEAR(microcanonical::coll_c1_dot_c2(N, d), theory::coll_c1_dot_c2(0.0, d), 1e-5);
    EXPECT_NEAR(microcanonical::coll_c1_dot_c2_over_g(N, d), 0.0, 1e-6);
    EXPECT_NEAR(microcanonical::a2(N, d), 0.0, 1e-5);
    EXPECT_NEAR(microcanonical::a3(N, d), 0.0, 1e-5);
    for (int k = -1; k <= 3; ++k)
      EXPECT_NEAR(microcanonical::coll_g_power(k, N, d), theory::coll_avg_E_gn_cosm(k, 0, d) /
                                                             theory::coll_avg_E_gn_cosm(0, 0, d),
                  1e-5)
          << k;
    // Mean relative speed of Maxwellian pairs: 2^{1/2} Gamma((d+1)/2)/Gamma(d/2).
    EXPECT_NEAR(microcanonical::pair_mean_g(N, d), std::sqrt(2.0) * std::tgamma((d + 1) / 2.0) / std::tgamma(d / 2.0), 1e-6);
    // Angles by quadrature against the library's Maxwellian values.
    EXPECT_NEAR(microcanonical::coll_cos_psi12(0, d), theory::coll_cos_psi12(d), 2e-5);
    EXPECT_NEAR(microcanonical::coll_psi12_degrees(0, d), theory::coll_psi12_degrees(d), 2e-3);
  }
}

// Exact finite-N checks: <c1.c2> = -d/(2N) from the general moment formula, and N = 3 by direct
// reasoning (two particles' velocities fix the third's).
TEST(Microcanonical, ExactSmallNRelations) {
  for (int d : {2, 3})
    for (int N : {4, 10, 1000}) {
      // <c1.c2>_pairs from E[W^2] - E[g^2]/4 with unweighted moments equals -d/(2N).
      const double W2 = (N - 2.0) / N * microcanonical::detail::moment(0.0, 2.0, N, d, false);
      const double g2 = 4.0 * microcanonical::detail::moment(2.0, 0.0, N, d, false);
      EXPECT_NEAR(W2 - 0.25 * g2, microcanonical::pair_c1_dot_c2(N, d), 1e-12) << d << " " << N;
      // <c^2> over particles = d(N-1)/(2N) for T = 2K/(d(N-1))... in "velocity"'s reduction
      // (T_s = 2K/(dN)) it is exactly d/2.
      EXPECT_NEAR(microcanonical::single_c_power(1, N, d), d / 2.0, 1e-10);  // lgamma round-off
    }
}

// ---- Three dimensions ----------------------------------------------------------------------------

// Every observer runs in 3D (template on the dimension) and reports finite values.
TEST(ThreeDimensions, AllObserversRunInAShortReplica) {
  ModelParams m;
  m.dim = 3;
  m.N = 216;
  m.phi = 0.1;
  m.alpha = 0.8;
  RunControl c;
  c.equilibration = 5.0;
  c.production = 20.0;
  c.batches = 2;
  c.observables = optional_observable_names();
  const auto out = run_replica(m, c, StreamKey{1, 0, 0});
  ASSERT_FALSE(out.failed) << out.error;
  for (const char* name : {"B_0_0", "B_3_3", "b_coll", "psi12_deg_coll", "Y", "chi_minus", "R1", "a3", "Gamma"}) {
    ASSERT_TRUE(out.report.series.count(name)) << name;
    for (double v : out.report.series.at(name)) EXPECT_TRUE(std::isfinite(v)) << name;
  }
  EXPECT_EQ(out.report.arrays.at("snapshot_z").size(), 216u);
  EXPECT_EQ(out.report.arrays.at("g_r").size(), 2u * 150u);
}

// The 3D cell list (3 cells per side: every cell is every other's neighbour along an axis)
// finds the same pairs as an independent count.
TEST(ThreeDimensions, CellListFindsEveryClosePair) {
  const int N = 400;
  const double L = 13.0;
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> u(0.0, L);
  std::normal_distribution<double> normal;
  std::vector<Vec<3>> pos(N), vel(N);
  for (int i = 0; i < N; ++i) {
    pos[i] = Vec<3>(u(rng), u(rng), u(rng));
    vel[i] = Vec<3>(normal(rng), normal(rng), normal(rng));
  }
  ModelParams m;
  m.dim = 3;
  m.N = N;
  m.phi = 0.1;
  StructureObserver<3> obs(ObserverContext{m, derive_units(m), {}});
  const StateView<3> s{0.0, L, pos, vel};
  obs.begin_batch(s);
  obs.on_sample(s);
  obs.end_batch(s, {1.0, 0, 0});
  Report r;
  obs.report(r);
  std::vector<double> expected(150, 0.0);
  for (int i = 0; i < N; ++i)
    for (int j = i + 1; j < N; ++j) {
      Vec<3> dr = pos[i] - pos[j];
      for (int k = 0; k < 3; ++k) dr[k] -= L * std::round(dr[k] / L);
      const double rr = dr.norm();
      if (rr < 4.0) expected[std::max(0, static_cast<int>((rr - 1.0) / 0.02))] += 1;
    }
  const auto& g = r.arrays.at("g_r");
  for (int k = 0; k < 150; ++k) {
    const double r0 = 1.0 + 0.02 * k, r1 = r0 + 0.02;
    const double ideal = 0.5 * N * (N - 1.0) * 4.0 * std::numbers::pi / 3.0 * (r1 * r1 * r1 - r0 * r0 * r0) / (L * L * L);
    EXPECT_NEAR(g[k] * ideal, expected[k], 1e-9) << k;
  }
}

// ---- Heavy tails: the density of |v12.n| near 0 and the verdicts (diagnose_heavy_tails) --------

namespace {

// P_log10_gn of n collisions with F(x) = P(|v12.n|/v_E < x) = x^gamma on [0, 1] (density
// p(x) ~ x^(gamma - 1)), fixed seed.
Histogram synthetic_log10_gn(double gamma, int n, std::uint64_t seed) {
  Histogram h(MomentsObserver<2>::kLogLo, MomentsObserver<2>::kLogHi, MomentsObserver<2>::kLogBins);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < n; ++i) h.add(std::log10(std::pow(u(rng), 1.0 / gamma)));
  return h;
}

// A point with the 1/v12 moments and P_log10_g = h (P_log10_gn linear near 0, so that the
// 1/|v12.n| verdicts stay out of the way).
PointResult point_with_g(const Histogram& h) {
  PointResult p;
  for (const char* name : {"B_0_1", "b_0_1", "B_0_4", "B_1_1", "B_0_0"}) p.merged.series[name] = {1.0, 2.0};
  p.merged.histograms["P_log10_g"] = h;
  return p;
}

PointResult point_with(const Histogram& h) {
  PointResult p;
  for (const char* name : {"B_0_0", "b_0_0", "B_0_0_cut0p01", "chi_minus", "c1c2_dyn", "B_1_1"})
    p.merged.series[name] = {1.0, 2.0};
  p.merged.histograms["P_log10_gn"] = h;
  return p;
}

}  // namespace

// The fitted exponent beta of p(x) ~ x^beta agrees with the true one within 3 SE, and the SE is
// what the rule needs (well below 0.25).
TEST(HeavyTails, FitRecoversTheExponent) {
  for (double gamma : {1.0, 1.5, 2.0, 3.0}) {
    const SmallSpeedExponent f = fit_small_speed_exponent(synthetic_log10_gn(gamma, 1000000, 3));
    ASSERT_TRUE(f.fitted) << gamma;
    std::printf("  gamma = %.1f: beta = %.4f +- %.4f below %g (%llu counts)\n", gamma, f.beta, f.beta_stderr, f.x_fit,
                static_cast<unsigned long long>(f.fit_counts));
    EXPECT_NEAR(f.beta, gamma - 1.0, 3.0 * f.beta_stderr) << gamma;
    EXPECT_LT(f.beta_stderr, 0.1) << gamma;
    EXPECT_GE(f.fit_counts, kFitCounts) << gamma;
  }
}

// A linear density (molecular chaos) converges with a meaningful error bar; a flat one diverges
// (log) and so do its error bars; 0 < beta < 1 converges with an infinite variance; too few counts
// below 0.1 v_E are undetermined. Only the averages of 1/|v12.n| get a verdict, and the cut
// variants of a divergent one are marked cutoff-dependent (their error bars stand).
TEST(HeavyTails, VerdictsOnSyntheticDensities) {
  const Verdicts linear = diagnose(point_with(synthetic_log10_gn(2.0, 200000, 5)));
  ASSERT_TRUE(linear.contains("B_0_0"));
  EXPECT_TRUE(has_status(linear.at("B_0_0"), "converged"));
  EXPECT_TRUE(linear.at("B_0_0").stderr_meaningful);
  EXPECT_NE(linear.at("B_0_0").reason.find("beta = "), std::string::npos);
  EXPECT_FALSE(linear.contains("B_1_1"));
  EXPECT_FALSE(linear.contains("B_0_0_cut0p01"));

  const Verdicts flat = diagnose(point_with(synthetic_log10_gn(1.0, 200000, 5)));
  for (const char* name : {"B_0_0", "b_0_0", "chi_minus", "c1c2_dyn"}) {
    ASSERT_TRUE(flat.contains(name)) << name;
    EXPECT_TRUE(has_status(flat.at(name), "divergent")) << name;
    EXPECT_FALSE(flat.at(name).stderr_meaningful) << name;
  }
  ASSERT_TRUE(flat.contains("B_0_0_cut0p01"));
  EXPECT_TRUE(has_status(flat.at("B_0_0_cut0p01"), "cutoff-dependent"));
  EXPECT_TRUE(flat.at("B_0_0_cut0p01").stderr_meaningful);

  const Verdicts half = diagnose(point_with(synthetic_log10_gn(1.5, 200000, 5)));
  EXPECT_TRUE(has_status(half.at("B_0_0"), "infinite variance"));
  EXPECT_FALSE(half.at("B_0_0").stderr_meaningful);
  EXPECT_TRUE(has_status(half.at("B_0_0_cut0p01"), "cutoff-dependent"));

  const Verdicts few = diagnose(point_with(synthetic_log10_gn(2.0, 5000, 5)));  // ~50 below 0.1
  EXPECT_TRUE(has_status(few.at("B_0_0"), "undetermined"));
  EXPECT_FALSE(few.at("B_0_0").stderr_meaningful);

  PointResult none = point_with(Histogram{});
  none.merged.histograms.clear();
  EXPECT_TRUE(has_status(diagnose(none).at("B_0_0"), "undetermined"));

  // The summary shows the divergent value with its status, not with "+-".
  PointResult shown = point_with(synthetic_log10_gn(1.0, 200000, 5));
  const std::string json = summary_json({shown});
  EXPECT_NE(json.find("\"B_0_0\":{\"mean\":1.5,\"stderr\":0.5,\"status\":\"divergent\""), std::string::npos) << json;
  // Flagged statistics sharing a diagnosis are listed on one line: "  B_0_0, B_1_0, ...: divergent (...)".
  const std::string table = summary_table({shown});
  const std::size_t line = table.find("\n  B_0_0");
  ASSERT_NE(line, std::string::npos) << table;
  EXPECT_NE(table.substr(line, table.find('\n', line + 1) - line).find(": divergent ("), std::string::npos) << table;
}

// The 1/v12 moments B_0_m, b_0_m (m >= 1) lose their error bar only when the density of v12 near 0
// is shown to be heavy (beta < 1 by 2 SE): a density ~ v12^0.5 gives "infinite variance", a flat
// one "divergent"; the chaos density (~ v12^2 in 2D), or too few counts to fit, gives no verdict.
TEST(HeavyTails, InverseRelativeSpeedVerdicts) {
  const Verdicts half = diagnose(point_with_g(synthetic_log10_gn(1.5, 200000, 9)));
  for (const char* name : {"B_0_1", "b_0_1", "B_0_4"}) {
    ASSERT_TRUE(half.contains(name)) << name;
    EXPECT_TRUE(has_status(half.at(name), "infinite variance")) << name;
    EXPECT_FALSE(half.at(name).stderr_meaningful) << name;
    EXPECT_NE(half.at(name).reason.find("density of v12 ~"), std::string::npos) << name;
  }
  EXPECT_FALSE(half.contains("B_1_1"));
  EXPECT_TRUE(has_status(diagnose(point_with_g(synthetic_log10_gn(1.0, 200000, 9))).at("B_0_1"), "divergent"));
  EXPECT_FALSE(diagnose(point_with_g(synthetic_log10_gn(3.0, 200000, 9))).contains("B_0_1"));
  EXPECT_FALSE(diagnose(point_with_g(synthetic_log10_gn(1.5, 2000, 9))).contains("B_0_1"));  // ~63 below 0.1
}

// The histogram merges exactly, so the verdict of a point does not depend on how its collisions
// were split among replicas: two halves give the verdict of the whole.
TEST(HeavyTails, MergedHalvesGiveTheVerdictOfTheWhole) {
  const Histogram a = synthetic_log10_gn(1.0, 100000, 7), b = synthetic_log10_gn(1.0, 100000, 8);
  Histogram whole = a;
  whole.merge(b);
  Report ra, rb;
  ra.histograms["P_log10_gn"] = a;
  rb.histograms["P_log10_gn"] = b;
  ra.merge(rb);
  EXPECT_EQ(ra.histograms.at("P_log10_gn"), whole);
  const Verdicts v1 = diagnose(point_with(ra.histograms.at("P_log10_gn"))), v2 = diagnose(point_with(whole));
  EXPECT_EQ(v1.at("B_0_0").reason, v2.at("B_0_0").reason);
}
