#pragma once
// Target precision (`kickgas run --target-stderr`, `kickgas plan`): how far a point's named
// observables are from their target relative standard errors, and how many replicas the point
// needs next. Pure functions of the merged statistics, so every rank (and `kickgas plan`, from a
// pilot's result file) takes the same decisions whatever the number of ranks.
#include <string>
#include <vector>

namespace kickgas {

struct PointResult;  // results.hpp

// One NAME=REL item of --target-stderr: the standard error of the point's mean of series NAME
// is to be at most REL |mean|.
struct TargetStderr {
  std::string name;
  double relative = 0.0;
};

// Parses "NAME=REL[,NAME=REL...]"; throws UsageError naming --target-stderr for a malformed item,
// REL <= 0 or not finite, a repeated name, or a series that measures the machine.
std::vector<TargetStderr> parse_target_stderr(const std::string& text);

// A relative standard error needs a mean resolved from zero: |mean| > kResolvedMeanStderrs SE.
constexpr double kResolvedMeanStderrs = 2.0;
// Replicas asked for beyond the estimate (n SE^2 / target^2), so that the noise of the SE estimate
// rarely needs another round.
constexpr double kTargetReplicaMargin = 1.1;
// At most this many times the current replicas in one round: a round's estimate from few batches
// can be far off.
constexpr int kTargetMaxGrowth = 4;
// The largest number of replicas a point may have (the --replicas limit).
constexpr int kTargetMaxReplicas = 100000;

// One named observable at one point.
struct TargetCheck {
  std::string name;
  double target = 0.0;                 // REL
  double mean = 0.0, stderr_of_mean = 0.0;
  double relative = 0.0;               // stderr / |mean|
  bool present = false;                // the point has the series, with >= 2 values
  bool resolved = false;               // present and |mean| > kResolvedMeanStderrs stderr
  bool reached = false;                // resolved and relative <= target
  // The replicas the point needs for this target: ceil(margin n (relative / target)^2) with n
  // the point's replicas (0 when not resolved).
  int replicas_needed = 0;
};

struct PointTarget {
  std::vector<TargetCheck> checks;  // in --target-stderr order
  bool reached = false;             // every check reached
  bool resolved = false;            // every check resolved
  int replicas_needed = 0;          // the largest of the checks'
};

// The checks of point's merged statistics (point_estimates), which has `replicas` replicas.
PointTarget assess_target(const PointResult& point, const std::vector<TargetStderr>& targets);

// Replicas point should have after the next round: none more when reached or not resolved; else
// replicas_needed, at least one more, at most kTargetMaxGrowth times the current number and
// kTargetMaxReplicas.
int next_round_replicas(int current, const PointTarget& target);

}  // namespace kickgas
