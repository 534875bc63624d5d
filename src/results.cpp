#include "kickgas/results.hpp"

#include "kickgas/verdicts.hpp"
#include "json_text.hpp"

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

void merge_replicas(PointResult& point) {
  point.merged = Report{};
  for (const auto& r : point.replicas) point.merged.merge(r.outcome.report);
}

std::map<std::string, Estimate> point_estimates(const PointResult& point) {
  std::map<std::string, Estimate> out;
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
