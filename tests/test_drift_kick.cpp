// The vectorised drift-and-kick pass (drift_kick.hpp) against the engine's loop, written here
// with the engine's Eigen expressions: every kernel must give the same bits.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "kickgas/drift_kick.hpp"
#include "kickgas/setup.hpp"
#include "kickgas/vec.hpp"

using namespace kickgas;

namespace {

constexpr double kNeverHere = 1e300;

struct Record {  // the layout of Engine<2>::Particle
  Vec<2> x, v;
  double clock, coll_time, cross_time;
  int partner;
  std::uint32_t partner_count;
};
static_assert(sizeof(Record) == DriftKickDisks::kStride * sizeof(double));

struct Case {
  std::vector<Record> records;
  std::vector<Vec<2>> kicks;  // by label
  std::vector<int> label;     // n + 1
  double end, box;
};

Case make_case(std::size_t n, bool permuted, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> normal;
  Case c;
  c.box = 31.7;
  c.end = 0.013;
  c.records.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    Record& r = c.records[i];
    // A few particles near the walls and fast enough to leave the box in the window.
    const bool edge = i % 7 == 3;
    r.x = Vec<2>(edge ? 1e-3 * unit(rng) : c.box * unit(rng), edge ? c.box - 1e-3 * unit(rng) : c.box * unit(rng));
    r.v = Vec<2>(normal(rng), normal(rng)) * (edge ? 10.0 : 1.0);
    if (edge) r.v = Vec<2>(-std::abs(r.v[0]), std::abs(r.v[1]));
    r.clock = i % 3 == 0 ? 0.0 : c.end * unit(rng);
    r.coll_time = unit(rng);
    r.cross_time = unit(rng);
    r.partner = static_cast<int>(rng() % n);
    r.partner_count = static_cast<std::uint32_t>(rng());
  }
  c.kicks.resize(n);
  for (auto& k : c.kicks) k = 0.1 * Vec<2>(normal(rng), normal(rng));
  c.label.resize(n + 1);
  std::iota(c.label.begin(), c.label.end(), 0);
  if (permuted) std::shuffle(c.label.begin(), c.label.end() - 1, rng);
  return c;
}

struct Result {
  std::vector<Record> records;
  Vec<2> momentum;
  double energy, speed2;
  std::vector<int> outside;
};

// Engine::draw_kicks, then Engine::drift_pass<true, Prepare> with its Eigen expressions (the
// wraps left out: the kernels report the slots instead).
Result engine_loop(Case c, bool subtract_mean, bool clear_cross) {
  Vec<2> mean = Vec<2>::Zero();
  if (subtract_mean) {
    for (const auto& dv : c.kicks) mean += dv;
    mean = mean / static_cast<int>(c.kicks.size());
  }
  Result out;
  out.energy = 0.0;
  out.momentum = Vec<2>::Zero();
  out.speed2 = 0.0;
  for (std::size_t i = 0; i < c.records.size(); ++i) {
    Record& p = c.records[i];
    p.x += p.v * (c.end - p.clock);
    p.clock = 0.0;
    p.coll_time = kNeverHere;
    const bool inside = p.x[0] >= 0.0 && p.x[0] < c.box && p.x[1] >= 0.0 && p.x[1] < c.box;
    if (!inside) out.outside.push_back(static_cast<int>(i));
    const Vec<2> dv = c.kicks[c.label[i]] - mean;
    out.energy += p.v.dot(dv) + 0.5 * dv.squaredNorm();
    out.momentum += dv;
    p.v += dv;
    out.speed2 = std::max(out.speed2, p.v.squaredNorm());
    if (clear_cross) p.cross_time = kNeverHere;
  }
  out.records = c.records;
  return out;
}

Result kernel_pass(Case c, bool subtract_mean, bool clear_cross, DriftKickDisks::Kernel kernel) {
  std::vector<int> outside(c.records.size());
  DriftKickDisks pass;
  pass.records = c.records.data()->x.data();
  pass.n = c.records.size();
  pass.end = c.end, pass.box = c.box, pass.never = kNeverHere;
  pass.kicks = c.kicks.data()->data();
  pass.label = c.label.data();
  pass.subtract_mean = subtract_mean;
  pass.clear_cross = clear_cross;
  pass.outside = outside.data();
  pass.run(kernel);
  outside.resize(pass.outside_count);
  return {c.records, Vec<2>(pass.momentum[0], pass.momentum[1]), pass.energy, pass.speed2, outside};
}

void expect_same_bits(const Result& a, const Result& b) {
  ASSERT_EQ(a.records.size(), b.records.size());
  EXPECT_EQ(0, std::memcmp(a.records.data(), b.records.data(), a.records.size() * sizeof(Record)));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(a.energy), std::bit_cast<std::uint64_t>(b.energy));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(a.momentum[0]), std::bit_cast<std::uint64_t>(b.momentum[0]));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(a.momentum[1]), std::bit_cast<std::uint64_t>(b.momentum[1]));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(a.speed2), std::bit_cast<std::uint64_t>(b.speed2));
  EXPECT_EQ(a.outside, b.outside);
}

}  // namespace

