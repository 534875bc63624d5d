#pragma once
// "trajectory": frames of every particle's position and velocity during the production run, for
// the H5MD particles groups of the result file (docs/output-format.md, "Particles") and the movie
// (analysis/movie.py). Switched on by --trajectory-interval X > 0 (frames at 0, X, 2X, ... Enskog
// mean free times after the production start) and by --snapshot-times (frames at those times);
// both ask for frames of one time series.
//
// A frame is the state at the first synchronised instant (batch start, static sample or batch
// end) at or after a requested time; one frame per instant, however many requested times it
// covers. Report.arrays, one row per replica (not estimates; the summary never reads them):
//   frame_time       F values: the frames' times after the production start (time units)
//   frame_step       F values: production pair collisions before each frame
//   frame_position   F * N * D values: frame-major, then particle, then axis; wrapped into [0, L)
//   frame_velocity   F * N * D values, the same order
// The result file writes them as H5MD time series instead of replicas/arrays.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "kickgas/observer.hpp"

namespace kickgas {

inline constexpr const char* kFrameTime = "frame_time";
inline constexpr const char* kFrameStep = "frame_step";
inline constexpr const char* kFramePosition = "frame_position";
inline constexpr const char* kFrameVelocity = "frame_velocity";

// The Report.arrays entries that hold frames (written as H5MD particles, not as replicas/arrays).
inline bool is_frame_array(const std::string& name) { return name.rfind("frame_", 0) == 0; }

template <int D>
class TrajectoryObserver : public Observer<D> {
 public:
  // interval: time units between frames (0: none); times: sorted, time units after the
  // production start.
  TrajectoryObserver(double interval, std::vector<double> times) : interval_(interval), times_(std::move(times)) {}
  std::string name() const override { return "trajectory"; }
  std::unique_ptr<Observer<D>> clone_empty() const override {
    return std::make_unique<TrajectoryObserver<D>>(interval_, times_);
  }

  void on_collision(const CollisionRecord<D>&) override { ++collisions_; }
  void begin_batch(const StateView<D>& s) override {
    if (production_start_ < 0.0) production_start_ = s.time;
    take_if_due(s);
  }
  void on_sample(const StateView<D>& s) override { take_if_due(s); }
  void end_batch(const StateView<D>& s, const BatchInfo&) override { take_if_due(s); }

  // Frames of a later part of the same replica follow those of the earlier part.
  void merge(const Observer<D>& other) override {
    const auto* o = dynamic_cast<const TrajectoryObserver<D>*>(&other);
    if (!o) throw std::logic_error("merging observers of different kinds: " + name());
    time_.insert(time_.end(), o->time_.begin(), o->time_.end());
    step_.insert(step_.end(), o->step_.begin(), o->step_.end());
    position_.insert(position_.end(), o->position_.begin(), o->position_.end());
    velocity_.insert(velocity_.end(), o->velocity_.begin(), o->velocity_.end());
  }
  void save_state(ByteWriter& out) const override {
    out.put(production_start_);
    out.put(collisions_);
    out.put<std::uint64_t>(next_time_);
    out.put<std::uint64_t>(next_multiple_);
    out.put_vector(time_);
    out.put_vector(step_);
    out.put_vector(position_);
    out.put_vector(velocity_);
  }
  void load_state(ByteReader& in) override {
    production_start_ = in.get<double>();
    collisions_ = in.get<std::uint64_t>();
    next_time_ = in.get<std::uint64_t>();
    next_multiple_ = in.get<std::uint64_t>();
    time_ = in.get_vector<double>();
    step_ = in.get_vector<double>();
    position_ = in.get_vector<double>();
    velocity_ = in.get_vector<double>();
  }
  void report(Report& out) const override {
    if (time_.empty()) return;
    auto append = [&](const char* name, const std::vector<double>& v) {
      auto& a = out.arrays[name];
      a.insert(a.end(), v.begin(), v.end());
    };
    append(kFrameTime, time_);
    append(kFrameStep, step_);
    append(kFramePosition, position_);
    append(kFrameVelocity, velocity_);
  }

 private:
  // The earliest requested time not yet covered by a frame (infinity: none left).
  double next_due() const {
    double t = std::numeric_limits<double>::infinity();
    if (next_time_ < times_.size()) t = times_[next_time_];
    if (interval_ > 0.0) t = std::min(t, static_cast<double>(next_multiple_) * interval_);
    return t;
  }

  void take_if_due(const StateView<D>& s) {
    if (production_start_ < 0.0) return;
    const double t = s.time - production_start_;
    if (t < next_due()) return;
    while (next_time_ < times_.size() && times_[next_time_] <= t) ++next_time_;
    if (interval_ > 0.0)
      while (static_cast<double>(next_multiple_) * interval_ <= t) ++next_multiple_;
    time_.push_back(t);
    step_.push_back(static_cast<double>(collisions_));
    const double L = s.box_length;
    for (const auto& r : s.positions)
      for (int k = 0; k < D; ++k) {
        double x = r[k] - L * std::floor(r[k] / L);
        if (x >= L) x = 0.0;  // r[k] a rounding error below 0
        position_.push_back(x);
      }
    for (const auto& v : s.velocities)
      for (int k = 0; k < D; ++k) velocity_.push_back(v[k]);
  }

  double interval_;
  std::vector<double> times_;
  double production_start_ = -1.0;
  std::uint64_t collisions_ = 0;     // production pair collisions so far
  std::size_t next_time_ = 0;        // first entry of times_ not yet covered
  std::uint64_t next_multiple_ = 0;  // first multiple of interval_ not yet covered
  std::vector<double> time_, step_, position_, velocity_;
};

}  // namespace kickgas
