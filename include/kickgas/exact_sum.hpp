#pragma once
// The exact sum of doubles, rounded once: a fixed-point superaccumulator over the whole double
// range, so that a sum never depends on the order of its terms or on how they were split between
// processes. The ensemble reduction (src/results.cpp) forms every floating-point sum of a point
// with it, which keeps the results bit-identical whatever the number of ranks.
//
// The exact sum is held as an integer multiple of 2^-1074 (the smallest subnormal) in 68 signed
// digits of radix 2^32 (bits 0 .. 2175: the largest double, 2^1024, needs bit 2098; the rest is
// headroom for carries). add() touches three digits; the carries are propagated every 2^30 terms
// (each digit then holds less than 2^63). merge() adds two accumulators digit by digit, exactly.
// value() rounds the exact sum to the nearest double, ties to even (IEEE round-to-nearest);
// a sum beyond the double range is +-inf. NaN terms give NaN, and so do +inf and -inf together.
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>

#include "kickgas/bytes.hpp"

namespace kickgas {

__extension__ typedef unsigned __int128 ExactSumWide;  // GCC and Clang

class ExactSum {
 public:
  static constexpr int kDigits = 68;
  static constexpr int kDigitBits = 32;

  void add(double x) {
    if (!std::isfinite(x)) {
      if (std::isnan(x)) nan_ = true;
      else if (x > 0) pos_inf_ = true;
      else neg_inf_ = true;
      return;
    }
    const auto bits = std::bit_cast<std::uint64_t>(x);
    const int biased = static_cast<int>((bits >> 52) & 0x7ff);
    std::uint64_t mantissa = bits & ((std::uint64_t{1} << 52) - 1);
    if (mantissa == 0 && biased == 0) return;  // +-0
    if (biased != 0) mantissa |= std::uint64_t{1} << 52;
    // x = +-mantissa * 2^(position - 1074)
    const int position = biased == 0 ? 0 : biased - 1;
    const int digit = position / kDigitBits;
    const ExactSumWide shifted = static_cast<ExactSumWide>(mantissa) << (position % kDigitBits);
    const auto part = [&](int k) { return static_cast<std::int64_t>((shifted >> (kDigitBits * k)) & kDigitMask); };
    if (bits >> 63) {
      for (int k = 0; k < 3; ++k) digits_[static_cast<std::size_t>(digit + k)] -= part(k);
    } else {
      for (int k = 0; k < 3; ++k) digits_[static_cast<std::size_t>(digit + k)] += part(k);
    }
    if (++pending_ >= kCarryInterval) normalize();
  }

  void merge(const ExactSum& other) {
    ExactSum o = other;
    o.normalize();
    normalize();
    for (int k = 0; k < kDigits; ++k) digits_[static_cast<std::size_t>(k)] += o.digits_[static_cast<std::size_t>(k)];
    normalize();
    nan_ = nan_ || o.nan_;
    pos_inf_ = pos_inf_ || o.pos_inf_;
    neg_inf_ = neg_inf_ || o.neg_inf_;
  }

  // The exact sum rounded to the nearest double (ties to even).
  double value() const {
    if (nan_ || (pos_inf_ && neg_inf_)) return std::numeric_limits<double>::quiet_NaN();
    if (pos_inf_) return std::numeric_limits<double>::infinity();
    if (neg_inf_) return -std::numeric_limits<double>::infinity();
    bool negative = false;
    const ExactSum m = magnitude(negative);
    int top = kDigits - 1;
    while (top >= 0 && m.digits_[static_cast<std::size_t>(top)] == 0) --top;
    if (top < 0) return 0.0;
    // The three digits from the top (96 bits, of which at least 65 significant) and whether any
    // bit below them is set.
    const auto digit = [&](int k) -> ExactSumWide {
      return k < 0 ? 0 : static_cast<ExactSumWide>(static_cast<std::uint64_t>(m.digits_[static_cast<std::size_t>(k)]));
    };
    const ExactSumWide window = (digit(top) << 64) | (digit(top - 1) << 32) | digit(top - 2);
    bool sticky = false;
    for (int k = 0; k < top - 2; ++k) sticky = sticky || m.digits_[static_cast<std::size_t>(k)] != 0;
    const int window_exponent = (top - 2) * kDigitBits - 1074;  // of the window's lowest bit
    const int length = 128 - count_leading_zeros(window);
    // Drop the bits below the 53 kept, or below 2^-1074 for a subnormal result (never fewer than 12).
    const int drop = std::max(length - 53, -1074 - window_exponent);
    std::uint64_t kept = static_cast<std::uint64_t>(window >> drop);
    const ExactSumWide rest = window & ((static_cast<ExactSumWide>(1) << drop) - 1);
    const ExactSumWide half = static_cast<ExactSumWide>(1) << (drop - 1);
    if (rest > half || (rest == half && (sticky || (kept & 1)))) ++kept;
    const double magnitude = std::ldexp(static_cast<double>(kept), window_exponent + drop);
    return negative ? -magnitude : magnitude;
  }

