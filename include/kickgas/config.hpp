#pragma once
// The `kickgas run` configuration: command line and INI file (same keys; the command line wins).
// Everything is validated here, once, with messages that name the option, the value and the
// allowed range.
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "kickgas/options.hpp"
#include "kickgas/params.hpp"
#include "kickgas/run.hpp"
#include "kickgas/target.hpp"

namespace kickgas {

enum class DrivePolicy { Auto, Always, Never };

struct RunConfig {
  std::vector<double> alphas{0.9};
  std::vector<double> phis{0.2};
  ModelParams model;      // N, dim, K, kick scheme, lattice (alpha, phi set per point)
  RunControl control;
  DrivePolicy drive = DrivePolicy::Auto;
  int replicas = 1;
  int first_replica = 0;
  std::uint64_t seed = 1;
  std::string summary_json;
  std::string output;
  double checkpoint_interval = 0.0;
  bool resume = false;
  bool quiet = false;
  double progress_interval = 10.0;
  bool overwrite = false;  // --overwrite: an existing --output may be replaced
  // Target mode (--target-stderr): more replicas per point, in rounds, until each named
  // observable's relative standard error is at most its target (docs/architecture.md).
  std::vector<TargetStderr> target_stderr;
  double max_walltime = 0.0;  // seconds; 0: no limit
  // Every option as given (after defaults), for the result file's parameters group.
  std::map<std::string, std::string> as_text;

  int points() const { return static_cast<int>(alphas.size() * phis.size()); }
  // Point p is (alphas[p / phis.size()], phis[p % phis.size()]).
  ModelParams point_model(int p) const;
};

// Returns false when --help was asked for (the help has been printed to stdout).
bool parse_run_options(int argc, const char* const* argv, RunConfig& out);

}  // namespace kickgas
