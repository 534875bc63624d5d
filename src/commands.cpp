#include "kickgas/commands.hpp"

#include <mpi.h>

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <iostream>
#include <limits>
#include <cmath>
#include <iomanip>
#include <map>
#include <optional>
#include <sstream>
#include <set>
#include <tuple>
#include <utility>

#include "kickgas/config.hpp"
#include "kickgas/observable_info.hpp"
#include "kickgas/pair_command.hpp"
#include "kickgas/result_file.hpp"
#include "kickgas/results.hpp"
#include "kickgas/target.hpp"
#include "kickgas/theory.hpp"
#include "json_text.hpp"

namespace kickgas {

namespace {

// Shortest text that reads back as the same double.
std::string shortest(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string describe_point(const PointResult& pt) {
  return "alpha=" + shortest(pt.model.alpha) + " phi=" + shortest(pt.model.phi);
}

struct Input {
  std::string path;
  RunConfigParams params;
  std::vector<PointResult> points;
  std::vector<PointStreams> streams;
};

void check_compatible(const Input& first, const Input& other) {
  const auto& ignored = merge_ignored_options();
  std::set<std::string> keys;
  for (const auto& [k, v] : first.params.options) keys.insert(k);
  for (const auto& [k, v] : other.params.options) keys.insert(k);
  auto value = [](const Input& in, const std::string& key) {
    auto it = in.params.options.find(key);
    return it == in.params.options.end() ? std::string("(not set)") : it->second;
  };
  auto refuse = [&](const std::string& name, const std::string& a, const std::string& b) {
    std::string allowed;
    for (const auto& k : ignored) allowed += (allowed.empty() ? "" : ", ") + k;
    throw UsageError(other.path + " and " + first.path + " come from incompatible configurations: " + name +
                     " is " + a + " in " + first.path + " but " + b + " in " + other.path +
                     " (only " + allowed + " may differ)");
  };
  for (const auto& key : keys) {
    if (std::find(ignored.begin(), ignored.end(), key) != ignored.end()) continue;
    if (key == "seed") continue;  // a property of each point: checked where points meet
    const std::string a = value(first, key), b = value(other, key);
    if (a != b) refuse(key, a, b);
  }
  if (first.params.code_version != other.params.code_version)
    refuse("code_version", first.params.code_version, other.params.code_version);
}

struct MergedRow {
  ReplicaRow row;
  std::int64_t stream_point;
  std::size_t input;
};

struct MergedPoint {
  PointResult point;  // model and units from the first input that has it
  std::uint64_t seed = 0;
  std::size_t first_input = 0;
  std::vector<MergedRow> rows;
  Report histograms_and_notes;
  std::vector<std::size_t> inputs;
};

// The distinct values in order of first appearance, as text; the common text when every input
// wrote the same one.
std::string list_option(const std::vector<Input>& inputs, const std::string& key, const std::vector<double>& values) {
  bool same = true;
  const auto& first = inputs.front().params.options;
  auto f = first.find(key);
  for (const auto& in : inputs) {
    auto it = in.params.options.find(key);
    same = same && f != first.end() && it != in.params.options.end() && it->second == f->second;
  }
  if (same) return f->second;
  std::string out;
  for (double v : values) out += (out.empty() ? "" : ",") + shortest(v);
  return out;
}

// Different points whose replicas used the same random streams (seed, stream point, replica):
// allowed, but their fluctuations are correlated, which the user should know.
std::vector<std::string> shared_stream_warnings(const std::vector<PointResult>& points,
                                                const std::vector<PointStreams>& streams) {
  std::map<std::tuple<std::uint64_t, std::int64_t, int>, std::size_t> owner;
  std::map<std::pair<std::size_t, std::size_t>, int> shared;
  for (std::size_t p = 0; p < points.size(); ++p)
    for (std::size_t k = 0; k < points[p].replicas.size(); ++k) {
      const auto key = std::make_tuple(streams[p].seed, streams[p].stream_point[k], points[p].replicas[k].replica);
      auto [it, fresh] = owner.emplace(key, p);
      if (!fresh) ++shared[{it->second, p}];
    }
  std::vector<std::string> out;
  for (const auto& [pair, n] : shared)
    out.push_back("points " + describe_point(points[pair.first]) + " and " + describe_point(points[pair.second]) +
                  " share the random streams of " + std::to_string(n) + " replica(s) (seed " +
                  std::to_string(streams[pair.second].seed) +
                  "): their fluctuations are correlated; runs of different points should use different seeds");
  return out;
}

}  // namespace

const std::vector<std::string>& merge_ignored_options() {
  static const std::vector<std::string> names{"alpha",       "phi",   "replicas",  "first-replica",
                                              "output",      "summary-json", "checkpoint-interval",
                                              "resume",      "progress-interval", "quiet", "config",
                                              "overwrite",   "target-stderr", "max-walltime"};
  return names;
}

std::vector<std::string> merge_result_files(const std::vector<std::string>& paths, const std::string& output,
                                            bool overwrite) {
  if (paths.empty()) throw UsageError("no input files");
  {
    std::error_code ec;
    if (!overwrite && std::filesystem::exists(output, ec))
      throw UsageError("-o " + output + ": the file exists; pass --overwrite to replace it");
    const std::filesystem::path p(output);
    const auto dir = p.has_parent_path() ? p.parent_path() : std::filesystem::path(".");
    if (!std::filesystem::is_directory(dir, ec))
      throw UsageError("-o " + output + ": directory '" + dir.string() + "' does not exist");
  }
  std::vector<Input> inputs;
  for (const auto& path : paths) {
    Input in;
    in.path = path;
    try {
      in.points = read_result_file(path, in.params, &in.streams);
    } catch (const std::exception& e) {
      throw UsageError(std::string("cannot read ") + e.what());
    }
    if (!inputs.empty()) check_compatible(inputs.front(), in);
    inputs.push_back(std::move(in));
  }

  std::vector<MergedPoint> merged;
  std::map<std::pair<double, double>, std::size_t> where;
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    auto& in = inputs[i];
    for (std::size_t p = 0; p < in.points.size(); ++p) {
      PointResult& pt = in.points[p];
      const auto key = std::make_pair(pt.model.alpha, pt.model.phi);
      auto [it, fresh] = where.emplace(key, merged.size());
      if (fresh) {
        merged.emplace_back();
        merged.back().point.model = pt.model;
        merged.back().point.units = pt.units;
        merged.back().seed = in.streams[p].seed;
        merged.back().first_input = i;
      }
      MergedPoint& mp = merged[it->second];
      if (in.streams[p].seed != mp.seed)
        throw UsageError("point " + describe_point(pt) + " has seed " + std::to_string(mp.seed) + " in " +
                         inputs[mp.first_input].path + " but " + std::to_string(in.streams[p].seed) + " in " +
                         in.path + ": the replicas of one point must come from one seed (disjoint replica "
                         "ranges, --first-replica); only different points may have different seeds");
      mp.inputs.push_back(i);
      for (std::size_t k = 0; k < pt.replicas.size(); ++k)
        mp.rows.push_back({std::move(pt.replicas[k]), in.streams[p].stream_point[k], i});
      for (const auto& [name, h] : pt.merged.histograms) {
        auto [hit, added] = mp.histograms_and_notes.histograms.emplace(name, h);
        if (added) continue;
        const Histogram& mine = hit->second;
        if (mine.lo != h.lo || mine.hi != h.hi || mine.counts.size() != h.counts.size())
          throw UsageError("histogram " + name + " of point " + describe_point(pt) + " has " +
                           std::to_string(h.counts.size()) + " bins on [" + shortest(h.lo) + ", " + shortest(h.hi) +
                           ") in " + in.path + " but " + std::to_string(mine.counts.size()) + " bins on [" +
                           shortest(mine.lo) + ", " + shortest(mine.hi) + ") in an earlier input");
        hit->second.merge(h);
      }
      for (const auto& [k, v] : pt.merged.notes) mp.histograms_and_notes.notes[k] = v;
    }
  }

