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
// Snapshots at requested times (--snapshot-times) are frames of the trajectory observer
// (observables/trajectory.hpp).
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "kickgas/observer.hpp"

namespace kickgas {

template <int D>
class SnapshotObserver : public Observer<D> {
 public:
  std::string name() const override { return "snapshot"; }
  std::unique_ptr<Observer<D>> clone_empty() const override { return std::make_unique<SnapshotObserver<D>>(); }

  void end_batch(const StateView<D>& s, const BatchInfo&) override {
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
  }
  void save_state(ByteWriter& out) const override {
    out.put<std::uint8_t>(taken_ ? 1 : 0);
    out.put(time_);
    out.put_vector(positions_);
    out.put_vector(velocities_);
  }
  void load_state(ByteReader& in) override {
    taken_ = in.get<std::uint8_t>() != 0;
    time_ = in.get<double>();
    positions_ = in.get_vector<Vec<D>>();
    velocities_ = in.get_vector<Vec<D>>();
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
    out.notes["snapshot_x"] =
        "snapshot_{x,y,z,vx,vy,vz}: one row of N values per replica (final production state), "
        "snapshot_time one value per replica; not estimates";
  }

 private:
  std::vector<Vec<D>> positions_, velocities_;
  double time_ = 0.0;
  bool taken_ = false;
};

}  // namespace kickgas
