#include "kickgas/results.hpp"

#include "kickgas/serialize.hpp"
#include "kickgas/verdicts.hpp"
#include "json_text.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <map>
#include <sstream>
#include <utility>
#include <stdexcept>
#include <unistd.h>

namespace kickgas {

std::uint64_t PointResult::collisions() const {
  std::uint64_t c = 0;
  for (const auto& r : replicas) c += r.outcome.collisions;
  return c;
}

PointPerformance point_performance(const PointResult& point) {
  PointPerformance p;
  double collisions = 0.0, particle_kicks = 0.0;
  for (const auto& r : point.replicas) {
    p.wall_seconds += r.outcome.wall_seconds;
    p.production_wall_seconds += r.outcome.production_wall_seconds;
    collisions += static_cast<double>(r.outcome.collisions);
    particle_kicks += static_cast<double>(point.model.N) * static_cast<double>(r.outcome.kicks);
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  p.collisions_per_second = p.production_wall_seconds > 0.0 ? collisions / p.production_wall_seconds : nan;
  p.ns_per_particle_kick = particle_kicks > 0.0 ? 1e9 * p.production_wall_seconds / particle_kicks : nan;
  return p;
}

namespace {

// The first pass's partial sums of a point (merge_replicas).
struct PointSums {
  std::map<std::string, SeriesSums> series;
  std::map<std::string, std::uint64_t> array_widths;
  std::map<std::string, Histogram> histograms;
  std::map<std::string, std::pair<std::uint64_t, std::string>> notes;  // by the row that set it: the last wins
  std::map<std::string, obs::ContactProfileSums> contact;              // by side

  void merge(const PointSums& o) {
    for (const auto& [k, v] : o.series) series[k].merge_first(v);
    for (const auto& [k, w] : o.array_widths) array_widths[k] = std::max(array_widths[k], w);
    for (const auto& [k, h] : o.histograms) {
      auto it = histograms.find(k);
      if (it == histograms.end()) histograms.emplace(k, h); else it->second.merge(h);
    }
    for (const auto& [k, v] : o.notes) {
      auto it = notes.find(k);
      if (it == notes.end() || it->second.first < v.first) notes[k] = v;
    }
    for (const auto& [k, c] : o.contact) contact[k].merge(c);
  }
  void save(ByteWriter& w) const {
    w.put<std::uint64_t>(series.size());
    for (const auto& [k, v] : series) { w.put_string(k); v.save_first(w); }
    w.put<std::uint64_t>(array_widths.size());
    for (const auto& [k, v] : array_widths) { w.put_string(k); w.put(v); }
    w.put<std::uint64_t>(histograms.size());
    for (const auto& [k, h] : histograms) {
      w.put_string(k);
      w.put(h.lo); w.put(h.hi); w.put(h.underflow); w.put(h.overflow);
      w.put_vector(h.counts);
    }
    w.put<std::uint64_t>(notes.size());
    for (const auto& [k, v] : notes) { w.put_string(k); w.put(v.first); w.put_string(v.second); }
    w.put<std::uint64_t>(contact.size());
    for (const auto& [k, c] : contact) { w.put_string(k); c.save(w); }
  }
  void load(ByteReader& r) {
    for (auto n = r.get<std::uint64_t>(); n > 0; --n) { const auto k = r.get_string(); series[k].load_first(r); }
    for (auto n = r.get<std::uint64_t>(); n > 0; --n) { const auto k = r.get_string(); array_widths[k] = r.get<std::uint64_t>(); }
    for (auto n = r.get<std::uint64_t>(); n > 0; --n) {
      const auto k = r.get_string();
      Histogram h;
      h.lo = r.get<double>(); h.hi = r.get<double>();
      h.underflow = r.get<std::uint64_t>(); h.overflow = r.get<std::uint64_t>();
      h.counts = r.get_vector<std::uint64_t>();
      histograms[k] = std::move(h);
    }
    for (auto n = r.get<std::uint64_t>(); n > 0; --n) {
      const auto k = r.get_string();
      const auto row = r.get<std::uint64_t>();
      notes[k] = {row, r.get_string()};
    }
    for (auto n = r.get<std::uint64_t>(); n > 0; --n) { const auto k = r.get_string(); contact[k].load(r); }
  }
};

template <class T>
std::vector<char> bytes_of(const T& sums) {
  ByteWriter w;
  sums.save(w);
  return std::move(w.bytes);
}
template <class T>
T from_bytes(const std::vector<char>& bytes) {
  T sums;
  ByteReader r(bytes.data(), bytes.size());
  sums.load(r);
  return sums;
}

// The second pass: the squares about the grand means, per series.
struct SecondPass {
  std::map<std::string, SeriesSums> series;
  void merge(const SecondPass& o) {
    for (const auto& [k, v] : o.series) series[k].merge_second(v);
  }
  void save(ByteWriter& w) const {
    w.put<std::uint64_t>(series.size());
    for (const auto& [k, v] : series) { w.put_string(k); v.save_second(w); }
  }
  void load(ByteReader& r) {
    for (auto n = r.get<std::uint64_t>(); n > 0; --n) { const auto k = r.get_string(); series[k].load_second(r); }
  }
};

struct SumVector {
  std::vector<ExactSum> sums;
  void merge(const SumVector& o) {
    for (std::size_t k = 0; k < sums.size() && k < o.sums.size(); ++k) sums[k].merge(o.sums[k]);
  }
  void save(ByteWriter& w) const {
    w.put<std::uint64_t>(sums.size());
    for (const auto& s : sums) s.save(w);
  }
  void load(ByteReader& r) {
    sums.resize(r.get<std::uint64_t>());
    for (auto& s : sums) s.load(r);
  }
};

// Partial sums of type T combined over the processes (unchanged without a combine).
template <class T>
T combined(const T& mine, const Combine& combine) {
  if (!combine) return mine;
  const MergeBytes merge = [](const std::vector<char>& a, const std::vector<char>& b) {
    T x = from_bytes<T>(a);
    x.merge(from_bytes<T>(b));
    return bytes_of(x);
  };
  return from_bytes<T>(combine(bytes_of(mine), merge));
}

const std::vector<double>* find_vector(const std::map<std::string, std::vector<double>>& m, const std::string& name) {
  auto it = m.find(name);
  return it == m.end() ? nullptr : &it->second;
}

}  // namespace

void merge_replicas(PointResult& point, const Combine& combine) {
  // First pass: counts, sums, histograms, notes, layout.
  PointSums mine;
  for (std::size_t row = 0; row < point.replicas.size(); ++row) {
    const Report& r = point.replicas[row].outcome.report;
    for (const auto& [k, v] : r.series) mine.series[k].add_first(v);
    for (const auto& [k, v] : r.arrays) mine.array_widths[k] = std::max<std::uint64_t>(mine.array_widths[k], v.size());
    for (const auto& [k, h] : r.histograms) {
      auto it = mine.histograms.find(k);
      if (it == mine.histograms.end()) mine.histograms.emplace(k, h); else it->second.merge(h);
    }
    for (const auto& [k, v] : r.notes) mine.notes[k] = {row, v};
    if (const auto* S = find_vector(r.series, "static_samples"))
      for (const char* side : {"", "_minus", "_plus"})
        if (const auto* rows = find_vector(r.arrays, std::string("g_contact_log") + side)) mine.contact[side].add(*rows, *S);
  }
  const PointSums all = combined(mine, combine);

  // Second pass: the squares about the grand means.
  SecondPass second;
  for (const auto& [k, v] : all.series) second.series[k];
  for (const auto& row : point.replicas)
    for (const auto& [k, v] : row.outcome.report.series) {
      const SeriesSums& s = all.series.at(k);
      second.series[k].add_second(v, s.mean(), s.mean_of_replica_means());
    }
  const SecondPass squares = combined(second, combine);

  point.merged = Report{};
  point.merged.histograms = all.histograms;
  for (const auto& [k, v] : all.notes) point.merged.notes[k] = v.second;
  point.statistics.clear();
  for (auto [k, s] : all.series) {
    s.merge_second(squares.series.at(k));
    SeriesStatistics& st = point.statistics[k];
    st.estimate = s.estimate();
    st.correlation = batch_correlation(s);
    st.scatter_ratio = replica_scatter_ratio(s);
    st.sequences = s.sequences;
    st.longest = s.longest;
  }
  point.array_widths.clear();
  for (const auto& [k, w] : all.array_widths) point.array_widths[k] = w;
  point.contact_fits.clear();
  point.reduced = true;
  if (combine) {
    // The contact fits diagnose_contact reads (collective: their jackknife sums are combined).
    const obs::CombineSums combine_sums = [&](std::vector<ExactSum>& sums) { sums = combined(SumVector{sums}, combine).sums; };
    prepare_contact_fits(point, all.contact, [&](const std::string& side) -> obs::ContactBatches {
      return [&point, side](const std::function<void(double, const double*)>& visit) {
        for (const auto& row : point.replicas) {
          const Report& r = row.outcome.report;
          const auto* S = find_vector(r.series, "static_samples");
          const auto* rows = find_vector(r.arrays, "g_contact_log" + side);
          if (!S || !rows || rows->size() != S->size() * obs::kContactLogRow) continue;
          for (std::size_t b = 0; b < S->size(); ++b) visit((*S)[b], rows->data() + b * obs::kContactLogRow);
        }
      };
    }, combine_sums);
  } else {
    for (const auto& row : point.replicas) {
      for (const auto& [k, v] : row.outcome.report.series) point.merged.series[k].insert(point.merged.series[k].end(), v.begin(), v.end());
      for (const auto& [k, v] : row.outcome.report.arrays) point.merged.arrays[k].insert(point.merged.arrays[k].end(), v.begin(), v.end());
    }
  }
}

bool has_series(const PointResult& point, const std::string& name) {
  return point.reduced ? point.statistics.contains(name) : point.merged.series.contains(name);
}

std::map<std::string, Estimate> point_estimates(const PointResult& point) {
  std::map<std::string, Estimate> out;
  if (point.reduced)
    for (const auto& [name, s] : point.statistics) out[name] = s.estimate;
  else
    for (const auto& [name, values] : point.merged.series) out[name] = estimate(values);
  return out;
}

Verdicts point_verdicts(const PointResult& point) { return diagnose(point); }

namespace {

std::string dump(const nlohmann::ordered_json& value) {
  return value.dump(-1, ' ', true, nlohmann::ordered_json::error_handler_t::replace);
}

nlohmann::ordered_json target_members(const PointTarget& target) {
  nlohmann::ordered_json stderrs = nlohmann::ordered_json::object();
  for (const auto& c : target.checks)
    stderrs[c.name] = {{"target", c.target},
                       {"mean", c.mean},
                       {"stderr", c.stderr_of_mean},
                       {"relative_stderr", c.relative},
                       {"reached", c.reached}};
  return {{"target_reached", target.reached}, {"target_stderr", stderrs}};
}

nlohmann::ordered_json point_json(const PointResult& pt) {
  nlohmann::ordered_json j = {{"alpha", pt.model.alpha},      {"phi", pt.model.phi},
                              {"N", pt.model.N},              {"dim", pt.model.dim},
                              {"K", pt.model.kicks_per_collision}, {"replicas", pt.replicas.size()},
                              {"collisions", pt.collisions()}};
  nlohmann::ordered_json errors = nlohmann::ordered_json::array();
  for (const auto& r : pt.replicas)
    if (r.outcome.failed) errors.push_back(r.outcome.error);
  if (!errors.empty()) j["errors"] = errors;
  nlohmann::ordered_json observables = nlohmann::ordered_json::object();
  const Verdicts verdicts = point_verdicts(pt);
  for (const auto& [name, est] : point_estimates(pt)) {
    nlohmann::ordered_json o = {{"mean", est.mean}, {"stderr", est.stderr_of_mean}};
    if (auto v = verdicts.find(name); v != verdicts.end()) {
      o["status"] = v->second.status;
      o["reason"] = v->second.reason;
      o["stderr_meaningful"] = v->second.stderr_meaningful;
    }
    observables[name] = o;
  }
  j["observables"] = observables;
  if (!pt.merged.notes.empty()) {
    nlohmann::ordered_json notes = nlohmann::ordered_json::object();
    for (const auto& [k, v] : pt.merged.notes) notes[k] = v;
    j["notes"] = notes;
  }
  return j;
}

}  // namespace

std::string json_text(const nlohmann::ordered_json& object) {
  std::string s = "{";
  bool first = true;
  for (const auto& [key, value] : object.items()) {
    s += (first ? "" : ",\n") + dump(key) + ":";
    first = false;
    if (!value.is_array()) {
      s += dump(value);
      continue;
    }
    s += "[";
    for (std::size_t k = 0; k < value.size(); ++k) s += (k ? ",\n" : "\n") + dump(value[k]);
    s += "\n]";
  }
  return s + "}\n";
}

std::string summary_json(const std::vector<PointResult>& points, const std::optional<RunReport>& run) {
  nlohmann::ordered_json summary = nlohmann::ordered_json::object();
  if (run) {
    nlohmann::ordered_json r = {{"mode", run->target_mode ? "target" : "fixed"},
                                {"rounds", run->rounds},
                                {"stopped_by_walltime", run->stopped_by_walltime},
                                {"machine_dependent", run->stopped_by_walltime}};
    if (!run->note.empty()) r["note"] = run->note;
    summary["run"] = r;
  }
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (std::size_t p = 0; p < points.size(); ++p) {
    nlohmann::ordered_json j = point_json(points[p]);
    if (run && p < run->points.size()) {
      const PointRunReport& m = run->points[p];
      j["core_seconds"] = m.core_seconds;
      j["collisions_with_equilibration"] = m.collisions_with_equilibration;
      const PointPerformance perf = point_performance(points[p]);
      j["performance"] = {{"machine_dependent", true},
                          {"collisions_per_second", perf.collisions_per_second},
                          {"ns_per_particle_kick", perf.ns_per_particle_kick},
                          {"production_wall_seconds", perf.production_wall_seconds}};
      if (m.target) j.update(target_members(*m.target));
    }
    list.push_back(std::move(j));
  }
  summary["points"] = std::move(list);
  return json_text(summary);
}

void write_file_atomically(const std::string& path, const std::string& contents) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + tmp);
    out << contents;
    out.flush();
    if (!out) throw std::runtime_error("error writing " + tmp);
  }
  std::filesystem::rename(tmp, path);
}

