// Random streams: distinct per (seed, point, replica, purpose), statistically sound, restorable.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

#include "kickgas/bulk_normals.hpp"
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

// BulkNormalStream, the kicks' generator: every kernel this processor runs gives the portable
// kernel's numbers, in pieces of any size (whole chunks go straight to the output, the rest
// through the buffer), through block reseeds (every 8192 deviates) and the rare paths (0.43 %
// of deviates, so ~260 here).
TEST(BulkNormalStream, KernelsAndPiecesGiveTheSameNumbers) {
  using Kernel = BulkNormalStream::Kernel;
  const StreamKey key{9, 2, 1};
  BulkNormalStream reference(key, StreamPurpose::SynchronousKicks, Kernel::Portable);
  std::vector<double> expected(60000);
  reference.fill_normal(expected.data(), expected.size(), 0.5);
  int kernels = 0;
  for (Kernel kernel : {Kernel::Portable, Kernel::Avx2, Kernel::Avx512}) {
    if (!BulkNormalStream::kernel_available(kernel)) continue;
    ++kernels;
    BulkNormalStream s(key, StreamPurpose::SynchronousKicks, kernel);
    std::vector<double> bulk(expected.size());
    std::size_t done = 0, piece = 1;
    while (done < bulk.size()) {  // pieces of 1, 2, 3, ... deviates, every 16th ~1500 more
      const std::size_t n = std::min(piece % 16 == 0 ? piece + 1500 : piece, bulk.size() - done);
      ++piece;
      s.fill_normal(bulk.data() + done, n, 0.5);
      done += n;
    }
    for (std::size_t k = 0; k < bulk.size(); ++k)
      ASSERT_EQ(bulk[k], expected[k]) << "kernel " << static_cast<int>(kernel) << ", deviate " << k;
    EXPECT_EQ(s.state().counter, reference.state().counter);
    EXPECT_EQ(s.state().used, reference.state().used);
  }
  EXPECT_GE(kernels, 1);
  EXPECT_EQ(BulkNormalStream::kernel_available(BulkNormalStream::best_kernel()), true);
}

// A restored state continues the sequence exactly: inside a chunk, at a chunk boundary (512),
// at a block boundary (8192) and in a later block; the restored stream's own state matches.
TEST(BulkNormalStream, RestoredStateContinuesTheSequence) {
  const StreamKey key{3, 0, 0};
  for (std::size_t used : {0u, 1u, 511u, 512u, 1000u, 8191u, 8192u, 8193u, 20000u}) {
    BulkNormalStream a(key, StreamPurpose::SynchronousKicks);
    std::vector<double> skipped(used + 1);
    a.fill_normal(skipped.data(), used, 1.0);
    const auto st = a.state();
    std::vector<double> expected(5000);
    a.fill_normal(expected.data(), expected.size(), 1.0);
    BulkNormalStream b(key, StreamPurpose::SynchronousKicks);
    b.normal();  // some other state, overwritten by restore
    b.restore(st);
    EXPECT_EQ(b.state().counter, st.counter);
    EXPECT_EQ(b.state().used, st.used);
    for (std::size_t k = 0; k < expected.size(); ++k) ASSERT_EQ(b.normal(), expected[k]) << "after " << used << ", deviate " << k;
  }
}

TEST(BulkNormalStream, KeysGiveDistinctStreams) {
  std::set<double> firsts;
  for (std::uint64_t seed : {1u, 2u})
    for (std::uint32_t point : {0u, 1u})
      for (std::uint32_t replica : {0u, 1u, 7u})
        for (auto purpose : {StreamPurpose::SynchronousKicks, StreamPurpose::PoissonKickValues}) {
          BulkNormalStream s({seed, point, replica}, purpose);
          firsts.insert(s.normal());
        }
  EXPECT_EQ(firsts.size(), 24u);
}

