#pragma once
// Free streaming and the exact pair contact time: the kinematics, apart from any collision rule.
#include <algorithm>
#include <cmath>
#include <limits>

#include "kickgas/vec.hpp"

namespace kickgas {

inline constexpr double kNever = std::numeric_limits<double>::infinity();

// Earliest t >= 0 at which |dr + dv t| = sigma with the pair approaching, or kNever.
// dr = r_i - r_j (minimum image), dv = v_i - v_j. The root is taken in the form
// c / (-b + sqrt(disc)), which keeps full precision for grazing and near-contact pairs.
// A pair that overlaps by round-off and approaches collides at once (t = 0).
template <int D>
inline double contact_time(const Vec<D>& dr, const Vec<D>& dv, double sigma_squared) {
  const double b = dr.dot(dv);
  if (b >= 0.0) return kNever;
  const double c = dr.squaredNorm() - sigma_squared;
  if (c <= 0.0) return 0.0;
  const double v2 = dv.squaredNorm();
  const double disc = b * b - v2 * c;
  if (disc <= 0.0) return kNever;
  return c / (-b + std::sqrt(disc));
}

// The shift that minimum_image subtracts: L times the nearest integer to d / L, per component.
// Rounds d / L to the nearest integer (ties to even) by adding and subtracting 1.5 * 2^52:
// exact for |d / L| < 2^51 and the same result as std::nearbyint, but two additions instead
// of a library call (x86-64 without SSE4.1 has no rounding instruction). One expression over
// the components, so that for disks it stays in one packed register (a loop over d[k] went
// through memory, and a packed load after two scalar stores stalls the pair-list sweep).
template <int D>
inline Vec<D> image_shift(const Vec<D>& d, double box, double inv_box) {
  constexpr double kRound = 0x1.8p52;
  return box * (((d * inv_box).array() + kRound) - kRound).matrix();
}

// Minimum-image displacement in a periodic cube of side L (d - image_shift(d)).
template <int D>
inline Vec<D> minimum_image(const Vec<D>& d, double box, double inv_box) {
  return d - image_shift<D>(d, box, inv_box);
}

// Contact time for a minimum-image separation dr and relative velocity dv (sigma = 1), or kNever
// if the pair cannot touch before `horizon`.
template <int D>
inline double approaching_contact(const Vec<D>& dr, const Vec<D>& dv, double horizon) {
  const double b = dr.dot(dv);
  // |dr + dv t|^2 >= |dr|^2 + 2 b t, so contact needs b < 0 and t >= (|dr|^2 - 1) / (-2 b).
  // Both tests in one branch, which is almost always taken: cheap to predict.
  const double gap = dr.squaredNorm() - 1.0;
  if (!(static_cast<int>(b < 0.0) & static_cast<int>(gap <= -2.0 * b * horizon))) return kNever;
  return contact_time<D>(dr, dv, 1.0);
}

// The first stage of chord_may_touch, without a branch (1: may touch, 0: cannot), from
// gap = |r|^2 - reach^2 and b = r.w: |r + w s|^2 >= |r|^2 + 2 b s, so touching needs gap <= 0, or
// b < 0 and gap <= -2 b span. Most pairs fail it; the bridge engine's sweep runs it alone over
// every listed pair (chord_sweep.hpp repeats it for disks on raw arrays).
inline int chord_may_touch_first_stage(double gap, double b, double span) {
  return static_cast<int>(gap <= 0.0) | (static_cast<int>(b < 0.0) & static_cast<int>(gap <= -2.0 * b * span));
}
// A chord r + w s, s in [0, span], of a pair's relative path, tested against contact distances
// widened by the paths' bounds (the noise-path and bridge engines' block test): touches(reach)
// says whether |r + w s| < reach for some s. What does not depend on the reach is computed once
// (the closest point only when a test needs it). The answer can only turn from no to yes as the
// reach grows (every step is monotonic in rounding too), so a caller may try the bare distance
// first and add bounds only while the answer is no.
template <int D>
class Chord {
 public:
  Chord(const Vec<D>& r, const Vec<D>& w, double span) : r_(r), w_(w), span_(span), r2_(r.squaredNorm()), b_(r.dot(w)) {}
  bool touches(double reach) {
    const double reach2 = reach * reach, gap = r2_ - reach2;
    if (!chord_may_touch_first_stage(gap, b_, span_)) return false;  // (one branch, as in Engine)
    if (gap <= 0.0) return true;
    if (closest2_ < 0.0) closest2_ = (r_ + w_ * std::min(-b_ / w_.squaredNorm(), span_)).squaredNorm();
    return closest2_ < reach2;
  }

 private:
  Vec<D> r_, w_;
  double span_, r2_, b_;
  double closest2_ = -1.0;  // |r + w s|^2 at the closest point within the span, once needed
};
// The test against one contact distance.
template <int D>
inline bool chord_may_touch(const Vec<D>& r, const Vec<D>& w, double span, double reach) {
  return Chord<D>(r, w, span).touches(reach);
}

// x wrapped into the box [0, L)^D. Most coordinates are inside already, so floor (a library
// call) runs only for the others; round-off can leave x == L, which is wrapped to 0.
template <int D>
inline Vec<D> wrapped_into_box(Vec<D> x, double box, double inv_box) {
  for (int k = 0; k < D; ++k) {
    if (x[k] >= 0.0 && x[k] < box) [[likely]] continue;
    x[k] -= std::floor(x[k] * inv_box) * box;
    if (x[k] >= box) x[k] -= box;
  }
  return x;
}

}  // namespace kickgas
