#pragma once
// Observers read the engine's records and own their accumulators.
//
// Each observer turns its accumulators into one value per batch of the production run
// ("series"), and keeps integer histograms and, for vectors that are not estimates, arrays.
// merge() appends another instance's series and arrays and adds its histograms, so merging the
// halves of a run equals the whole; the ensemble reduction relies on it. An observer that is
// not switched on is never constructed, so it costs nothing.
#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "kickgas/bytes.hpp"
#include "kickgas/collision.hpp"
#include "kickgas/vec.hpp"

namespace kickgas {

// A change of the velocities by the driving (one synchronous kick of all particles, or one
// Poisson kick of one particle).
template <int D>
struct KickRecord {
  double time;
  double energy_change;   // change of the total kinetic energy (m = 1)
  Vec<D> momentum_change;  // change of the total momentum
};

// The whole system at one instant (every particle's clock is synchronised).
template <int D>
struct StateView {
  double time;
  double box_length;
  std::span<const Vec<D>> positions;
  std::span<const Vec<D>> velocities;
};

struct BatchInfo {
  double duration;             // simulated time of the batch
  std::uint64_t collisions;    // pair collisions in the batch
  std::uint64_t kicks;         // synchronous kicks (or Poisson kicks / N) in the batch
  // (No wall-clock time: observers measure the physics; the replica measures the machine.)
};

// Histogram with uniform bins on [lo, hi); values outside are counted in underflow/overflow.
struct Histogram {
  double lo = 0.0, hi = 1.0;
  std::vector<std::uint64_t> counts;
  std::uint64_t underflow = 0, overflow = 0;

  Histogram() = default;
  Histogram(double lo_, double hi_, int bins) : lo(lo_), hi(hi_), counts(bins, 0) {}
  void add(double x) {
    if (x < lo) { ++underflow; return; }
    const auto k = static_cast<std::size_t>((x - lo) / (hi - lo) * static_cast<double>(counts.size()));
    if (k >= counts.size()) { ++overflow; return; }
    ++counts[k];
  }
  void merge(const Histogram& o) {
    for (std::size_t k = 0; k < counts.size(); ++k) counts[k] += o.counts[k];
    underflow += o.underflow;
    overflow += o.overflow;
  }
  std::uint64_t total() const {
    std::uint64_t s = underflow + overflow;
    for (auto c : counts) s += c;
    return s;
  }
  bool operator==(const Histogram&) const = default;
};

// What observers hand to the reduction and to the output: per-batch series and histograms.
struct Report {
  std::map<std::string, std::vector<double>> series;
  std::map<std::string, Histogram> histograms;
  std::map<std::string, std::string> notes;  // e.g. heavy-tail warnings, per statistic
  // Vectors that are not batch estimates, so the summary never reads them: per-batch profiles
  // (one row of fixed length per batch, e.g. g(r)) and per-replica snapshots (one row of N values
  // per replica). merge appends them like series; notes[name] gives each array's row layout.
  std::map<std::string, std::vector<double>> arrays;

  void merge(const Report& o) {
    for (const auto& [k, v] : o.series) series[k].insert(series[k].end(), v.begin(), v.end());
    for (const auto& [k, v] : o.arrays) arrays[k].insert(arrays[k].end(), v.begin(), v.end());
    for (const auto& [k, h] : o.histograms) {
      auto it = histograms.find(k);
      if (it == histograms.end()) histograms.emplace(k, h); else it->second.merge(h);
    }
    for (const auto& [k, v] : o.notes) notes[k] = v;
  }
};

template <int D>
class Observer {
 public:
  virtual ~Observer() = default;
  virtual std::string name() const = 0;
  virtual void on_collision(const CollisionRecord<D>&) {}
  virtual void on_kick(const KickRecord<D>&) {}
  virtual void on_sample(const StateView<D>&) {}
  virtual void begin_batch(const StateView<D>&) {}
  virtual void end_batch(const StateView<D>&, const BatchInfo&) {}
  virtual void merge(const Observer<D>& other) = 0;
  virtual void report(Report& out) const = 0;
  // Checkpoints: the state at a batch boundary (results so far, and any state an observer
  // carries from one batch to the next, e.g. the recollision tracker's last partners).
  virtual void save_state(ByteWriter& out) const = 0;
  virtual void load_state(ByteReader& in) = 0;
  virtual std::unique_ptr<Observer<D>> clone_empty() const = 0;
};

}  // namespace kickgas