TEST(DriftKickDisks, KernelsGiveTheEnginesBits) {
  using Kernel = DriftKickDisks::Kernel;
  int kernels_run = 0;
  for (Kernel kernel : {Kernel::Portable, Kernel::Avx2, Kernel::Avx512}) {
    if (!DriftKickDisks::kernel_available(kernel)) continue;
    ++kernels_run;
    // Sizes around the kernels' blocks of four, and one of the benchmark's.
    for (std::size_t n : {1u, 2u, 3u, 4u, 5u, 7u, 8u, 13u, 64u, 5041u})
      for (bool permuted : {false, true})
        for (bool subtract_mean : {true, false})
          for (bool clear_cross : {false, true}) {
            SCOPED_TRACE(testing::Message() << "kernel " << static_cast<int>(kernel) << " n " << n << " permuted "
                                            << permuted << " subtract_mean " << subtract_mean << " clear_cross "
                                            << clear_cross);
            const Case c = make_case(n, permuted, 1000 + n);
            const Result want = engine_loop(c, subtract_mean, clear_cross);
            expect_same_bits(kernel_pass(c, subtract_mean, clear_cross, kernel), want);
            if (n >= 64) {
              EXPECT_FALSE(want.outside.empty());  // (the wraps are exercised)
            }
          }
  }
  EXPECT_GE(kernels_run, 1);
}

TEST(CollectDue, KernelsGiveTheIndicesInOrder) {
  using Kernel = DriftKickDisks::Kernel;
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (std::size_t n : {0u, 1u, 15u, 16u, 17u, 31u, 33u, 100u, 5041u}) {
    std::vector<double> budget(n);
    for (auto& b : budget) {
      const double u = unit(rng);
      b = u < 0.1 ? -kNeverHere : u < 0.12 ? std::numeric_limits<double>::quiet_NaN() : unit(rng);
    }
    const double bound = 0.05;
    std::vector<int> want;
    for (std::size_t k = 0; k < n; ++k)
      if (!(bound < budget[k])) want.push_back(static_cast<int>(k));
    for (Kernel kernel : {Kernel::Portable, Kernel::Avx2, Kernel::Avx512}) {
      if (!DriftKickDisks::kernel_available(kernel)) continue;
      std::vector<int> due(n + 16, -1);
      due.resize(collect_due(budget.data(), n, bound, due.data(), kernel));
      EXPECT_EQ(due, want) << "kernel " << static_cast<int>(kernel) << " n " << n;
    }
  }
}

// The engine with its own loop ("scalar") and with the pass by each kernel this processor runs
// (DriftKickDisks::select, as KICKGAS_KICK_KERNEL): the same trajectories to the bit, at a K
// with a kick in most windows and one with many collisions between kicks, renumbered in memory
// (labels out of slot order) and not.
TEST(DriftKickDisks, EngineTrajectoriesTheSameWithAndWithoutThePass) {
  struct Trajectory {
    std::vector<double> xv;
    double time = 0.0;
    std::uint64_t collisions = 0, kicks = 0;
  };
  const auto run = [](double K, bool renumbered) {
    ModelParams m;
    m.N = 400;
    m.phi = 0.2;
    m.alpha = 0.9;
    m.kicks_per_collision = K;
    const StreamKey key{12, 0, 0};
    EngineConfig cfg = engine_config(m, RunControl{}, key);
    if (renumbered) cfg.sort_min_particles = 1, cfg.sort_interval = 0.5;
    const DerivedUnits units = derive_units(m);
    RandomStream velocity_stream(key, StreamPurpose::InitialVelocities);
    Engine<2> e(cfg, lattice_positions<2>(m.N, units.box_length, m.lattice),
                maxwellian_velocities<2>(m.N, 1.0, velocity_stream), key);
    while (e.collisions() < 4000) e.advance_window();
    Trajectory t;
    for (int i = 0; i < e.size(); ++i)
      for (int k = 0; k < 2; ++k) t.xv.push_back(e.positions()[i][k]), t.xv.push_back(e.velocities()[i][k]);
    t.time = e.time(), t.collisions = e.collisions(), t.kicks = e.kicks();
    return t;
  };
  for (const double K : {10.0, 1000.0})
    for (const bool renumbered : {false, true}) {
      ASSERT_TRUE(DriftKickDisks::select("scalar"));
      ASSERT_FALSE(DriftKickDisks::engine_pass());
      const Trajectory want = run(K, renumbered);
      EXPECT_GT(want.kicks, 10u);
      int kernels_run = 0;
      for (const char* name : {"portable", "avx2", "avx512"}) {
        if (!DriftKickDisks::select(name)) continue;
        ++kernels_run;
        ASSERT_TRUE(DriftKickDisks::engine_pass());
        SCOPED_TRACE(testing::Message() << "kernel " << name << " K " << K << " renumbered " << renumbered);
        const Trajectory got = run(K, renumbered);
        EXPECT_EQ(got.collisions, want.collisions);
        EXPECT_EQ(got.kicks, want.kicks);
        EXPECT_EQ(std::bit_cast<std::uint64_t>(got.time), std::bit_cast<std::uint64_t>(want.time));
        ASSERT_EQ(got.xv.size(), want.xv.size());
        EXPECT_EQ(0, std::memcmp(got.xv.data(), want.xv.data(), got.xv.size() * sizeof(double)));
      }
      EXPECT_GE(kernels_run, 1);
    }
  EXPECT_FALSE(DriftKickDisks::select("sse9"));
  EXPECT_TRUE(DriftKickDisks::select("auto"));
}
