#pragma once
// Base for observers whose results are per-batch series and histograms: merge appends them.
#include <stdexcept>

#include "kickgas/observer.hpp"
#include "kickgas/serialize.hpp"

namespace kickgas {

template <int D, class Derived>
class SeriesObserver : public Observer<D> {
 public:
  void merge(const Observer<D>& other) override {
    const auto* o = dynamic_cast<const Derived*>(&other);
    if (!o) throw std::logic_error("merging observers of different kinds: " + this->name());
    results_.merge(o->results_);
  }
  void report(Report& out) const override { out.merge(results_); }
  // Observers that carry state across batches override these and call the base versions.
  void save_state(ByteWriter& out) const override { write_report(out, results_); }
  void load_state(ByteReader& in) override { results_ = read_report(in); }

 protected:
  void push(const std::string& key, double value) { results_.series[key].push_back(value); }
  Report results_;
};

}  // namespace kickgas
