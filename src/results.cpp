#include "kickgas/results.hpp"

#include "kickgas/verdicts.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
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

bool is_performance_series(const std::string& name) {
  return name == "collisions_per_second" || name == "ns_per_particle_kick";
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

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) { out += ' '; continue; }
    out += c;
  }
  return out + "\"";
}

}  // namespace

std::string summary_json(const std::vector<PointResult>& points, const std::vector<std::string>& point_members,
                         const std::string& run_members) {
  std::ostringstream s;
  s << "{";
  if (!run_members.empty()) s << "\"run\": {" << run_members << "},\n ";
  s << "\"points\": [";
  for (std::size_t p = 0; p < points.size(); ++p) {
    const auto& pt = points[p];
    s << (p ? ",\n  " : "\n  ") << "{\"alpha\": " << json_number(pt.model.alpha)
      << ", \"phi\": " << json_number(pt.model.phi) << ", \"N\": " << pt.model.N
      << ", \"dim\": " << pt.model.dim << ", \"K\": " << json_number(pt.model.kicks_per_collision)
      << ", \"replicas\": " << pt.replicas.size() << ", \"collisions\": " << pt.collisions();
    std::vector<std::string> errors;
    for (const auto& r : pt.replicas)
      if (r.outcome.failed) errors.push_back(r.outcome.error);
    if (!errors.empty()) {
      s << ", \"errors\": [";
      for (std::size_t e = 0; e < errors.size(); ++e) s << (e ? ", " : "") << json_string(errors[e]);
      s << "]";
    }
    s << ", \"observables\": {";
    bool first = true;
    const Verdicts verdicts = point_verdicts(pt);
    for (const auto& [name, est] : point_estimates(pt)) {
      s << (first ? "" : ", ") << json_string(name) << ": {\"mean\": " << json_number(est.mean)
        << ", \"stderr\": " << json_number(est.stderr_of_mean);
      if (auto v = verdicts.find(name); v != verdicts.end())
        s << ", \"status\": " << json_string(v->second.status) << ", \"reason\": " << json_string(v->second.reason)
          << ", \"stderr_meaningful\": " << (v->second.stderr_meaningful ? "true" : "false");
      s << "}";
      first = false;
    }
    s << "}";
    if (!pt.merged.notes.empty()) {
      s << ", \"notes\": {";
      bool f = true;
      for (const auto& [k, v] : pt.merged.notes) {
        s << (f ? "" : ", ") << json_string(k) << ": " << json_string(v);
        f = false;
      }
      s << "}";
    }
    if (p < point_members.size() && !point_members[p].empty()) s << ", " << point_members[p];
    s << "}";
  }
  s << "\n]}\n";
  return s.str();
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
    auto it = est.find("collisions_per_second");
    std::ostringstream rate;
    if (it != est.end()) rate << std::setprecision(3) << it->second.mean;
    s << std::setw(14) << rate.str() << "\n";
    for (const auto& r : pt.replicas)
      if (r.outcome.failed) s << "  replica " << r.replica << " stopped: " << r.outcome.error << "\n";
    // Statistics without a meaningful error bar, one line per (status, reason): the heavy-tailed
    // averages of a point share one diagnosis.
    std::map<std::pair<std::string, std::string>, std::string> flagged;
    for (const auto& [name, v] : verdicts) {
      if (v.stderr_meaningful) continue;
      std::string& names = flagged[{v.status, v.reason}];
      names += (names.empty() ? "" : ", ") + name;
    }
    for (const auto& [why, names] : flagged) s << "  " << names << ": " << why.first << " (" << why.second << ")\n";
    // Verdicts that keep a column's error bar but qualify it (e.g. "unchecked"): one line per
    // status, naming the columns, with the first one's reason.
    std::map<std::string, std::pair<std::string, std::string>> qualified;  // status: names, reason
    for (const char* n : names)
      if (auto v = verdicts.find(n); v != verdicts.end() && v->second.stderr_meaningful) {
        auto [it, fresh] = qualified.try_emplace(v->second.status, n, v->second.reason);
        if (!fresh) it->second.first += std::string(", ") + n;
      }
    for (const auto& [status, what] : qualified)
      s << "  " << what.first << ": " << status << " (" << what.second << ")\n";
  }
  return s.str();
}

}  // namespace kickgas