  std::vector<PointResult> points;
  std::vector<PointStreams> streams;
  std::vector<double> alphas, phis;
  std::int64_t first_replica = std::numeric_limits<std::int64_t>::max();
  std::set<std::size_t> counts;
  for (std::size_t p = 0; p < merged.size(); ++p) {
    MergedPoint& mp = merged[p];
    std::stable_sort(mp.rows.begin(), mp.rows.end(),
                     [](const MergedRow& a, const MergedRow& b) { return a.row.replica < b.row.replica; });
    for (std::size_t k = 1; k < mp.rows.size(); ++k)
      if (mp.rows[k].row.replica == mp.rows[k - 1].row.replica)
        throw UsageError("replica " + std::to_string(mp.rows[k].row.replica) + " of point " +
                         describe_point(mp.point) + " (seed " + std::to_string(mp.seed) + ") is in both " + inputs[mp.rows[k - 1].input].path + " and " + inputs[mp.rows[k].input].path);
    PointResult pt = std::move(mp.point);
    pt.index = static_cast<int>(p);
    streams.push_back({mp.seed, {}});
    for (auto& r : mp.rows) {
      streams.back().stream_point.push_back(r.stream_point);
      pt.replicas.push_back(std::move(r.row));
    }
    merge_replicas(pt);  // the rows' series in replica order (rows read from files carry no histograms)
    pt.merged.histograms = std::move(mp.histograms_and_notes.histograms);
    for (auto& [k, v] : mp.histograms_and_notes.notes) pt.merged.notes[k] = v;
    if (std::find(alphas.begin(), alphas.end(), pt.model.alpha) == alphas.end()) alphas.push_back(pt.model.alpha);
    if (std::find(phis.begin(), phis.end(), pt.model.phi) == phis.end()) phis.push_back(pt.model.phi);
    if (!pt.replicas.empty()) first_replica = std::min<std::int64_t>(first_replica, pt.replicas.front().replica);
    counts.insert(pt.replicas.size());
    points.push_back(std::move(pt));
  }

