#include "kickgas/target.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "kickgas/config.hpp"
#include "kickgas/results.hpp"

namespace kickgas {

std::vector<TargetStderr> parse_target_stderr(const std::string& text) {
  std::vector<TargetStderr> out;
  std::stringstream ss(text);
  std::string item;
  const auto refuse = [&](const std::string& why) {
    throw UsageError("--target-stderr " + text + ": " + why + "; expected NAME=REL[,NAME=REL...] with REL > 0, "
                     "e.g. T_over_TE=0.001,Z=0.002");
  };
  while (std::getline(ss, item, ',')) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0) refuse("'" + item + "' is not NAME=REL");
    TargetStderr t;
    t.name = item.substr(0, eq);
    const std::string value = item.substr(eq + 1);
    std::size_t used = 0;
    try {
      t.relative = std::stod(value, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != value.size() || !std::isfinite(t.relative)) refuse("'" + value + "' is not a number");
    if (t.relative <= 0.0) refuse("REL " + value + " of " + t.name + " is not > 0");
    for (const auto& o : out)
      if (o.name == t.name) refuse(t.name + " is given twice");
    out.push_back(t);
  }
  if (out.empty()) refuse("empty list");
  return out;
}

PointTarget assess_target(const PointResult& point, const std::vector<TargetStderr>& targets) {
  const auto estimates = point_estimates(point);
  const double n = static_cast<double>(point.replicas.size());
  PointTarget out;
  out.reached = out.resolved = true;
  for (const auto& t : targets) {
    TargetCheck c;
    c.name = t.name;
    c.target = t.relative;
    if (auto it = estimates.find(t.name); it != estimates.end() && it->second.samples >= 2 &&
                                          std::isfinite(it->second.stderr_of_mean) &&
                                          std::isfinite(it->second.mean)) {
      c.present = true;
      c.mean = it->second.mean;
      c.stderr_of_mean = it->second.stderr_of_mean;
      c.resolved = std::fabs(c.mean) > kResolvedMeanStderrs * c.stderr_of_mean;
      c.relative = c.stderr_of_mean / std::fabs(c.mean);
      c.reached = c.resolved && c.relative <= c.target;
      if (c.resolved) {
        // SE^2 is inversely proportional to the number of independent batches, that is, of replicas.
        const double need = kTargetReplicaMargin * n * (c.relative / c.target) * (c.relative / c.target);
        c.replicas_needed = static_cast<int>(std::min<double>(std::ceil(need), kTargetMaxReplicas));
      }
    } else {
      c.mean = c.stderr_of_mean = c.relative = std::nan("");
    }
    out.reached = out.reached && c.reached;
    out.resolved = out.resolved && c.resolved;
    out.replicas_needed = std::max(out.replicas_needed, c.replicas_needed);
    out.checks.push_back(c);
  }
  return out;
}

int next_round_replicas(int current, const PointTarget& target) {
  if (target.reached || !target.resolved || current >= kTargetMaxReplicas) return current;
  const int capped = static_cast<int>(std::min<long>(static_cast<long>(current) * kTargetMaxGrowth, kTargetMaxReplicas));
  return std::clamp(target.replicas_needed, current + 1, std::max(capped, current + 1));
}

}  // namespace kickgas