// The law of 2e7 deviates. Tolerances: 5 standard errors of each estimator (moment m_k of a
// standard normal: SE = sqrt((E x^2k - (E x^k)^2) / n)); the counts beyond 3.65, 4.0 (the
// outermost layers' wedges) and 4.5 (the tail beyond R = 4.039), 5 Poisson SE; the chi-square of 1000 bins of equal
// probability (999 degrees of freedom, 0.9999 quantile 1173.9); the largest gap between the
// binned empirical distribution function and Phi at the bin edges (a lower bound on the KS
// statistic, so at least as lenient: sqrt(n) D < 2.23 is the 0.9999 quantile); the correlation
// of deviates 1 apart (lanes) and 8 apart (steps of one lane), 5 SE = 5 / sqrt(n).
TEST(BulkNormalStream, Law) {
  const std::size_t n = 20000000, bins = 1000;
  BulkNormalStream s({11, 0, 0}, StreamPurpose::SynchronousKicks);
  const auto Phi = [](double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); };
  std::vector<double> edges(bins - 1);  // Phi(edges[j]) = (j + 1) / bins, by bisection
  for (std::size_t j = 0; j < edges.size(); ++j) {
    double lo = -8.0, hi = 8.0;
    const double p = static_cast<double>(j + 1) / bins;
    for (int it = 0; it < 60; ++it) (Phi(0.5 * (lo + hi)) < p ? lo : hi) = 0.5 * (lo + hi);
    edges[j] = 0.5 * (lo + hi);
  }
  std::vector<double> count(bins, 0.0), x(4096);
  double m1 = 0, m2 = 0, m3 = 0, m4 = 0, m6 = 0, lag1 = 0, lag8 = 0, previous[8] = {};
  double tail365 = 0, tail40 = 0, tail45 = 0, tail_positive = 0;
  for (std::size_t done = 0; done < n; done += x.size()) {
    s.fill_normal(x.data(), x.size(), 1.0);
    for (std::size_t k = 0; k < x.size(); ++k) {
      const double v = x[k], v2 = v * v;
      m1 += v; m2 += v2; m3 += v2 * v; m4 += v2 * v2; m6 += v2 * v2 * v2;
      lag1 += v * previous[(k + 7) % 8];
      lag8 += v * previous[k % 8];
      previous[k % 8] = v;
      if (std::abs(v) > 3.65) ++tail365, tail_positive += v > 0 ? 1.0 : 0.0;
      if (std::abs(v) > 4.0) ++tail40;
      if (std::abs(v) > 4.5) ++tail45;
      count[std::upper_bound(edges.begin(), edges.end(), v) - edges.begin()] += 1;
    }
  }
  const double nd = static_cast<double>(n);
  EXPECT_NEAR(m1 / nd, 0.0, 5.0 * std::sqrt(1.0 / nd));
  EXPECT_NEAR(m2 / nd, 1.0, 5.0 * std::sqrt(2.0 / nd));
  EXPECT_NEAR(m3 / nd, 0.0, 5.0 * std::sqrt(15.0 / nd));
  EXPECT_NEAR(m4 / nd, 3.0, 5.0 * std::sqrt(96.0 / nd));
  EXPECT_NEAR(m6 / nd, 15.0, 5.0 * std::sqrt(10170.0 / nd));
  EXPECT_NEAR(lag1 / nd, 0.0, 5.0 / std::sqrt(nd));
  EXPECT_NEAR(lag8 / nd, 0.0, 5.0 / std::sqrt(nd));
  const double p365 = std::erfc(3.65 / std::sqrt(2.0)), p40 = std::erfc(4.0 / std::sqrt(2.0)),
               p45 = std::erfc(4.5 / std::sqrt(2.0));
  EXPECT_NEAR(tail365, nd * p365, 5.0 * std::sqrt(nd * p365));  // ~5240 +- 72
  EXPECT_NEAR(tail40, nd * p40, 5.0 * std::sqrt(nd * p40));     // ~1270 +- 36
  EXPECT_NEAR(tail45, nd * p45, 5.0 * std::sqrt(nd * p45));     // ~136 +- 12
  EXPECT_NEAR(tail_positive, 0.5 * tail365, 5.0 * 0.5 * std::sqrt(tail365));
  double chi2 = 0.0, cumulative = 0.0, ks = 0.0;
  const double expected = nd / bins;
  for (std::size_t j = 0; j < bins; ++j) {
    chi2 += (count[j] - expected) * (count[j] - expected) / expected;
    cumulative += count[j];
    ks = std::max(ks, std::abs(cumulative / nd - static_cast<double>(j + 1) / bins));
  }
  EXPECT_LT(chi2, 1173.9);
  EXPECT_LT(std::sqrt(nd) * ks, 2.23);
}