  const std::vector<std::string> warnings = shared_stream_warnings(points, streams);

  RunConfigParams params = inputs.front().params;
  params.seed = streams.empty() ? params.seed : streams.front().seed;
  params.options["seed"] = std::to_string(params.seed);
  params.points = static_cast<std::int64_t>(points.size());
  params.replicas_per_point = counts.size() == 1 ? static_cast<std::int64_t>(*counts.begin()) : 0;
  params.first_replica = first_replica == std::numeric_limits<std::int64_t>::max() ? 0 : first_replica;
  params.options["alpha"] = list_option(inputs, "alpha", alphas);
  params.options["phi"] = list_option(inputs, "phi", phis);
  params.options["replicas"] = std::to_string(params.replicas_per_point);
  params.options["first-replica"] = std::to_string(params.first_replica);
  params.options["output"] = output;
  params.merged_from.clear();
  for (const auto& in : inputs) {
    if (in.params.merged_from.empty()) params.merged_from.push_back(in.path);
    else params.merged_from.insert(params.merged_from.end(), in.params.merged_from.begin(), in.params.merged_from.end());
  }
  write_result_file(MPI_COMM_SELF, output, params, points, &streams);
  return warnings;
}

int summary_command(int argc, const char* const* argv) {
  bool json = false;
  std::vector<std::string> files;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--help" || a == "-h") {
      std::cout << "usage: kickgas summary RESULT.h5 [--json]\n"
                   "  prints the summary table of a result file (with --json, the summary JSON)\n";
      return 0;
    }
    if (a == "--json") json = true;
    else if (!a.empty() && a[0] == '-') {
      std::cerr << "kickgas summary: error: unknown option '" << a << "' (usage: kickgas summary RESULT.h5 [--json])\n";
      return 2;
    } else files.push_back(a);
  }
  if (files.size() != 1) {
    std::cerr << "kickgas summary: error: expected one result file, got " << files.size()
              << " (usage: kickgas summary RESULT.h5 [--json])\n";
    return 2;
  }
  std::vector<PointResult> points;
  RunConfigParams params;
  try {
    points = read_result_file(files[0], params);
  } catch (const std::exception& e) {
    std::cerr << "kickgas summary: error: cannot read " << e.what() << "\n";
    return 2;
  }
  const auto command = params.options.find("command");
  const bool pair_scene = command != params.options.end() && command->second == "pair";
  std::cout << (json ? summary_json(points) : pair_scene ? pair_summary_table(points) : summary_table(points));
  return 0;
}

