#pragma once
// "rates": dissipation rate and pressure beside their Enskog references (thermo has T, omega, Z).
//
// Per batch of duration dt (docs/observables.md gives each formula; T_E = 1):
//   Gamma               = 2 sum(collisional loss) / (d N dt)      (eq. gammadef: (d/2) n Gamma is
//                         the energy lost per unit volume and time)
//   Gamma_over_GammaE   = Gamma / Gamma_E(T_E)                    (= B_3_3, eq. B33)
//   Gamma_over_GammaE_T = Gamma / Gamma_E(T)                      (Enskog: (T_E/T)^{3/2}, eq. ratio-gamma)
//   p_over_pE           = p / p_E(T_E) = Z T / (Z_E T_E)          (eqs. press, pressmc)
//   pex_over_pexE       = p_ex(T) / p_ex,E(T_E) = (Z - 1) T / ((Z_E - 1) T_E)  (= B_2_2, eq. B22
//                         corrected, docs/theory.md)
// with T the batch's time-averaged temperature and Z the collisional virial, both as in thermo.
// The Gamma series exist only for alpha < 1 (at alpha = 1 nothing is dissipated).
#include <memory>

#include "kickgas/observables/common.hpp"
#include "kickgas/observables/series_observer.hpp"
#include "kickgas/theory.hpp"

namespace kickgas {

template <int D>
class RatesObserver : public SeriesObserver<D, RatesObserver<D>> {
 public:
  explicit RatesObserver(const ObserverContext& ctx) : ctx_(ctx), tracker_(ctx.model.N) {
    const double alpha = ctx.model.alpha, phi = ctx.model.phi;
    Z_E_ = theory::Z_E(alpha, phi, D);
    Gamma_E_ = ctx.units.driven ? theory::Gamma_E(obs::kReferenceTemperature, alpha, phi, D) : 0.0;
  }
  std::string name() const override { return "rates"; }
  std::unique_ptr<Observer<D>> clone_empty() const override { return std::make_unique<RatesObserver<D>>(ctx_); }

  void begin_batch(const StateView<D>& s) override {
    tracker_.begin(s);
    dissipated_ = virial_ = 0.0;
  }
  void on_collision(const CollisionRecord<D>& c) override {
    tracker_.collision(c);
    dissipated_ += c.energy_loss();
    virial_ += c.distance * c.impulse;
  }
  void on_kick(const KickRecord<D>& k) override { tracker_.kick(k); }
  void end_batch(const StateView<D>& s, const BatchInfo& b) override {
    tracker_.finish(s.time);
    if (b.duration <= 0.0) return;
    const double n = ctx_.model.N, T = tracker_.mean_temperature();
    const double T_E = obs::kReferenceTemperature;
    if (ctx_.units.driven) {
      const double Gamma = 2.0 * dissipated_ / (D * n * b.duration);
      this->push("Gamma", Gamma);
      this->push("Gamma_over_GammaE", Gamma / Gamma_E_);
      this->push("Gamma_over_GammaE_T", Gamma / theory::Gamma_E(T, ctx_.model.alpha, ctx_.model.phi, D));
    }
    const double Z = 1.0 + virial_ / (D * n * T * b.duration);
    this->push("p_over_pE", Z * T / (Z_E_ * T_E));
    this->push("pex_over_pexE", (Z - 1.0) * T / ((Z_E_ - 1.0) * T_E));
  }

 private:
  ObserverContext ctx_;
  obs::KineticTracker<D> tracker_;
  double Z_E_ = 1.0, Gamma_E_ = 0.0;
  double dissipated_ = 0.0, virial_ = 0.0;
};

}  // namespace kickgas