std::string summary_table(const std::vector<PointResult>& points) {
  const char* names[] = {"T_over_TE", "omega_over_omegaE", "omega_over_omegaE_T", "Z",
                         "energy_balance", "a2"};
  std::ostringstream s;
  s << std::left << std::setw(7) << "alpha" << std::setw(7) << "phi" << std::setw(7) << "K" << std::setw(8) << "N"
    << std::setw(5) << "R" << std::setw(12) << "collisions";
  for (const char* n : names) s << std::setw(24) << n;
  s << std::setw(14) << "coll/s" << "\n";
  for (const auto& pt : points) {
    const auto est = point_estimates(pt);
    const Verdicts verdicts = point_verdicts(pt);
    s << std::left << std::setw(7) << pt.model.alpha << std::setw(7) << pt.model.phi << std::setw(7)
      << pt.model.kicks_per_collision << std::setw(8) << pt.model.N << std::setw(5) << pt.replicas.size() << std::setw(12) << pt.collisions();
    for (const char* n : names) {
      auto it = est.find(n);
      std::ostringstream cell;
      auto v = verdicts.find(n);
      if (it == est.end()) cell << "-";
      else if (v != verdicts.end() && !v->second.stderr_meaningful)
        cell << std::setprecision(5) << it->second.mean << " (" << v->second.status << ")";
      else cell << std::setprecision(5) << it->second.mean << " +- " << std::setprecision(2)
                << it->second.stderr_of_mean;
      s << std::setw(24) << cell.str();
    }
    std::ostringstream rate;
    if (const double r = point_performance(pt).collisions_per_second; std::isfinite(r)) rate << std::setprecision(3) << r;
    s << std::setw(14) << rate.str() << "\n";
    for (const auto& r : pt.replicas)
      if (r.outcome.failed) s << "  replica " << r.replica << " stopped: " << r.outcome.error << "\n";
    // Statistics without a meaningful error bar, one line per (status, reason): the heavy-tailed
    // averages of a point share one diagnosis.
    std::map<std::pair<std::string, std::string>, std::string> flagged;
    for (const auto& [name, v] : verdicts) {
      if (v.stderr_meaningful) continue;
      std::string& list = flagged[{v.status, v.reason}];
      list += (list.empty() ? "" : ", ") + name;
    }
    for (const auto& [why, list] : flagged) s << "  " << list << ": " << why.first << " (" << why.second << ")\n";
    // Verdicts that keep a column's error bar but qualify it (e.g. "unchecked"): one line per
    // status, naming the columns, with the first one's reason.
    std::map<std::string, std::pair<std::string, std::string>> qualified;  // status: names, reason
    for (const char* n : names)
      if (auto v = verdicts.find(n); v != verdicts.end() && v->second.stderr_meaningful) {
        auto [entry, fresh] = qualified.try_emplace(v->second.status, n, v->second.reason);
        if (!fresh) entry->second.first += std::string(", ") + n;
      }
    for (const auto& [status, what] : qualified)
      s << "  " << what.first << ": " << status << " (" << what.second << ")\n";
  }
  return s.str();
}

}  // namespace kickgas