int merge_command(int argc, const char* const* argv) {
  const char* usage = "usage: kickgas merge [--overwrite] -o OUT.h5 IN.h5 [IN.h5 ...]";
  std::string output;
  bool overwrite = false;
  std::vector<std::string> inputs;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--help" || a == "-h") {
      std::cout << usage << "\n  merges result files of separate jobs (disjoint replicas of the same configuration);\n"
                            "  an existing OUT.h5 is refused unless --overwrite is given\n";
      return 0;
    }
    if (a == "--overwrite") {
      overwrite = true;
      continue;
    }
    if (a == "-o" || a == "--output") {
      if (k + 1 >= argc) {
        std::cerr << "kickgas merge: error: " << a << " needs a file name (" << usage << ")\n";
        return 2;
      }
      output = argv[++k];
    } else if (a.rfind("--output=", 0) == 0) {
      output = a.substr(9);
    } else if (!a.empty() && a[0] == '-') {
      std::cerr << "kickgas merge: error: unknown option '" << a << "' (" << usage << ")\n";
      return 2;
    } else {
      inputs.push_back(a);
    }
  }
  if (output.empty() || inputs.empty()) {
    std::cerr << "kickgas merge: error: " << (output.empty() ? "-o OUT.h5 is required" : "no input files")
              << " (" << usage << ")\n";
    return 2;
  }
  try {
    for (const auto& w : merge_result_files(inputs, output, overwrite)) std::cerr << "kickgas merge: warning: " << w << "\n";
  } catch (const UsageError& e) {
    std::cerr << "kickgas merge: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "kickgas merge: error: " << e.what() << "\n";
    return 4;
  }
  return 0;
}

