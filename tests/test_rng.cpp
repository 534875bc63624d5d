// Random streams: distinct per (seed, point, replica, purpose), statistically sound, restorable.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

#include "kickgas/rng.hpp"

using namespace kickgas;

TEST(RandomStream, KeysGiveDistinctStreams) {
  std::set<std::uint64_t> firsts;
  for (std::uint64_t seed : {1u, 2u})
    for (std::uint32_t point : {0u, 1u})
      for (std::uint32_t replica : {0u, 1u, 7u})
        for (auto purpose : {StreamPurpose::InitialVelocities, StreamPurpose::SynchronousKicks}) {
          RandomStream s({seed, point, replica}, purpose);
          firsts.insert(static_cast<std::uint64_t>(s.uniform() * 0x1.0p53));
        }
  EXPECT_EQ(firsts.size(), 24u);
}

TEST(RandomStream, SameKeySameNumbers) {
  RandomStream a({5, 1, 2}, StreamPurpose::SynchronousKicks), b({5, 1, 2}, StreamPurpose::SynchronousKicks);
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(a.normal(), b.normal());
}

// The bulk path must give exactly the numbers of one-at-a-time calls, across block reseeds
// (every 4096 words) and the ziggurat's rare paths (about 1% of deviates, so ~600 here).
TEST(RandomStream, FillNormalEqualsRepeatedCalls) {
  RandomStream a({9, 2, 1}, StreamPurpose::SynchronousKicks), b({9, 2, 1}, StreamPurpose::SynchronousKicks);
  std::vector<double> bulk(60000);
  std::size_t done = 0, chunk = 1;
  while (done < bulk.size()) {  // chunks of 1, 2, 3, ... deviates
    const std::size_t n = std::min(chunk++, bulk.size() - done);
    a.fill_normal(bulk.data() + done, n, 0.5);
    done += n;
  }
  for (std::size_t k = 0; k < bulk.size(); ++k) ASSERT_EQ(bulk[k], 0.5 * b.normal()) << "deviate " << k;
  EXPECT_EQ(a.state().counter, b.state().counter);
  EXPECT_EQ(a.state().word_index, b.state().word_index);
}

TEST(RandomStream, RestoredStateContinuesTheSequence) {
  RandomStream a({3, 0, 0}, StreamPurpose::SynchronousKicks);
  for (int i = 0; i < 37; ++i) a.normal();
  a.uniform();
  const auto st = a.state();
  std::vector<double> expected;
  for (int i = 0; i < 50; ++i) expected.push_back(a.normal());
  RandomStream b({3, 0, 0}, StreamPurpose::SynchronousKicks);
  b.restore(st);
  for (int i = 0; i < 50; ++i) ASSERT_EQ(b.normal(), expected[i]);
}

// Moments of 1e6 normals: tolerances are 5 standard errors of each estimator
// (mean: 1/sqrt(n); variance: sqrt(2/n); fourth moment: sqrt(96/n)).
TEST(RandomStream, NormalMoments) {
  RandomStream s({11, 0, 0}, StreamPurpose::SynchronousKicks);
  const int n = 1000000;
  double m1 = 0, m2 = 0, m4 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = s.normal();
    m1 += x; m2 += x * x; m4 += x * x * x * x;
  }
  m1 /= n; m2 /= n; m4 /= n;
  EXPECT_NEAR(m1, 0.0, 5.0 / std::sqrt(n));
  EXPECT_NEAR(m2, 1.0, 5.0 * std::sqrt(2.0 / n));
  EXPECT_NEAR(m4, 3.0, 5.0 * std::sqrt(96.0 / n));
}

// Chi-square of 100 equal bins of 1e6 uniforms, and of the correlation between two streams
// that differ only in the replica: 99 degrees of freedom, the 0.9999 quantile is about 157.
TEST(RandomStream, UniformChiSquareAndIndependentReplicas) {
  const int bins = 100, n = 1000000;
  RandomStream a({1, 0, 0}, StreamPurpose::SynchronousKicks), b({1, 0, 1}, StreamPurpose::SynchronousKicks);
  std::vector<double> ca(bins, 0.0), cab(bins, 0.0);
  double cross = 0.0;
  for (int i = 0; i < n; ++i) {
    const double x = a.uniform(), y = b.uniform();
    ASSERT_GT(x, 0.0);
    ASSERT_LT(x, 1.0);
    ca[static_cast<int>(x * bins)] += 1;
    cab[static_cast<int>(std::fmod(x + y, 1.0) * bins)] += 1;
    cross += (x - 0.5) * (y - 0.5);
  }
  auto chi2 = [&](const std::vector<double>& c) {
    double s = 0.0, e = static_cast<double>(n) / bins;
    for (double v : c) s += (v - e) * (v - e) / e;
    return s;
  };
  EXPECT_LT(chi2(ca), 157.0);
  EXPECT_LT(chi2(cab), 157.0);
  // correlation coefficient: standard error 1/sqrt(n), 5 of them allowed
  EXPECT_LT(std::abs(cross / n * 12.0), 5.0 / std::sqrt(n));
}
