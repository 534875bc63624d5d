#pragma once
// "recollisions": how often a pair collides again (paper Sec. III F and its table; docs/observables.md).
//
// Each particle remembers the partners of its last two collisions, last[i] and prev[i]. A collision
// of i and j is
//   R0 (noise-induced recollision)  if last[i] = j and last[j] = i: the pair's previous collision
//        was with each other and neither collided with anybody in between;
//   R1 (recollision after one collision with a third particle)  if, for one of the two (say i),
//        last[i] = k != j and prev[i] = j while last[j] = i: since their previous collision exactly
//        one of them had exactly one other collision, and the other had none.
// R0 and R1 are per-batch fractions of the collisions whose two particles both have at least two
// recorded collisions (so that both histories are known; the history carries over from batch to
// batch and starts at the beginning of production).
#include <algorithm>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <vector>

#include "kickgas/observables/common.hpp"
#include "kickgas/observables/series_observer.hpp"

namespace kickgas {

template <int D>
class RecollisionObserver : public SeriesObserver<D, RecollisionObserver<D>> {
 public:
  explicit RecollisionObserver(int particles)
      : last_(static_cast<std::size_t>(particles), -1), prev_(static_cast<std::size_t>(particles), -1),
        seen_(static_cast<std::size_t>(particles), 0) {}
  std::string name() const override { return "recollisions"; }
  std::unique_ptr<Observer<D>> clone_empty() const override {
    return std::make_unique<RecollisionObserver<D>>(static_cast<int>(last_.size()));
  }

  void begin_batch(const StateView<D>&) override { qualified_ = r0_ = r1_ = 0; }
  void on_collision(const CollisionRecord<D>& c) override {
    const auto i = static_cast<std::size_t>(c.i), j = static_cast<std::size_t>(c.j);
    if (seen_[i] >= 2 && seen_[j] >= 2) {
      ++qualified_;
      if (last_[i] == c.j && last_[j] == c.i) ++r0_;
      else if ((last_[j] == c.i && prev_[i] == c.j) || (last_[i] == c.j && prev_[j] == c.i)) ++r1_;
    }
    prev_[i] = last_[i];
    last_[i] = c.j;
    prev_[j] = last_[j];
    last_[j] = c.i;
    seen_[i] = static_cast<std::uint8_t>(std::min(seen_[i] + 1, 2));
    seen_[j] = static_cast<std::uint8_t>(std::min(seen_[j] + 1, 2));
  }
  // The partner histories carry over from batch to batch, so a checkpoint carries them.
  void save_state(ByteWriter& out) const override {
    Base::save_state(out);
    out.put_vector(last_);
    out.put_vector(prev_);
    out.put_vector(seen_);
  }
  void load_state(ByteReader& in) override {
    Base::load_state(in);
    auto last = in.get_vector<int>(), prev = in.get_vector<int>();
    auto seen = in.get_vector<std::uint8_t>();
    if (last.size() != last_.size() || prev.size() != last_.size() || seen.size() != last_.size())
      throw std::runtime_error("recollisions: checkpoint for a different N");
    last_ = std::move(last);
    prev_ = std::move(prev);
    seen_ = std::move(seen);
  }
  void end_batch(const StateView<D>&, const BatchInfo&) override {
    if (qualified_ == 0) return;
    const double q = static_cast<double>(qualified_);
    this->push("R0", static_cast<double>(r0_) / q);
    this->push("R1", static_cast<double>(r1_) / q);
  }

 private:
  using Base = SeriesObserver<D, RecollisionObserver<D>>;
  std::vector<int> last_, prev_;      // partners of each particle's last two collisions (-1: none)
  std::vector<std::uint8_t> seen_;    // recorded collisions of each particle, saturating at 2
  std::uint64_t qualified_ = 0, r0_ = 0, r1_ = 0;
};

}  // namespace kickgas