// RandomStream::normals_at (the bridge engine's midpoints, drawn in any order): the same numbers
// for the same counter, others for the next counter and for another key; the law of 4.5e6
// deviates from calls of 6 (both Philox blocks, the second half used) and of 4: moments and
// tails within 5 standard errors, the products of neighbours within a call (including across
// the blocks, 3 and 4) within 5 standard errors of 0, and the chi-square of 100 equal bins.
TEST(RandomStream, NormalsAtLaw) {
  const RandomStream s({11, 0, 0}, StreamPurpose::BridgeRefinements);
  const RandomStream other({11, 0, 1}, StreamPurpose::BridgeRefinements);
  double a[6], b[6], c[6], d[6];
  s.normals_at(12345, a, 6);
  s.normals_at(12345, b, 6);
  s.normals_at(12346, c, 6);
  other.normals_at(12345, d, 6);
  for (int k = 0; k < 6; ++k) {
    EXPECT_EQ(a[k], b[k]);
    EXPECT_NE(a[k], c[k]);
    EXPECT_NE(a[k], d[k]);
  }
  const auto Phi = [](double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); };
  std::vector<double> edges(99);
  for (std::size_t j = 0; j < edges.size(); ++j) {
    double lo = -8.0, hi = 8.0;
    for (int it = 0; it < 60; ++it) (Phi(0.5 * (lo + hi)) < static_cast<double>(j + 1) / 100.0 ? lo : hi) = 0.5 * (lo + hi);
    edges[j] = 0.5 * (lo + hi);
  }
  std::vector<double> count(100, 0.0);
  double n = 0, m1 = 0, m2 = 0, m4 = 0, tail = 0, pairs = 0, products = 0, across = 0;
  const std::uint64_t calls = 500000;
  for (std::uint64_t counter = 0; counter < 2 * calls; ++counter) {
    const int m = counter < calls ? 6 : 4;
    double z[6];
    s.normals_at(counter << 20 | 7, z, m);  // (counters shaped like the engine's: high bits vary)
    for (int k = 0; k < m; ++k) {
      const double v = z[k], v2 = v * v;
      n += 1, m1 += v, m2 += v2, m4 += v2 * v2;
      tail += std::abs(v) > 3.65;  // (beyond the ziggurat's base strip: the rare path)
      count[std::upper_bound(edges.begin(), edges.end(), v) - edges.begin()] += 1;
      if (k > 0) pairs += 1, products += z[k - 1] * v;
    }
    if (m == 6) across += z[3] * z[4];
  }
  EXPECT_NEAR(m1 / n, 0.0, 5.0 * std::sqrt(1.0 / n));
  EXPECT_NEAR(m2 / n, 1.0, 5.0 * std::sqrt(2.0 / n));
  EXPECT_NEAR(m4 / n, 3.0, 5.0 * std::sqrt(96.0 / n));
  const double p = std::erfc(3.65 / std::sqrt(2.0));
  EXPECT_NEAR(tail, n * p, 5.0 * std::sqrt(n * p));  // ~1180 +- 34
  EXPECT_NEAR(products / pairs, 0.0, 5.0 / std::sqrt(pairs));
  EXPECT_NEAR(across / calls, 0.0, 5.0 / std::sqrt(static_cast<double>(calls)));
  double chi2 = 0.0;
  for (double k : count) chi2 += (k - n / 100) * (k - n / 100) / (n / 100);
  EXPECT_LT(chi2, 157.0);  // 99 degrees of freedom: the 0.9999 quantile
}
