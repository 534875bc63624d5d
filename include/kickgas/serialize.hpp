#pragma once
// A flat byte encoding of replica outcomes, for the driver's MPI gather and for checkpoints.
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "kickgas/observer.hpp"
#include "kickgas/run.hpp"

namespace kickgas {

class ByteWriter {
 public:
  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* p = reinterpret_cast<const char*>(&v);
    bytes.insert(bytes.end(), p, p + sizeof(T));
  }
  void put_string(const std::string& s) {
    put<std::uint64_t>(s.size());
    bytes.insert(bytes.end(), s.begin(), s.end());
  }
  template <class T>
  void put_vector(const std::vector<T>& v) {
    put<std::uint64_t>(v.size());
    const auto* p = reinterpret_cast<const char*>(v.data());
    bytes.insert(bytes.end(), p, p + v.size() * sizeof(T));
  }
  std::vector<char> bytes;
};

class ByteReader {
 public:
  ByteReader(const char* data, std::size_t size) : p_(data), end_(data + size) {}
  template <class T>
  T get() {
    T v;
    need(sizeof(T));
    std::memcpy(&v, p_, sizeof(T));
    p_ += sizeof(T);
    return v;
  }
  std::string get_string() {
    const auto n = get<std::uint64_t>();
    need(n);
    std::string s(p_, p_ + n);
    p_ += n;
    return s;
  }
  template <class T>
  std::vector<T> get_vector() {
    const auto n = get<std::uint64_t>();
    need(n * sizeof(T));
    std::vector<T> v(n);
    std::memcpy(v.data(), p_, n * sizeof(T));
    p_ += n * sizeof(T);
    return v;
  }
  bool done() const { return p_ == end_; }

 private:
  void need(std::size_t n) const {
    if (static_cast<std::size_t>(end_ - p_) < n) throw std::runtime_error("truncated record");
  }
  const char* p_;
  const char* end_;
};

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
  return r;
}

inline void write_outcome(ByteWriter& w, const ReplicaOutcome& o) {
  write_report(w, o.report);
  w.put(o.collisions); w.put(o.kicks); w.put(o.simulated_time); w.put(o.wall_seconds);
  w.put(o.cell_crossings); w.put(o.windows); w.put<std::uint64_t>(o.engine_bytes);
  w.put<std::uint8_t>(o.failed ? 1 : 0);
  w.put_string(o.error);
}

inline ReplicaOutcome read_outcome(ByteReader& rd) {
  ReplicaOutcome o;
  o.report = read_report(rd);
  o.collisions = rd.get<std::uint64_t>(); o.kicks = rd.get<std::uint64_t>();
  o.simulated_time = rd.get<double>(); o.wall_seconds = rd.get<double>();
  o.cell_crossings = rd.get<std::uint64_t>(); o.windows = rd.get<std::uint64_t>();
  o.engine_bytes = rd.get<std::uint64_t>();
  o.failed = rd.get<std::uint8_t>() != 0;
  o.error = rd.get_string();
  return o;
}

}  // namespace kickgas
