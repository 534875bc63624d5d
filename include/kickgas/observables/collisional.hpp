#pragma once
// "collisional": collisional averages and distributions of the precollision velocities (eqs.
// collav, averages, b1, b2, Pc_1, a12/b33; docs/observables.md).
//
// Each collision is one sample of the flux-weighted precollision pair distribution, so a plain
// average over the batch's collisions is the collisional average <A>_coll. Velocities are reduced
// per collision, c = (v - V) / v0, with V the centre-of-mass velocity and v0 = sqrt(2 T(t)) from
// the exact instantaneous temperature just before the collision (obs::KineticTracker). With
// g = c1 - c2, G = (c1 + c2)/2, g_n = |g.n|, cos theta = g_n/|g|, b = sin theta, and c*, g* the
// postcollision values, the series are
//   g2_coll <g^2>, G2_coll <G^2>, gstar2_coll <g*^2>, gn2_coll <g_n^2>,
//   c1sq_coll <(c1^2 + c2^2)/2>, c1c2_coll <c1.c2>, c1starc2star_coll <c1*.c2*>,
//   cos_psi12_coll <c1.c2/(|c1||c2|)>, psi12_deg_coll <psi12> in degrees,
//   b_coll <b>, sqrt1mb2_coll <sqrt(1 - b^2)> = <|cos theta|>,
//   c1c2_over_g_coll <c1.c2/|g|>, c1c2_over_gcos_coll <c1.c2/g_n> (plain mean; heavy-tailed, with
//   the cutoff scan c1c2_over_gcos_coll_cut0p1 ... _cut0p003, see moments.hpp),
// and the histograms (counts; density = counts / (total * bin width))
//   P_g |g| on [0, 6), 120 bins;  P_G |G| on [0, 3), 120 bins;
//   P_v |c1| and |c2| (two entries per collision) on [0, 5), 100 bins;
//   P_b b on [0, 1], 50 bins;  P_cos_psi12 on [-1, 1], 100 bins;  P_c1c2 on [-3, 3), 120 bins.
#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>

#include "kickgas/observables/common.hpp"
#include "kickgas/observables/series_observer.hpp"

namespace kickgas {

template <int D>
class CollisionalObserver : public SeriesObserver<D, CollisionalObserver<D>> {
 public:
  explicit CollisionalObserver(const ObserverContext& ctx)
      : ctx_(ctx), tracker_(ctx.model.N), scan_(obs::reference_thermal_speed()),
        hist_{Histogram(0.0, 6.0, 120), Histogram(0.0, 3.0, 120), Histogram(0.0, 5.0, 100),
              Histogram(0.0, 1.0, 50), Histogram(-1.0, 1.0, 100), Histogram(-3.0, 3.0, 120)} {
    this->results_.notes["c1c2_over_gcos_coll"] =
        "heavy tail: plain mean of c1.c2/|g.n|, which diverges unless the density of |g.n| vanishes at 0; "
        "see its verdict and the cutoff scan c1c2_over_gcos_coll_cut0p1 ... _cut0p003 (docs/observables.md, "
        "Heavy tails)";
    for (int j = 0; j < obs::kCutoffs; ++j) cut_name_[static_cast<std::size_t>(j)] = "c1c2_over_gcos_coll" + obs::cutoff_suffix(j);
    this->results_.notes["P_v"] = "two entries per collision (both particles' reduced speeds)";
  }
  std::string name() const override { return "collisional"; }
  std::unique_ptr<Observer<D>> clone_empty() const override {
    return std::make_unique<CollisionalObserver<D>>(ctx_);
  }