int plan_command(int argc, const char* const* argv) {
  const char* usage = "usage: kickgas plan PILOT.h5 --target-stderr NAME=REL[,...] [--replicas R] [--ranks P] [--json]";
  std::string pilot, targets_text;
  int first_round = 0, ranks = 1;
  bool json = false;
  const auto positive_int = [&](const std::string& option, const char* text, int& out) {
    int v = 0;
    const std::string t = text;
    const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    if (r.ec != std::errc() || r.ptr != t.data() + t.size() || v < 1 || v > kTargetMaxReplicas)
      throw UsageError(option + " " + t + ": allowed an integer 1 <= n <= " + std::to_string(kTargetMaxReplicas));
    out = v;
  };
  std::vector<TargetStderr> targets;
  try {
    for (int k = 1; k < argc; ++k) {
      const std::string a = argv[k];
      if (a == "--help" || a == "-h") {
        std::cout << usage << "\n"
                     "  predicts the replicas and core-hours `kickgas run --target-stderr` needs, from a pilot run's\n"
                     "  result file of the same configuration: per point, the SE scales as 1/sqrt(replicas) and a\n"
                     "  replica costs what it cost in the pilot (its wall_seconds). --replicas: the target run's\n"
                     "  first round (default: the pilot's replicas); --ranks: for the wall-time estimate.\n";
        return 0;
      }
      const bool has_value = k + 1 < argc;
      if (a == "--target-stderr" || a == "--replicas" || a == "--ranks") {
        if (!has_value) throw UsageError(a + " needs a value");
        const char* v = argv[++k];
        if (a == "--target-stderr") targets_text = v;
        else if (a == "--replicas") positive_int(a, v, first_round);
        else positive_int(a, v, ranks);
      } else if (a == "--json") {
        json = true;
      } else if (!a.empty() && a[0] == '-') {
        throw UsageError("unknown option '" + a + "'");
      } else if (pilot.empty()) {
        pilot = a;
      } else {
        throw UsageError("one pilot file expected, got " + pilot + " and " + a);
      }
    }
    if (pilot.empty()) throw UsageError("no pilot result file");
    if (targets_text.empty()) throw UsageError("--target-stderr is required");
    targets = parse_target_stderr(targets_text);
  } catch (const UsageError& e) {
    std::cerr << "kickgas plan: error: " << e.what() << " (" << usage << ")\n";
    return 2;
  }
  std::vector<PointResult> points;
  RunConfigParams params;
  try {
    points = read_result_file(pilot, params);
  } catch (const std::exception& e) {
    std::cerr << "kickgas plan: error: cannot read " << e.what() << "\n";
    return 2;
  }
  double total_core_seconds = 0.0;
  std::ostringstream text;
  nlohmann::ordered_json plan_points = nlohmann::ordered_json::array();
  text << std::left << std::setw(7) << "alpha" << std::setw(7) << "phi" << std::setw(8) << "pilot_R" << std::setw(9)
       << "plan_R" << std::setw(14) << "core-s/repl" << std::setw(12) << "core-hours" << "targets (relative stderr now -> target)\n";
  int status = 0;
  for (std::size_t p = 0; p < points.size(); ++p) {
    const PointResult& pt = points[p];
    const int n0 = static_cast<int>(pt.replicas.size());
    const PointTarget a = assess_target(pt, targets);
    double wall = 0.0;
    std::uint64_t production = 0;
    for (const auto& r : pt.replicas) {
      wall += r.outcome.wall_seconds;
      production += r.outcome.collisions;
    }
    const double per_replica = n0 > 0 ? wall / n0 : 0.0;
    const int start = first_round > 0 ? first_round : std::max(n0, 1);
    const int replicas = std::max(start, a.replicas_needed);
    const double core_seconds = replicas * per_replica;
    total_core_seconds += core_seconds;
    text << std::left << std::setw(7) << pt.model.alpha << std::setw(7) << pt.model.phi << std::setw(8) << n0
         << std::setw(9) << replicas << std::setw(14) << std::setprecision(3) << per_replica << std::setw(12)
         << core_seconds / 3600.0;
    nlohmann::ordered_json plan_targets = nlohmann::ordered_json::object();
    for (std::size_t k = 0; k < a.checks.size(); ++k) {
      const auto& c = a.checks[k];
      // The figure of merit: SE sqrt(production collisions), constant when the SE is set by statistics.
      const double merit = c.stderr_of_mean * std::sqrt(static_cast<double>(production));
      text << (k ? ", " : "") << c.name << " " << std::setprecision(3) << c.relative << " -> " << c.target;
      if (!c.resolved) text << " (not resolved by the pilot)";
      plan_targets[c.name] = {{"target", c.target},
                              {"relative_stderr", c.relative},
                              {"stderr_sqrt_collisions", merit},
                              {"replicas_needed", c.replicas_needed}};
    }
    text << "\n";
    plan_points.push_back({{"alpha", pt.model.alpha},
                           {"phi", pt.model.phi},
                           {"pilot_replicas", n0},
                           {"replicas", replicas},
                           {"core_seconds_per_replica", per_replica},
                           {"core_seconds", core_seconds},
                           {"resolved", a.resolved},
                           {"targets", plan_targets}});
    if (!a.resolved) {
      std::cerr << "kickgas plan: error: at alpha=" << shortest(pt.model.alpha) << " phi=" << shortest(pt.model.phi)
                << " the pilot does not resolve every target (absent, or mean within " << kResolvedMeanStderrs
                << " standard errors of 0): a longer pilot or another observable is needed\n";
      status = 2;
    }
  }
  if (json) {
    const nlohmann::ordered_json plan = {{"pilot", pilot},
                                         {"points", plan_points},
                                         {"core_seconds", total_core_seconds},
                                         {"core_hours", total_core_seconds / 3600.0},
                                         {"ranks", ranks},
                                         {"wall_seconds", total_core_seconds / ranks}};
    std::cout << json_text(plan);
  } else {
    std::cout << text.str() << "total: " << std::setprecision(3) << total_core_seconds / 3600.0 << " core-hours ("
              << total_core_seconds << " core-seconds); on " << ranks << " rank(s) about " << total_core_seconds / ranks
              << " s of wall time (plus the rounds' waits)\n";
  }
  return status;
}

namespace {

const char* kTheoryUsage =
    "usage: kickgas theory --phi PHI [--dimension 2|3] [--alpha A,B,...] [--points N | --bins N]\n"
    "                      [--injection-factor F] [--curves references,distributions,info]\n"
    "                      [--measured NAME=MEAN[:STDERR],...]  (with one --alpha)\n";

nlohmann::ordered_json number_or_null(double v) { return std::isfinite(v) ? nlohmann::ordered_json(v) : nullptr; }

}  // namespace

