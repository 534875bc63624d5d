#include "kickgas/pair_scene.hpp"

#include <chrono>
#include <cmath>
#include <numbers>
#include <limits>
#include <string>
#include <vector>

namespace kickgas {

PairUnits pair_units(const ModelParams& m) {
  const DerivedUnits u = derive_units(m);
  PairUnits p;
  p.omega_E = u.omega_E;
  p.scheme = m.kick_scheme;
  if (u.driven) {
    p.xi0_squared = u.xi0_squared;
    p.kick_interval = u.kick_interval;
    p.kick_rate = u.poisson_rate;
  }
  return p;
}

double relative_collision_rate(double u, int dim) {
  if (dim == 2) {
    // <|u - v3|> = sqrt(pi/2) L_{1/2}(-u^2/2) (the mean of a Rice distribution), x = u^2/4;
    // <|v1 - v3|> = sqrt(pi). Beyond u = 40 the asymptotic form (u + 1/(2u)) / sqrt(pi).
    if (u > 40.0) return (u + 0.5 / u) / std::sqrt(std::numbers::pi);
    const double x = 0.25 * u * u;
    return std::exp(-x) * ((1.0 + 2.0 * x) * std::cyl_bessel_i(0.0, x) + 2.0 * x * std::cyl_bessel_i(1.0, x)) /
           std::numbers::sqrt2;
  }
  // 3D: <|u - v3|> = sqrt(2/pi) exp(-u^2/2) + (u + 1/u) erf(u/sqrt(2)); <|v1 - v3|> = 4/sqrt(pi).
  const double mean = u < 1e-6 ? 2.0 * std::sqrt(2.0 / std::numbers::pi)
                               : std::sqrt(2.0 / std::numbers::pi) * std::exp(-0.5 * u * u) +
                                     (u + 1.0 / u) * std::erf(u / std::numbers::sqrt2);
  return mean * std::sqrt(std::numbers::pi) / 4.0;
}

namespace {

using Bins = PairTableBins;
constexpr int kCells = Bins::gn * Bins::b;                           // (|g_n|, b) cells
constexpr int kKernelBins = kCells * Bins::out * Bins::out;          // ... times (g'_n, g'_t)
constexpr int kMaxCollisionsBinned = 64;

// The (|g_n|, b) cell of an incoming state, or -1 outside the table.
int incoming_cell(double gn, double b) {
  const int ig = static_cast<int>(gn / Bins::gn_max * Bins::gn);
  const int ib = std::min(static_cast<int>(b * Bins::b), Bins::b - 1);
  return ig < Bins::gn ? ig * Bins::b + ib : -1;
}

int outgoing_bin(double x) {
  const int k = static_cast<int>(std::floor((x + Bins::out_max) / (2.0 * Bins::out_max) * Bins::out));
  return k >= 0 && k < Bins::out ? k : -1;
}

// Per-batch sums; one value per batch of every series.
struct BatchSums {
  double trials = 0, collisions = 0, multiple = 0, alpha_eff = 0, alpha_eff_end = 0, energy_loss = 0,
         gn_squared_quarter = 0, deflection = 0, duration = 0, gn_squared = 0, b = 0;
  std::vector<double> cell_alpha_sum = std::vector<double>(kCells, 0.0);
  std::vector<double> cell_count = std::vector<double>(kCells, 0.0);
};

template <int D>
ReplicaOutcome run(const ModelParams& model, const PairSceneParams& params, const StreamKey& key) {
  const auto wall0 = std::chrono::steady_clock::now();
  const PairUnits units = pair_units(model);
  PairScene<D> scene(model.alpha, units, params, key);
  ReplicaOutcome out;
  Report& rep = out.report;
  Histogram collisions_hist(0.5, kMaxCollisionsBinned + 0.5, kMaxCollisionsBinned);
  Histogram interval_hist(-8.0, 2.0, 100);
  Histogram incoming_hist(0.0, kCells, kCells);
  Histogram kernel_hist(0.0, kKernelBins, kKernelBins);
  const double omega = units.omega_E;
  std::vector<double> alpha_table;
  for (int batch = 0; batch < params.batches; ++batch) {
    const std::uint64_t n = params.trials * static_cast<std::uint64_t>(batch + 1) / params.batches -
                            params.trials * static_cast<std::uint64_t>(batch) / params.batches;
    BatchSums s;
    for (std::uint64_t k = 0; k < n; ++k) {
      const PairTrial<D> tr = scene.run_trial([&](int index, const Vec<D>&, const Vec<D>&, double interval) {
        if (index > 0) interval_hist.add(interval > 0 ? std::log10(interval * omega) : -kNever);
      });
      s.trials += 1;
      s.collisions += tr.collisions;
      s.multiple += tr.collisions > 1 ? 1 : 0;
      const double a = tr.alpha_eff();
      s.alpha_eff += a;
      s.alpha_eff_end += tr.alpha_eff_end();
      s.energy_loss += tr.energy_loss;
      s.gn_squared_quarter += 0.25 * tr.gn_in * tr.gn_in;
      s.gn_squared += tr.gn_in * tr.gn_in;
      s.b += tr.b;
      s.deflection += tr.deflection();
      s.duration += tr.duration * omega;
      collisions_hist.add(tr.collisions);
      out.collisions += static_cast<std::uint64_t>(tr.collisions);
      out.kicks += tr.kicks;
      out.simulated_time += tr.duration;
      const int cell = incoming_cell(tr.gn_in, tr.b);
      if (cell < 0) {
        incoming_hist.add(kCells);
        kernel_hist.add(kKernelBins);
        continue;
      }
      incoming_hist.add(cell + 0.5);
      s.cell_alpha_sum[cell] += a;
      s.cell_count[cell] += 1;
      // Outgoing state in the first contact's frame: along n0 and along t0, the direction of
      // the incoming tangential velocity (in 3D the component normal to both is not tabulated).
      const auto tangential = tr.g_in.template tail<D - 1>();
      const double tnorm = tangential.norm();
      const double out_t = tnorm > 0 ? tr.g_out.template tail<D - 1>().dot(tangential) / tnorm : 0.0;
      const int on = outgoing_bin(tr.g_out[0]), ot = outgoing_bin(out_t);
      if (on < 0 || ot < 0) kernel_hist.add(kKernelBins);
      else kernel_hist.add((cell * Bins::out + on) * Bins::out + ot + 0.5);
    }
    const auto put = [&](const char* name, double v) { rep.series[name].push_back(v); };
    put("R0", (s.collisions - s.trials) / s.collisions);
    put("pair_collisions", s.collisions / s.trials);
    put("pair_multiple_fraction", s.multiple / s.trials);
    put("pair_alpha_eff", s.alpha_eff / s.trials);
    put("pair_alpha_eff_end", s.alpha_eff_end / s.trials);
    put("pair_energy_loss", s.energy_loss / s.trials);
    put("pair_inelasticity_eff", s.energy_loss / s.gn_squared_quarter);
    put("pair_deflection", s.deflection / s.trials);
    put("pair_duration", s.duration / s.trials);
    put("pair_incoming_gn_squared", s.gn_squared / s.trials);
    put("pair_incoming_b", s.b / s.trials);
    for (int c = 0; c < kCells; ++c)
      alpha_table.push_back(s.cell_count[c] > 0 ? s.cell_alpha_sum[c] / s.cell_count[c]
                                                : std::numeric_limits<double>::quiet_NaN());
  }
  rep.histograms["pair_n"] = collisions_hist;
  rep.histograms["pair_interval_log10"] = interval_hist;
  rep.histograms["pair_incoming"] = incoming_hist;
  rep.histograms["pair_kernel"] = kernel_hist;
  rep.arrays["pair_alpha_eff_table"] = alpha_table;
  const std::string cells = "(|g_n| bin, b bin) flattened as ig * " + std::to_string(Bins::b) + " + ib; |g_n| in " +
                            std::to_string(Bins::gn) + " bins of [0, " + std::to_string(Bins::gn_max) + "), b in " +
                            std::to_string(Bins::b) + " bins of [0, 1]";
  rep.notes["pair_alpha_eff_table"] = "one row of " + std::to_string(kCells) +
                                      " per batch: mean alpha_eff per incoming cell " + cells + "; NaN: empty";
  rep.notes["pair_incoming"] = "trials per incoming cell " + cells + "; overflow: |g_n| beyond the table";
  rep.notes["pair_kernel"] = "P(g' | g, b) counts: bin ((cell * " + std::to_string(Bins::out) + " + i_n) * " +
                             std::to_string(Bins::out) + " + i_t), cell " + cells + ", i_n and i_t the bins of " +
                             "g_out.n0 and g_out.t0 in " + std::to_string(Bins::out) + " bins of [-" +
                             std::to_string(Bins::out_max) + ", " + std::to_string(Bins::out_max) +
                             "); overflow: outside the table";
  rep.notes["pair_n"] = "collisions per trial n, bins of width 1 centred on 1 .. 64; overflow: n > 64";
  rep.notes["pair_interval_log10"] = "log10(omega_E * time between successive collisions of the pair); underflow: zero intervals";
  out.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return out;
}

}  // namespace

ReplicaOutcome run_pair_replica(const ModelParams& model, const PairSceneParams& params, const StreamKey& key) {
  return model.dim == 2 ? run<2>(model, params, key) : run<3>(model, params, key);
}

}  // namespace kickgas