  bool operator==(const ExactSum& o) const {
    ExactSum a = *this, b = o;
    a.normalize();
    b.normalize();
    return a.digits_ == b.digits_ && a.nan_ == b.nan_ && a.pos_inf_ == b.pos_inf_ && a.neg_inf_ == b.neg_inf_;
  }

  // A short record: the flags and sign, then the magnitude's non-zero digits (a sum of doubles
  // of similar size has a few), so the reduction's messages stay small.
  void save(ByteWriter& out) const {
    bool negative = false;
    const ExactSum m = magnitude(negative);
    int lo = 0, hi = kDigits - 1;
    while (hi >= 0 && m.digits_[static_cast<std::size_t>(hi)] == 0) --hi;
    while (lo < hi && m.digits_[static_cast<std::size_t>(lo)] == 0) ++lo;
    out.put<std::uint8_t>(static_cast<std::uint8_t>((nan_ ? 1 : 0) | (pos_inf_ ? 2 : 0) | (neg_inf_ ? 4 : 0) |
                                                    (negative ? 8 : 0)));
    out.put<std::uint8_t>(static_cast<std::uint8_t>(lo));
    out.put<std::uint8_t>(static_cast<std::uint8_t>(hi + 1 - lo));
    for (int k = lo; k <= hi; ++k) out.put<std::uint32_t>(static_cast<std::uint32_t>(m.digits_[static_cast<std::size_t>(k)]));
  }
  void load(ByteReader& in) {
    const auto flags = in.get<std::uint8_t>();
    const int lo = in.get<std::uint8_t>(), count = in.get<std::uint8_t>();
    if (lo + count > kDigits) throw std::runtime_error("ExactSum: corrupt record");
    digits_.fill(0);
    const std::int64_t sign = (flags & 8) ? -1 : 1;
    for (int k = lo; k < lo + count; ++k) digits_[static_cast<std::size_t>(k)] = sign * in.get<std::uint32_t>();
    nan_ = flags & 1;
    pos_inf_ = flags & 2;
    neg_inf_ = flags & 4;
    pending_ = 0;
  }

 private:
  static constexpr std::int64_t kDigitMask = (std::int64_t{1} << kDigitBits) - 1;
  static constexpr int kCarryInterval = 1 << 30;

  static int count_leading_zeros(ExactSumWide v) {
    const auto high = static_cast<std::uint64_t>(v >> 64);
    return high ? std::countl_zero(high) : 64 + std::countl_zero(static_cast<std::uint64_t>(v));
  }

  // |sum| in normal form (every digit in [0, 2^32)), and whether the sum is negative.
  ExactSum magnitude(bool& negative) const {
    ExactSum m = *this;
    m.normalize();
    negative = m.digits_[kDigits - 1] < 0;
    if (negative) {
      for (auto& d : m.digits_) d = -d;
      m.normalize();
    }
    return m;
  }
  // Every digit but the top one into [0, 2^32); the top one keeps the sign.
  void normalize() {
    for (int k = 0; k + 1 < kDigits; ++k) {
      const std::int64_t carry = digits_[static_cast<std::size_t>(k)] >> kDigitBits;  // floor division
      digits_[static_cast<std::size_t>(k)] -= carry * (std::int64_t{1} << kDigitBits);
      digits_[static_cast<std::size_t>(k + 1)] += carry;
    }
    pending_ = 0;
  }

  std::array<std::int64_t, kDigits> digits_{};
  int pending_ = 0;  // terms added since the last normalize
  bool nan_ = false, pos_inf_ = false, neg_inf_ = false;
};

// The correctly rounded sum of values, whatever their order.
template <class Range>
double exact_sum(const Range& values) {
  ExactSum s;
  for (double v : values) s.add(v);
  return s.value();
}

}  // namespace kickgas