int theory_command(int argc, const char* const* argv) {
  int dim = 2;
  std::optional<double> phi;
  std::vector<double> alphas;
  int points = 401;
  double injection_factor = 1.0;
  int bins = 0;
  bool references = true, distributions = true, info = false;
  std::map<std::string, double> measured, measured_stderr;
  try {
    for (int k = 1; k < argc; ++k) {
      const std::string a = argv[k];
      if (a == "--help" || a == "-h") {
        std::cout << kTheoryUsage
                  << "  prints, as JSON, the kinetic-theory references of the statistics at each alpha (default:\n"
                     "  0, 0.005, ..., 1) and the theory densities of the histograms on N points (docs/theory.md)\n";
        return 0;
      }
      auto value = [&]() -> std::string {
        if (k + 1 >= argc) throw UsageError(a + " needs a value");
        return argv[++k];
      };
      if (a == "--dimension") {
        const auto v = parse_list(a.substr(2), value());
        if (v.size() != 1 || (v[0] != 2.0 && v[0] != 3.0)) throw UsageError("--dimension must be 2 or 3");
        dim = static_cast<int>(v[0]);
      } else if (a == "--phi") {
        const auto v = parse_list(a.substr(2), value());
        if (v.size() != 1 || !(v[0] > 0.0 && v[0] < 1.0)) throw UsageError("--phi must be one number in (0, 1)");
        phi = v[0];
      } else if (a == "--alpha") {
        alphas = parse_list(a.substr(2), value());
        for (double x : alphas)
          if (!(x >= 0.0 && x <= 1.0)) throw UsageError("--alpha: every value must lie in [0, 1]");
      } else if (a == "--points") {
        const auto v = parse_list(a.substr(2), value());
        if (v.size() != 1 || !(v[0] >= 2.0 && v[0] <= 1e5) || v[0] != std::floor(v[0]))
          throw UsageError("--points must be an integer in [2, 100000]");
        points = static_cast<int>(v[0]);
      } else if (a == "--bins") {
        const auto v = parse_list(a.substr(2), value());
        if (v.size() != 1 || !(v[0] >= 1.0 && v[0] <= 1e5) || v[0] != std::floor(v[0]))
          throw UsageError("--bins must be an integer in [1, 100000]");
        bins = static_cast<int>(v[0]);
      } else if (a == "--measured") {
        const std::string list = value();
        std::size_t start = 0;
        while (start < list.size()) {
          const std::size_t comma = std::min(list.find(',', start), list.size());
          const std::string item = list.substr(start, comma - start);
          const std::size_t eq = item.find('=');
          if (eq == std::string::npos || eq == 0) throw UsageError("--measured: '" + item + "' is not NAME=MEAN[:STDERR]");
          const std::string number = item.substr(eq + 1);
          const std::size_t colon = number.find(':');
          measured[item.substr(0, eq)] = parse_list(a.substr(2), number.substr(0, colon)).at(0);
          if (colon != std::string::npos) measured_stderr[item.substr(0, eq)] = parse_list(a.substr(2), number.substr(colon + 1)).at(0);
          start = comma + 1;
        }
      } else if (a == "--injection-factor") {
        const auto v = parse_list(a.substr(2), value());
        if (v.size() != 1 || !(v[0] > 0.0)) throw UsageError("--injection-factor must be one positive number");
        injection_factor = v[0];
      } else if (a == "--curves") {
        references = distributions = info = false;
        std::string list = value();
        std::size_t start = 0;
        while (start <= list.size()) {
          const std::size_t comma = std::min(list.find(',', start), list.size());
          const std::string item = list.substr(start, comma - start);
          if (item == "references") references = true;
          else if (item == "distributions") distributions = true;
          else if (item == "info") info = true;
          else throw UsageError("--curves: unknown curve set '" + item + "' (references, distributions, info)");
          start = comma + 1;
        }
      } else {
        throw UsageError("unknown option '" + a + "'");
      }
    }
    if (!phi) throw UsageError("--phi is required");
    if (!measured.empty() && alphas.size() != 1) throw UsageError("--measured needs exactly one --alpha");
  } catch (const UsageError& e) {
    std::cerr << "kickgas theory: error: " << e.what() << "\n" << kTheoryUsage;
    return 2;
  }
  if (alphas.empty())
    for (int k = 0; k <= 200; ++k) alphas.push_back(k / 200.0);

  std::vector<ReferencePoint> where;
  for (double alpha : alphas) {
    ReferencePoint r;
    r.alpha = alpha;
    r.phi = *phi;
    r.dim = dim;
    r.driven = alpha < 1.0;
    r.xi0_squared = r.driven ? theory::xi0_squared_for_TE(1.0, alpha, *phi, dim) : 0.0;
    r.injection_factor = r.driven ? injection_factor : 1.0;
    if (auto t = measured.find("T_over_TE"); t != measured.end()) r.measured_T_over_TE = t->second;
    where.push_back(r);
  }
  nlohmann::ordered_json out;
  out["dimension"] = dim;
  out["phi"] = *phi;
  out["injection_factor"] = injection_factor;
  out["units"] = "sigma = m = T_E = 1";
  out["constants"] = {{"chi_E", theory::chi_E(*phi, dim)},
                      {"number_density", theory::number_density(*phi, dim)},
                      {"omega_E", theory::omegaE(1.0, *phi, dim)},
                      {"c1sq_coll_maxwellian", theory::coll_c1_squared(0.0, dim)}};
  out["alpha"] = alphas;
  if (info) {
    nlohmann::ordered_json table = nlohmann::ordered_json::object();
    for (const auto& name : observable_names()) {
      const auto entry = observable_info(name);
      table[name] = {{"description", entry->description},
                     {"units", entry->units},
                     {"equation_label", equation_labels(entry->equations)},
                     {"equation", equation_numbers(entry->equations)}};
    }
    out["info"] = table;
  }
  if (references) {
    nlohmann::ordered_json refs = nlohmann::ordered_json::object();
    for (const auto& name : observable_names()) {
      std::optional<Reference> first;
      nlohmann::ordered_json values = nlohmann::ordered_json::array();
      for (const auto& r : where) {
        const auto ref = observable_reference(name, r);
        values.push_back(ref ? number_or_null(ref->value) : nullptr);
        if (ref && !first) first = ref;
      }
      if (!first) continue;
      refs[name] = {{"value", values},
                    {"kind", first->kind},
                    {"temperature", first->temperature},
                    {"equation_label", equation_labels(first->equations)},
                    {"equation", equation_numbers(first->equations)},
                    {"basis", first->basis}};
    }
    out["references"] = refs;
  }
  if (!measured.empty()) {
    nlohmann::ordered_json predictions = nlohmann::ordered_json::object();
    for (const auto& name : observable_names())
      if (const auto pred = moment_prediction(name, where.front(), measured, measured_stderr))
        predictions[name] = {{"value", number_or_null(pred->value)},
                             {"stderr", number_or_null(pred->stderr_of_mean)},
                             {"equation_label", equation_labels(pred->equations)},
                             {"equation", equation_numbers(pred->equations)}};
    out["from_moments"] = predictions;
  }
  if (distributions) {
    nlohmann::ordered_json dists = nlohmann::ordered_json::object();
    for (const auto& h : theory_histograms()) {
      // Points: the midpoints of `points` equal cells (the 2D density of cos psi12 diverges at +-1);
      // bins: the bin averages the result file's theory_density holds.
      const int cells = bins > 0 ? bins : points;
      std::vector<double> x(static_cast<std::size_t>(cells)), edges(static_cast<std::size_t>(cells) + 1);
      for (int k = 0; k <= cells; ++k) edges[static_cast<std::size_t>(k)] = h.lo + (h.hi - h.lo) * k / cells;
      for (int k = 0; k < cells; ++k) x[static_cast<std::size_t>(k)] = h.lo + (h.hi - h.lo) * (k + 0.5) / cells;
      auto values = [&](double a2) {
        return bins > 0 ? histogram_theory_density(h.name, edges, a2, dim)->density
                        : *histogram_theory_curve(h.name, x, a2, dim);
      };
      const auto described = histogram_theory_density(h.name, {h.lo}, 0.0, dim);  // no bins: the basis only
      nlohmann::ordered_json entry = {{"x", x}};
      if (bins > 0) entry["edges"] = edges;
      entry["basis"] = described->basis;
      entry["equation_label"] = equation_labels(described->equations);
      entry["equation"] = equation_numbers(described->equations);
      entry["maxwellian"] = values(0.0);
      if (h.depends_on_a2) {
        nlohmann::ordered_json per_alpha = nlohmann::ordered_json::array();
        for (double alpha : alphas) per_alpha.push_back(values(theory::a2_sonine(alpha, dim)));
        entry["sonine"] = per_alpha;
      }
      dists[h.name] = entry;
    }
    out["distributions"] = dists;
  }
  std::cout << json_text(out);
  return 0;
}

}  // namespace kickgas
