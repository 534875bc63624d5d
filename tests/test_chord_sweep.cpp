// The bridge engine's first sweep stage for disks (chord_sweep.hpp): every kernel gives the
// indices the engine's own expressions give (minimum_image, Eigen's squaredNorm and dot), in order.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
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

// Chord (kinematics.hpp), the bridge search's half test: for one chord and a growing reach it
// answers exactly as chord_may_touch, and once yes, yes for every larger reach (so the search
// may try the bare contact distance before adding the bounds). The half's chord in its own time
// (displacement d over [0, 1] instead of velocity d / T over [0, T]) rounds differently: where the
// two disagree, the chord's exact closest distance lies within rounding of the reach.
template <int D>
void expect_chord_answers() {
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> at(-3.0, 3.0), time(1e-3, 2.0), bound(0.0, 0.3);
  int agree = 0, touched = 0, rescaled_differs = 0;
  for (int n = 0; n < 200000; ++n) {
    Vec<D> r, w;
    for (int k = 0; k < D; ++k) r[k] = at(rng), w[k] = at(rng);
    if (n % 7 == 0) w = -r * (1.0 / time(rng));  // (a chord aimed at the partner: closest point inside)
    const double span = time(rng);
    if (n % 5 == 0) {  // (a chord whose closest distance is the bare reach, to rounding)
      const double y = at(rng), t0 = span * (0.1 + 0.8 * std::fabs(at(rng)) / 3.0);
      r = Vec<D>::Zero(), w = Vec<D>::Zero();
      r[0] = (1.0 + 1e-9) * (1.0 + 1e-15 * std::round(4 * at(rng))), r[1] = -y * t0, w[1] = y;
    }
    Chord<D> chord(r, w, span), own_time(r, Vec<D>(w * span), 1.0);
    double reach = 1.0 + 1e-9;
    bool before = false;
    for (int stage = 0; stage < 3; ++stage) {
      const bool yes = chord.touches(reach);
      ASSERT_EQ(yes, chord_may_touch<D>(r, w, span, reach)) << "n " << n << " stage " << stage;
      ASSERT_TRUE(yes || !before) << "n " << n << ": a larger reach turned yes into no";
      if (own_time.touches(reach) != yes) {
        // The exact closest distance over the span, in long double, against the reach.
        long double b = 0, w2 = 0, r2 = 0;
        for (int k = 0; k < D; ++k) b += (long double)r[k] * w[k], w2 += (long double)w[k] * w[k], r2 += (long double)r[k] * r[k];
        long double s = std::clamp(-b / w2, 0.0L, (long double)span), d2 = 0;
        for (int k = 0; k < D; ++k) d2 += ((long double)r[k] + w[k] * s) * ((long double)r[k] + w[k] * s);
        EXPECT_NEAR((double)std::sqrt(d2), reach, 1e-12 * reach) << "n " << n;
        ++rescaled_differs;
      }
      agree += 1;
      touched += yes;
      before = yes;
      reach += bound(rng);
    }
  }
  std::printf("D = %d: %d answers, %d yes, %d where the rescaled chord answers otherwise\n", D, agree, touched,
              rescaled_differs);
  EXPECT_GT(touched, agree / 20);  // (both answers well represented)
  EXPECT_LT(touched, agree - agree / 20);
  EXPECT_LT(rescaled_differs, agree / 100);  // (rare: only at the threshold cases above)
}

TEST(Chord, AnswersAsChordMayTouchAtEveryReach) {
  expect_chord_answers<2>();
  expect_chord_answers<3>();
}
