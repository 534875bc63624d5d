#pragma once
// Verdicts: statements about one statistic of a point that only the merged data can support
// (all batches of all replicas), e.g. "this collisional average diverges" or "these batches are
// correlated". They are derived from the merged Report, never stored apart from it, so a result
// file read back gives the same verdicts as the run that wrote it.
//
// A verdict can say that a statistic's error bar is not meaningful; the summary then shows the
// value with its status and no "+-" (docs/observables.md, "Verdicts").
#include <map>
#include <string>

namespace kickgas {

struct PointResult;  // results.hpp

struct Verdict {
  std::string status;              // one word or two: "converged", "divergent", "correlated", ...
  std::string reason;              // one sentence with the figures that decided it
  bool stderr_meaningful = true;   // false: the error bar must not be read as one
};

using Verdicts = std::map<std::string, Verdict>;  // by series name

// Adds v for `name`; a statistic judged by several diagnostics keeps every status and reason
// ("a; b") and a meaningful error bar only if all agree.
void add_verdict(Verdicts& out, const std::string& name, const Verdict& v);

// A number for a verdict's reason, printf-formatted with `format` (one double conversion, e.g.
// "%.3f", "%.2g").
std::string format_number(const char* format, double v);
std::string format_fixed(double v, int digits);  // "%.*f"

// Whether one of v's statuses ("a; b" when several diagnostics judged it) is `status`.
bool has_status(const Verdict& v, const std::string& status);

// Every diagnostic below, applied to one point (its model, units, replica rows and merged report).
Verdicts diagnose(const PointResult& point);

// The diagnostics, one per topic (each in its own source file). Each reads the point's merged
// report (and, where it needs them, the replica rows) and adds its verdicts; a diagnostic whose
// inputs are absent adds nothing. Rows read back from a result file carry series and arrays but
// no histograms; the merged report has the point's histograms.
void diagnose_heavy_tails(const PointResult& point, Verdicts& out);
void diagnose_contact(const PointResult& point, Verdicts& out);
void diagnose_batches(const PointResult& point, Verdicts& out);

}  // namespace kickgas
