// The bridge engine's first sweep stage for disks (chord_sweep.hpp): every kernel gives the
// indices the engine's own expressions give (minimum_image, Eigen's squaredNorm and dot), in order.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <vector>

#include "kickgas/chord_sweep.hpp"
#include "kickgas/kinematics.hpp"
#include "kickgas/vec.hpp"

using namespace kickgas;

namespace {

struct alignas(64) Body {  // the layout of PathWindow<., 2>::Body
  Vec<2> a, chord;
  double root_dev, coll_time;
  int partner;
  std::uint32_t partner_count;
};

// The engine's loop (BridgeEngine::sweep_listed for spheres, written for disks).
std::vector<std::uint32_t> engine_loop(const std::vector<Body>& body, const std::vector<std::int32_t>& pairs, double box,
                                       double span, double margin) {
  std::vector<std::uint32_t> kept;
  for (std::size_t p = 0; p < pairs.size() / 2; ++p) {
    const int i = std::min(pairs[2 * p], pairs[2 * p + 1]), j = std::max(pairs[2 * p], pairs[2 * p + 1]);
    const Body& b = body[i];
    const Body& c = body[j];
    const Vec<2> r = minimum_image<2>(b.a - c.a, box, 1.0 / box);
    const double reach = 1.0 + b.root_dev + c.root_dev + margin;
    const double gap = r.squaredNorm() - reach * reach, along = r.dot(b.chord - c.chord);
    if ((gap <= 0.0) || (along < 0.0 && gap <= -2.0 * along * span)) kept.push_back(static_cast<std::uint32_t>(p));
  }
  return kept;
}

}  // namespace

TEST(ChordSweep2D, KernelsGiveTheEnginesIndices) {
  static_assert(sizeof(Body) == 64);
  std::mt19937_64 rng(5);
  const double box = 40.0, span = 0.06, margin = 1e-9;
  std::uniform_real_distribution<double> at(0.0, box), unit(-1.0, 1.0), dev(0.0, 0.3);
  std::vector<Body> body(600);
  for (auto& b : body) b = {Vec<2>(at(rng), at(rng)), Vec<2>(unit(rng), unit(rng)), dev(rng), 0.0, -1, 0};
  int kernels = 0;
  for (std::size_t count : {0u, 1u, 7u, 8u, 9u, 15u, 16u, 1000u, 20001u}) {
    std::vector<std::int32_t> pairs(2 * count);
    std::uniform_int_distribution<int> particle(0, static_cast<int>(body.size()) - 1);
    for (std::size_t p = 0; p < count; ++p) {
      const int i = particle(rng);
      // Mostly near pairs (within a few sigma, some across the box's edge), some far.
      Vec<2> near = body[i].a + 2.5 * Vec<2>(unit(rng), unit(rng));
      int j = particle(rng);
      if (p % 4 != 0) {
        body[j].a = wrapped_into_box<2>(near, box, 1.0 / box);
        if (j == i) j = (i + 1) % static_cast<int>(body.size());
      }
      pairs[2 * p] = i, pairs[2 * p + 1] = j;
    }
    const std::vector<std::uint32_t> want = engine_loop(body, pairs, box, span, margin);
    if (count >= 1000) {
      EXPECT_GT(want.size(), 10u) << "some pairs pass";
      EXPECT_LT(want.size(), count) << "some fail";
    }
    for (auto kernel : {ChordSweep2D::Kernel::Portable, ChordSweep2D::Kernel::Avx512}) {
      if (!ChordSweep2D::kernel_available(kernel)) continue;
      ++kernels;
      std::vector<std::uint32_t> kept(count + 16, 0xffffffffu);
      ChordSweep2D s;
      s.bodies = body.data()->a.data();
      s.pairs = pairs.data();
      s.count = count;
      s.box = box, s.inv_box = 1.0 / box, s.span = span, s.margin = margin;
      s.kept = kept.data();
      kept.resize(s.run(kernel));
      EXPECT_EQ(kept, want) << "kernel " << static_cast<int>(kernel) << " count " << count;
    }
  }
  EXPECT_GE(kernels, 9);
}
