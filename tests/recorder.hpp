#pragma once
// A test observer that keeps everything an engine hands out: every collision and kick record,
// the summed kick energy, the order and times of static samples and kicks, and each sample's
// kinetic energy.
#include <memory>
#include <string>
#include <vector>

#include "kickgas/observer.hpp"

namespace kickgas::test_support {

template <int D>
class Recorder : public Observer<D> {
 public:
  struct Event {
    bool sample;  // else a kick
    double time;
  };
  std::string name() const override { return "recorder"; }
  void on_collision(const CollisionRecord<D>& c) override { records.push_back(c); }
  void on_kick(const KickRecord<D>& k) override {
    kicks.push_back(k);
    kick_energy += k.energy_change;
    events.push_back({false, k.time});
  }
  void on_sample(const StateView<D>& s) override {
    events.push_back({true, s.time});
    sample_times.push_back(s.time);
    double e = 0.0;
    for (const auto& v : s.velocities) e += 0.5 * v.squaredNorm();
    sample_energy.push_back(e);
  }
  void merge(const Observer<D>&) override {}
  void report(Report&) const override {}
  void save_state(ByteWriter&) const override {}
  void load_state(ByteReader&) override {}
  std::unique_ptr<Observer<D>> clone_empty() const override { return std::make_unique<Recorder>(); }

  std::vector<CollisionRecord<D>> records;
  std::vector<KickRecord<D>> kicks;
  double kick_energy = 0.0;
  std::vector<Event> events;
  std::vector<double> sample_times, sample_energy;
};

}  // namespace kickgas::test_support