  void begin_batch(const StateView<D>& s) override {
    tracker_.begin(s);
    sums_.fill(0.0);
    scan_.clear();
    collisions_ = angle_samples_ = 0;
  }
  void on_collision(const CollisionRecord<D>& c) override {
    const double s = tracker_.inverse_thermal_speed();
    const Vec<D> V = tracker_.mean_velocity();
    const Vec<D> c1 = (c.vi_before - V) * s, c2 = (c.vj_before - V) * s;
    const Vec<D> c1s = (c.vi_after - V) * s, c2s = (c.vj_after - V) * s;
    const Vec<D> g = c1 - c2;
    const double g2 = g.squaredNorm(), gm = std::sqrt(g2);
    const double G2 = 0.25 * (c1 + c2).squaredNorm();
    const double gn = std::abs(g.dot(c.normal));
    const double cos_theta = std::min(gn / gm, 1.0);
    const double b = std::sqrt(std::max(0.0, 1.0 - cos_theta * cos_theta));
    const double n1 = c1.norm(), n2 = c2.norm();
    const double c1c2 = c1.dot(c2);

    sums_[kG2] += g2;
    sums_[kGCm2] += G2;
    sums_[kGstar2] += (c1s - c2s).squaredNorm();
    sums_[kGn2] += gn * gn;
    sums_[kC1sq] += 0.5 * (n1 * n1 + n2 * n2);
    sums_[kC1c2] += c1c2;
    sums_[kC1sC2s] += c1s.dot(c2s);
    sums_[kB] += b;
    sums_[kCos] += cos_theta;
    sums_[kC1c2OverG] += c1c2 / gm;
    scan_.add(gn / s, {c1c2 / s});  // c1.c2 / g_n = (c1.c2 v0) / |v12.n|
    ++collisions_;
    hist_[kHistG].add(gm);
    hist_[kHistGCm].add(std::sqrt(G2));
    hist_[kHistV].add(n1);
    hist_[kHistV].add(n2);
    hist_[kHistB].add(std::min(b, obs::kBelowOne));
    hist_[kHistC1c2].add(c1c2);
    if (n1 > 0.0 && n2 > 0.0) {  // psi12 is undefined when a particle is at rest in the CM frame
      const double cos_psi = std::clamp(c1c2 / (n1 * n2), -1.0, 1.0);
      sums_[kCosPsi] += cos_psi;
      sums_[kPsi] += std::acos(cos_psi);
      ++angle_samples_;
      hist_[kHistCosPsi].add(std::min(cos_psi, obs::kBelowOne));
    }
    tracker_.collision(c);
  }
  void on_kick(const KickRecord<D>& k) override { tracker_.kick(k); }
  void end_batch(const StateView<D>& s, const BatchInfo&) override {
    tracker_.finish(s.time);
    if (collisions_ == 0) return;
    const double C = static_cast<double>(collisions_);
    for (int k = 0; k < kSums; ++k)
      if (k != kCosPsi && k != kPsi) this->push(kSeriesNames[k], sums_[k] / C);
    this->push("c1c2_over_gcos_coll", scan_.sum(Scan::kPlain, 0) / C);
    for (int j = 0; j < obs::kCutoffs; ++j) this->push(cut_name_[static_cast<std::size_t>(j)], scan_.sum(j, 0) / C);
    if (angle_samples_ > 0) {
      const double A = static_cast<double>(angle_samples_);
      this->push(kSeriesNames[kCosPsi], sums_[kCosPsi] / A);
      this->push(kSeriesNames[kPsi], sums_[kPsi] / A * 180.0 / std::numbers::pi);
    }
  }
  void report(Report& out) const override {
    Report r = this->results_;
    for (int k = 0; k < kHists; ++k) r.histograms[kHistNames[k]] = hist_[k];
    out.merge(r);
  }
  void merge(const Observer<D>& other) override {
    Base::merge(other);
    const auto& o = static_cast<const CollisionalObserver<D>&>(other);  // kind checked by the base
    for (int k = 0; k < kHists; ++k) hist_[k].merge(o.hist_[k]);
  }
  // The histograms accumulate over batches, so a checkpoint carries them.
  void save_state(ByteWriter& out) const override {
    Base::save_state(out);
    for (const auto& h : hist_) {
      out.put_vector(h.counts);
      out.put(h.underflow);
      out.put(h.overflow);
    }
  }
  void load_state(ByteReader& in) override {
    Base::load_state(in);
    for (auto& h : hist_) {
      auto counts = in.get_vector<std::uint64_t>();
      if (counts.size() != h.counts.size()) throw std::runtime_error("collisional: checkpoint histogram size");
      h.counts = std::move(counts);
      h.underflow = in.get<std::uint64_t>();
      h.overflow = in.get<std::uint64_t>();
    }
  }

 private:
  using Base = SeriesObserver<D, CollisionalObserver<D>>;
  using Scan = obs::InverseSpeedScan<1>;
  enum Sum { kG2, kGCm2, kGstar2, kGn2, kC1sq, kC1c2, kC1sC2s, kB, kCos, kC1c2OverG, kCosPsi, kPsi, kSums };
  static constexpr std::array<const char*, kSums> kSeriesNames{
      "g2_coll",          "G2_coll",       "gstar2_coll",       "gn2_coll",
      "c1sq_coll",        "c1c2_coll",     "c1starc2star_coll", "b_coll",
      "sqrt1mb2_coll",    "c1c2_over_g_coll", "cos_psi12_coll",   "psi12_deg_coll"};
  enum Hist { kHistG, kHistGCm, kHistV, kHistB, kHistCosPsi, kHistC1c2, kHists };
  static constexpr std::array<const char*, kHists> kHistNames{"P_g", "P_G", "P_v", "P_b", "P_cos_psi12", "P_c1c2"};

  ObserverContext ctx_;
  obs::KineticTracker<D> tracker_;
  Scan scan_;  // sum c1.c2 / g_n and its regularised variants
  std::array<std::string, obs::kCutoffs> cut_name_;
  std::array<Histogram, kHists> hist_;  // kept out of the map: on_collision does no lookups
  std::array<double, kSums> sums_{};
  std::uint64_t collisions_ = 0, angle_samples_ = 0;
};

}  // namespace kickgas
