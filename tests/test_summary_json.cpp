// The summary JSON read back with a real JSON parser (nlohmann-json): awkward strings come back
// unchanged, every number is the same double (non-finite ones as null), integers stay integers,
// and the members keep the documented order (docs/output-format.md, "The summary JSON").
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "kickgas/results.hpp"
#include "kickgas/target.hpp"

using namespace kickgas;
using nlohmann::json;

namespace {

// Quotes, backslashes, a newline, a tab, a control character and UTF-8 (2- and 3-byte sequences).
const std::string kAwkward = "say \"stop\"\\n at C:\\tmp\\x\nsecond line\tafter a tab \x01 \xCE\xB1 \xE2\x89\xA4 0.5, na\xC3\xAFve";

bool same_double(const json& value, double expected) {
  if (!std::isfinite(expected)) return value.is_null();
  if (!value.is_number_float() && !value.is_number_integer()) return false;
  const double got = value.get<double>();
  return std::memcmp(&got, &expected, sizeof got) == 0;
}

PointResult awkward_point() {
  PointResult pt;
  pt.model.alpha = 0.1 + 0.2;  // not the double nearest 0.3: needs all 17 digits
  pt.model.phi = 1.0 / 3.0;
  pt.model.N = 500;
  pt.model.kicks_per_collision = 10.0;
  for (int r = 0; r < 3; ++r) {
    ReplicaRow row;
    row.replica = r;
    row.outcome.collisions = 1234567890123ULL + r;
    row.outcome.report.series["T_over_TE"] = {1.0 + r * 1e-13, 0.999999999999, std::exp(-1.0 / (r + 3))};
    row.outcome.report.series["single"] = {r == 0 ? 2.5e-300 : 7.0};
    if (r == 0) row.outcome.report.series["one_value"] = {4.0};
    row.outcome.report.series["has_nan"] = {std::numeric_limits<double>::quiet_NaN(), 1.0};
    pt.replicas.push_back(row);
  }
  pt.replicas[1].outcome.failed = true;
  pt.replicas[1].outcome.error = kAwkward;
  merge_replicas(pt);
  pt.merged.notes["T_over_TE"] = kAwkward;
  pt.merged.notes["key \"with\" quotes\n"] = "\xCE\xB1 \xE2\x89\xA4 0.5";
  return pt;
}

}  // namespace

TEST(SummaryJson, AwkwardStringsAndNumbersRoundTrip) {
  const PointResult pt = awkward_point();
  RunReport run;
  run.target_mode = true;
  run.rounds = 2;
  run.stopped_by_walltime = true;
  run.note = kAwkward;
  PointRunReport cost;
  cost.core_seconds = 0.1 + 0.7;
  cost.collisions_with_equilibration = 18446744073709551615ULL;  // the largest uint64
  cost.target = assess_target(pt, {{"T_over_TE", 1e-3}, {"absent", 0.01}});
  run.points.push_back(cost);

  const std::string text = summary_json({pt}, run);
  for (unsigned char c : text) {
    EXPECT_LT(c, 0x80) << "non-ASCII byte in the summary JSON";
    EXPECT_TRUE(c >= 0x20 || c == '\n') << "raw control character " << int(c) << " in the summary JSON";
  }
  const json j = json::parse(text);  // throws (fails the test) on invalid JSON

  const json& r = j.at("run");
  EXPECT_EQ(r.at("mode"), "target");
  EXPECT_EQ(r.at("rounds"), 2);
  EXPECT_EQ(r.at("machine_dependent"), true);
  EXPECT_EQ(r.at("note").get<std::string>(), kAwkward);

  ASSERT_EQ(j.at("points").size(), 1u);
  const json& p = j.at("points")[0];
  EXPECT_TRUE(same_double(p.at("alpha"), pt.model.alpha));
  EXPECT_TRUE(same_double(p.at("phi"), pt.model.phi));
  EXPECT_TRUE(same_double(p.at("K"), 10.0));
  EXPECT_TRUE(p.at("N").is_number_integer());
  EXPECT_EQ(p.at("N"), 500);
  EXPECT_EQ(p.at("replicas"), 3);
  EXPECT_EQ(p.at("collisions").get<std::uint64_t>(), pt.collisions());
  ASSERT_EQ(p.at("errors").size(), 1u);
  EXPECT_EQ(p.at("errors")[0].get<std::string>(), kAwkward);

  const auto estimates = point_estimates(pt);
  ASSERT_EQ(p.at("observables").size(), estimates.size());
  for (const auto& [name, est] : estimates) {
    const json& o = p.at("observables").at(name);
    EXPECT_TRUE(same_double(o.at("mean"), est.mean)) << name << ": " << o.at("mean");
    EXPECT_TRUE(same_double(o.at("stderr"), est.stderr_of_mean)) << name << ": " << o.at("stderr");
  }
  EXPECT_TRUE(p.at("observables").at("has_nan").at("mean").is_null());
  EXPECT_TRUE(p.at("observables").at("one_value").at("stderr").is_null());
  for (const auto& [k, v] : pt.merged.notes) EXPECT_EQ(p.at("notes").at(k).get<std::string>(), v) << k;

  EXPECT_TRUE(same_double(p.at("core_seconds"), cost.core_seconds));
  EXPECT_EQ(p.at("collisions_with_equilibration").get<std::uint64_t>(), cost.collisions_with_equilibration);
  EXPECT_EQ(p.at("target_reached"), false);
  const json& absent = p.at("target_stderr").at("absent");
  EXPECT_TRUE(absent.at("mean").is_null() && absent.at("stderr").is_null() && absent.at("relative_stderr").is_null());
  const TargetCheck& t = cost.target->checks[0];
  EXPECT_TRUE(same_double(p.at("target_stderr").at("T_over_TE").at("relative_stderr"), t.relative));

  // The documented member order.
  const std::vector<std::string> order = {"alpha", "phi", "N", "dim", "K", "replicas", "collisions", "errors",
                                          "observables", "notes", "core_seconds", "collisions_with_equilibration",
                                          "target_reached", "target_stderr"};
  std::size_t last = 0;
  for (const auto& key : order) {
    const std::size_t at = text.find("\"" + key + "\":", text.find("\"points\""));
    ASSERT_NE(at, std::string::npos) << key;
    EXPECT_GT(at, last) << key << " out of order";
    last = at;
  }
  EXPECT_LT(text.find("\"run\":"), text.find("\"points\":"));
}

// Without a run report (`kickgas summary --json`, `kickgas pair`) there is no "run" object and no
// per-point run members; one point per line.
TEST(SummaryJson, WithoutRunReport) {
  const PointResult pt = awkward_point();
  const std::string text = summary_json({pt, pt});
  const json j = json::parse(text);
  EXPECT_FALSE(j.contains("run"));
  EXPECT_FALSE(j.at("points")[0].contains("core_seconds"));
  EXPECT_EQ(text.substr(0, 12), "{\"points\":[\n");
  EXPECT_EQ(text.substr(text.size() - 4), "\n]}\n");
  const std::size_t first = text.find('\n') + 1, second = text.find('\n', first) + 1;
  EXPECT_EQ(json::parse(text.substr(first, second - first - 2)), j.at("points")[0]);  // minus ",\n"
}
