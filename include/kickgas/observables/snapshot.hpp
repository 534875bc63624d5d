#pragma once
// "snapshot": positions and velocities of every particle in the final state of the production run
// (the paper's density and cold/hot pictures, Sec. III G).
//
// Report.arrays (not batch estimates; the summary never reads them), one row per replica:
//   snapshot_x, snapshot_y[, snapshot_z]      positions in [0, L), N values
//   snapshot_vx, snapshot_vy[, snapshot_vz]   velocities (lab frame), N values
//   snapshot_time                             the time of the snapshot, 1 value
// Within a run the state is taken at the end of every batch and the last one kept; merging a
// later part of the same run into an earlier one keeps the later part's state (merge appends in
// time order, as for series).
// Snapshots at requested times (--snapshot-times, in Enskog mean free times after the start of
// production) are taken at the first static sample or batch end at or after each time:
//   snapshots_x, snapshots_y[, snapshots_z], snapshots_vx, ...   per replica one row: the
//                                   snapshots one after the other, N values each
//   snapshots_time                  per replica one row: the time of each snapshot
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "kickgas/observer.hpp"

namespace kickgas {

template <int D>
class SnapshotObserver : public Observer<D> {
 public:
  explicit SnapshotObserver(std::vector<double> requested = {}) : requested_(std::move(requested)) {}
  std::string name() const override { return "snapshot"; }
  std::unique_ptr<Observer<D>> clone_empty() const override {
    return std::make_unique<SnapshotObserver<D>>(requested_);
  }

  void begin_batch(const StateView<D>& s) override {
    if (production_start_ < 0.0) production_start_ = s.time;
    take_requested(s);
  }
  void on_sample(const StateView<D>& s) override { take_requested(s); }

  void end_batch(const StateView<D>& s, const BatchInfo&) override {
    take_requested(s);
    positions_.assign(s.positions.begin(), s.positions.end());
    velocities_.assign(s.velocities.begin(), s.velocities.end());
    time_ = s.time;
    taken_ = true;
  }
  void merge(const Observer<D>& other) override {
    const auto* o = dynamic_cast<const SnapshotObserver<D>*>(&other);
    if (!o) throw std::logic_error("merging observers of different kinds: " + name());
    if (o->taken_) {
      positions_ = o->positions_;
      velocities_ = o->velocities_;
      time_ = o->time_;
      taken_ = true;
    }
    for (const auto& [k, v] : o->series_) series_[k].insert(series_[k].end(), v.begin(), v.end());
  }
  void save_state(ByteWriter& out) const override {
    out.put<std::uint8_t>(taken_ ? 1 : 0);
    out.put(time_);
    out.put_vector(positions_);
    out.put_vector(velocities_);
    out.put(production_start_);
    out.put<std::uint64_t>(next_);
    out.put<std::uint64_t>(series_.size());
    for (const auto& [k, v] : series_) {
      out.put_string(k);
      out.put_vector(v);
    }
  }
  void load_state(ByteReader& in) override {
    taken_ = in.get<std::uint8_t>() != 0;
    time_ = in.get<double>();
    positions_ = in.get_vector<Vec<D>>();
    velocities_ = in.get_vector<Vec<D>>();
    production_start_ = in.get<double>();
    next_ = in.get<std::uint64_t>();
    series_.clear();
    for (auto n = in.get<std::uint64_t>(); n > 0; --n) {
      auto k = in.get_string();
      series_[k] = in.get_vector<double>();
    }
  }
  void report(Report& out) const override {
    if (!taken_) return;
    static constexpr const char* axes[] = {"x", "y", "z"};
    for (int k = 0; k < D; ++k) {
      auto& x = out.arrays[std::string("snapshot_") + axes[k]];
      auto& v = out.arrays[std::string("snapshot_v") + axes[k]];
      for (const auto& r : positions_) x.push_back(r[k]);
      for (const auto& u : velocities_) v.push_back(u[k]);
    }
    out.arrays["snapshot_time"].push_back(time_);
    for (const auto& [k, v] : series_) out.arrays[k].insert(out.arrays[k].end(), v.begin(), v.end());
    if (!series_.empty())
      out.notes["snapshots_x"] =
          "snapshots_{x,y,z,vx,vy,vz}: per replica one row, the requested snapshots (--snapshot-times) "
          "one after the other, N values each; snapshots_time: their times after the production "
          "start; not estimates";
    out.notes["snapshot_x"] =
        "snapshot_{x,y,z,vx,vy,vz}: one row of N values per replica (final production state), "
        "snapshot_time one value per replica; not estimates";
  }

 private:
  void take_requested(const StateView<D>& s) {
    if (production_start_ < 0.0) return;
    while (next_ < requested_.size() && s.time - production_start_ >= requested_[next_]) {
      static constexpr const char* axes[] = {"x", "y", "z"};
      for (int k = 0; k < D; ++k) {
        auto& x = series_[std::string("snapshots_") + axes[k]];
        auto& v = series_[std::string("snapshots_v") + axes[k]];
        for (const auto& r : s.positions) x.push_back(r[k]);
        for (const auto& u : s.velocities) v.push_back(u[k]);
      }
      series_["snapshots_time"].push_back(s.time - production_start_);
      ++next_;
    }
  }

  std::vector<double> requested_;  // sorted, time units after the production start
  double production_start_ = -1.0;
  std::size_t next_ = 0;
  std::map<std::string, std::vector<double>> series_;  // the requested snapshots so far
  std::vector<Vec<D>> positions_, velocities_;
  double time_ = 0.0;
  bool taken_ = false;
};

}  // namespace kickgas
