// ExactSum: the same bits in any order and any split, and the exact sum correctly rounded.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "kickgas/exact_sum.hpp"

namespace kickgas {
namespace {

// Terms over many decades and both signs, built to cancel: each large term comes back negated.
std::vector<double> cancelling_terms(std::uint64_t seed, std::size_t n) {
  std::mt19937_64 gen(seed);
  std::uniform_real_distribution<double> mantissa(1.0, 2.0), decade(-40.0, 40.0);
  std::vector<double> v;
  for (std::size_t k = 0; k < n; ++k) {
    const double x = std::ldexp(mantissa(gen), static_cast<int>(decade(gen)));
    v.push_back(x);
    if (k % 3 == 0) v.push_back(-x);
    if (k % 5 == 0) v.push_back(-x * (1.0 + 0x1p-30));
  }
  return v;
}

// Reference: the values sorted by decreasing magnitude, summed in double-double (Knuth's TwoSum);
// hi + lo carries about 106 bits, so round(hi + lo) is the correctly rounded sum unless the exact
// sum lies within 2^-106 relative of a tie, which these random cases are not.
double double_double_sum(std::vector<double> v) {
  std::sort(v.begin(), v.end(), [](double a, double b) { return std::abs(a) > std::abs(b); });
  double hi = 0.0, lo = 0.0;
  for (double x : v) {
    const double s = hi + x;
    const double bp = s - hi;
    const double err = (hi - (s - bp)) + (x - bp);
    hi = s;
    lo += err;
    const double t = hi + lo;  // renormalise
    lo = lo - (t - hi);
    hi = t;
  }
  return hi + lo;
}

std::uint64_t bits(double x) { return std::bit_cast<std::uint64_t>(x); }

TEST(ExactSum, AnyOrderAndAnySplitGiveTheSameBits) {
  std::vector<double> v = cancelling_terms(7, 2000);
  const double whole = exact_sum(v);
  std::mt19937_64 gen(11);
  for (int trial = 0; trial < 20; ++trial) {
    std::shuffle(v.begin(), v.end(), gen);
    EXPECT_EQ(bits(exact_sum(v)), bits(whole));
    // Split into up to 7 parts, summed apart and merged in a shuffled order.
    std::vector<ExactSum> parts(1 + trial % 7);
    for (std::size_t k = 0; k < v.size(); ++k) parts[(k * 31 + static_cast<std::size_t>(trial)) % parts.size()].add(v[k]);
    std::shuffle(parts.begin(), parts.end(), gen);
    ExactSum merged;
    for (const auto& p : parts) merged.merge(p);
    EXPECT_EQ(bits(merged.value()), bits(whole));
  }
}

TEST(ExactSum, SaveAndLoadKeepTheSum) {
  for (double sign : {1.0, -1.0}) {
    ExactSum s;
    for (double x : cancelling_terms(3, 300)) s.add(sign * x);
    s.add(sign * 1e300);
    s.add(sign * 1e-300);
    ByteWriter w;
    s.save(w);
    EXPECT_LT(w.bytes.size(), 400u);  // the digits between 1e-300 and 1e300 only, not all 68
    ByteReader r(w.bytes.data(), w.bytes.size());
    ExactSum back;
    back.load(r);
    EXPECT_TRUE(back == s);
    EXPECT_EQ(bits(back.value()), bits(s.value()));
    back.merge(s);  // twice the sum, exactly
    EXPECT_EQ(bits(back.value()), bits(2.0 * s.value()));
  }
}

TEST(ExactSum, CorrectlyRoundedAgainstDoubleDouble) {
  for (std::uint64_t seed = 1; seed <= 30; ++seed) {
    const std::vector<double> v = cancelling_terms(seed, 500);
    EXPECT_EQ(bits(exact_sum(v)), bits(double_double_sum(v))) << "seed " << seed;
  }
}

TEST(ExactSum, CancellationThatPlainSummationLoses) {
  EXPECT_EQ(exact_sum(std::vector<double>{1e100, 1.0, -1e100}), 1.0);
  EXPECT_EQ(exact_sum(std::vector<double>{1.0, 1e-300, -1.0}), 1e-300);
  const double big = std::numeric_limits<double>::max();
  EXPECT_EQ(exact_sum(std::vector<double>{big, big, -big}), big);  // the partial sum is beyond the range
  EXPECT_EQ(exact_sum(std::vector<double>{big, big}), std::numeric_limits<double>::infinity());
  EXPECT_EQ(exact_sum(std::vector<double>{-big, -big}), -std::numeric_limits<double>::infinity());
}

TEST(ExactSum, TiesRoundToEven) {
  EXPECT_EQ(exact_sum(std::vector<double>{1.0, 0x1p-53}), 1.0);                          // tie, 1 is even
  EXPECT_EQ(exact_sum(std::vector<double>{1.0, 0x1p-53, 0x1p-200}), 1.0 + 0x1p-52);      // just above the tie
  EXPECT_EQ(exact_sum(std::vector<double>{1.0 + 0x1p-52, 0x1p-53}), 1.0 + 0x1p-51);      // tie, odd: up
  EXPECT_EQ(exact_sum(std::vector<double>{-1.0, -0x1p-53, -0x1p-200}), -1.0 - 0x1p-52);  // negative, symmetric
}

TEST(ExactSum, SubnormalsAndZero) {
  const double tiny = std::numeric_limits<double>::denorm_min();
  EXPECT_EQ(exact_sum(std::vector<double>{tiny, tiny, tiny}), 3 * tiny);
  EXPECT_EQ(exact_sum(std::vector<double>{0x1p-1022, -tiny}), 0x1p-1022 - tiny);
  EXPECT_EQ(exact_sum(std::vector<double>{}), 0.0);
  EXPECT_EQ(exact_sum(std::vector<double>{2.5, -2.5}), 0.0);
}

TEST(ExactSum, NonFiniteTerms) {
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(std::isnan(exact_sum(std::vector<double>{1.0, std::nan("")})));
  EXPECT_TRUE(std::isnan(exact_sum(std::vector<double>{inf, -inf})));
  EXPECT_EQ(exact_sum(std::vector<double>{inf, 1.0}), inf);
}

TEST(ExactSum, ManyLargeTermsStayExact) {
  // 2^21 terms with all 53 mantissa bits set: each digit they touch grows to about 2^53.
  ExactSum s;
  const double x = 0x1p1000 * (2.0 - 0x1p-52);
  for (int k = 0; k < (1 << 21); ++k) s.add(x);
  EXPECT_EQ(s.value(), std::ldexp(2.0 - 0x1p-52, 1021));
}

}  // namespace
}  // namespace kickgas
