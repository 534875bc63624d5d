#pragma once
// A flat byte encoding of replica outcomes, for the driver's MPI gather and for checkpoints.
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "kickgas/bytes.hpp"
#include "kickgas/observer.hpp"
#include "kickgas/run.hpp"

namespace kickgas {

inline void write_report(ByteWriter& w, const Report& r) {
  w.put<std::uint64_t>(r.series.size());
  for (const auto& [k, v] : r.series) { w.put_string(k); w.put_vector(v); }
  w.put<std::uint64_t>(r.histograms.size());
  for (const auto& [k, h] : r.histograms) {
    w.put_string(k);
    w.put(h.lo); w.put(h.hi); w.put(h.underflow); w.put(h.overflow);
    w.put_vector(h.counts);
  }
  w.put<std::uint64_t>(r.notes.size());
  for (const auto& [k, v] : r.notes) { w.put_string(k); w.put_string(v); }
  w.put<std::uint64_t>(r.arrays.size());
  for (const auto& [k, v] : r.arrays) { w.put_string(k); w.put_vector(v); }
}

inline Report read_report(ByteReader& rd) {
  Report r;
  for (auto n = rd.get<std::uint64_t>(); n > 0; --n) {
    auto k = rd.get_string();
    r.series[k] = rd.get_vector<double>();
  }
  for (auto n = rd.get<std::uint64_t>(); n > 0; --n) {
    auto k = rd.get_string();
    Histogram h;
    h.lo = rd.get<double>(); h.hi = rd.get<double>();
    h.underflow = rd.get<std::uint64_t>(); h.overflow = rd.get<std::uint64_t>();
    h.counts = rd.get_vector<std::uint64_t>();
    r.histograms[k] = std::move(h);
  }
  for (auto n = rd.get<std::uint64_t>(); n > 0; --n) {
    auto k = rd.get_string();
    r.notes[k] = rd.get_string();
  }
  for (auto n = rd.get<std::uint64_t>(); n > 0; --n) {
    auto k = rd.get_string();
    r.arrays[k] = rd.get_vector<double>();
  }
  return r;
}

inline void write_outcome(ByteWriter& w, const ReplicaOutcome& o) {
  write_report(w, o.report);
  w.put(o.collisions); w.put(o.kicks); w.put(o.simulated_time); w.put(o.wall_seconds);
  w.put(o.production_wall_seconds);
  w.put(o.frames);
  w.put(o.cell_crossings); w.put(o.windows); w.put<std::uint64_t>(o.engine_bytes);
  w.put(o.missed_contact_bound);
  w.put<std::uint8_t>(o.failed ? 1 : 0);
  w.put_string(o.error);
}

inline ReplicaOutcome read_outcome(ByteReader& rd) {
  ReplicaOutcome o;
  o.report = read_report(rd);
  o.collisions = rd.get<std::uint64_t>(); o.kicks = rd.get<std::uint64_t>();
  o.simulated_time = rd.get<double>(); o.wall_seconds = rd.get<double>();
  o.production_wall_seconds = rd.get<double>();
  o.frames = rd.get<std::uint64_t>();
  o.cell_crossings = rd.get<std::uint64_t>(); o.windows = rd.get<std::uint64_t>();
  o.engine_bytes = rd.get<std::uint64_t>();
  o.missed_contact_bound = rd.get<double>();
  o.failed = rd.get<std::uint8_t>() != 0;
  o.error = rd.get_string();
  return o;
}

// An engine's snapshot (Engine::Snapshot, NoisePathEngine::Snapshot), field by field in the
// order of its fields() list: the one place a snapshot's layout in a checkpoint is defined.
template <class T>
struct is_std_vector : std::false_type {};
template <class T, class A>
struct is_std_vector<std::vector<T, A>> : std::true_type {};

template <class Snapshot>
void write_snapshot(ByteWriter& w, const Snapshot& s) {
  Snapshot::fields(s, [&](const auto& field) {
    if constexpr (is_std_vector<std::decay_t<decltype(field)>>::value) w.put_vector(field);
    else w.put(field);
  });
}

template <class Snapshot>
Snapshot read_snapshot(ByteReader& r) {
  Snapshot s{};
  Snapshot::fields(s, [&](auto& field) {
    using T = std::decay_t<decltype(field)>;
    if constexpr (is_std_vector<T>::value) field = r.get_vector<typename T::value_type>();
    else field = r.get<T>();
  });
  return s;
}

}  // namespace kickgas
