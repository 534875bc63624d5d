// The ensemble reduction (merge_replicas with a combine): ranks that each hold some of a point's
// rows' reports reach the same statistics, verdicts and contact fits, to the bit, as one process
// holding every row. The ranks are threads here, exchanging their partial sums through a barrier.
#include <gtest/gtest.h>

#include <algorithm>
#include <barrier>
#include <chrono>
#include <cstdio>
#include <bit>
#include <cmath>
#include <random>
#include <thread>
#include <vector>

#include "kickgas/observables/structure.hpp"
#include "kickgas/results.hpp"
#include "kickgas/verdicts.hpp"

namespace kickgas {
namespace {

// Replica r: a correlated series x (AR(1), rho = 0.5), a constant one, and a log-grid contact
// profile g ~ delta^-0.3 with noise, its sample counts and pair histograms.
ReplicaRow synthetic_row(int r, int batches) {
  std::mt19937_64 gen(1000 + static_cast<std::uint64_t>(r));
  std::normal_distribution<double> normal;
  ReplicaRow row;
  row.replica = r;
  Report& rep = row.outcome.report;
  double v = 0.0;
  for (int b = 0; b < batches; ++b) {
    v = 0.5 * v + normal(gen);
    rep.series["x"].push_back(1.0 + 1e-3 * v);
    rep.series["constant"].push_back(0.25);
    rep.series["static_samples"].push_back(100.0 + b);
    for (int k = 0; k < obs::kContactLogRow; ++k) {
      const double centre = std::pow(10.0, -7.0 + (std::max(k, 1) - 0.5) / 5.0);
      rep.arrays["g_contact_log"].push_back(3.0 * std::pow(centre, -0.3) * (1.0 + 0.05 * normal(gen)));
      rep.arrays["g_contact_log_minus"].push_back(2.0 * std::pow(centre, -0.1) * (1.0 + 0.05 * normal(gen)));
    }
  }
  rep.series["Y"] = rep.series["x"];
  rep.series["Y_minus"] = rep.series["x"];
  rep.histograms["contact_pairs_log"] = obs::contact_log_histogram();
  rep.histograms["contact_pairs_log_minus"] = obs::contact_log_histogram();
  for (int k = 0; k < obs::kContactLogBins; ++k) {
    rep.histograms["contact_pairs_log"].counts[static_cast<std::size_t>(k)] = 10 + 5 * static_cast<std::uint64_t>(k);
    rep.histograms["contact_pairs_log_minus"].counts[static_cast<std::size_t>(k)] = 4 + 2 * static_cast<std::uint64_t>(k);
  }
  rep.notes["x"] = "note of replica " + std::to_string(r);
  return row;
}

PointResult synthetic_point(int replicas, int batches) {
  PointResult p;
  for (int r = 0; r < replicas; ++r) p.replicas.push_back(synthetic_row(r, batches));
  return p;
}

// What the combines of one reduction carried: the largest message, bytes per combine, merge time.
struct Traffic {
  std::size_t largest = 0;
  std::vector<std::size_t> sizes;  // of thread 0's partial sums, one per combine
  double merge_seconds = 0.0;      // thread 0's merges
};

// Runs merge_replicas on `ranks` threads; thread t holds the reports of rows r with r % ranks == t.
std::vector<PointResult> reduce_on_threads(const PointResult& whole, int ranks, Traffic* traffic = nullptr) {
  std::vector<PointResult> parts(static_cast<std::size_t>(ranks), whole);
  for (int t = 0; t < ranks; ++t)
    for (std::size_t r = 0; r < whole.replicas.size(); ++r)
      if (static_cast<int>(r) % ranks != t) parts[static_cast<std::size_t>(t)].replicas[r].outcome.report = Report{};
  std::vector<std::vector<char>> slots(static_cast<std::size_t>(ranks));
  std::barrier sync(ranks);
  std::vector<std::thread> threads;
  for (int t = 0; t < ranks; ++t)
    threads.emplace_back([&, t] {
      const Combine combine = [&](const std::vector<char>& mine, const MergeBytes& merge) {
        slots[static_cast<std::size_t>(t)] = mine;
        sync.arrive_and_wait();
        // Each thread merges in its own order (starting from its own), as a tree might.
        std::vector<char> all = slots[static_cast<std::size_t>(t)];
        const auto t0 = std::chrono::steady_clock::now();
        for (int k = 1; k < ranks; ++k) all = merge(all, slots[static_cast<std::size_t>((t + k) % ranks)]);
        if (traffic && t == 0) {
          traffic->merge_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          traffic->sizes.push_back(mine.size());
          traffic->largest = std::max(traffic->largest, mine.size());
        }
        sync.arrive_and_wait();
        return all;
      };
      merge_replicas(parts[static_cast<std::size_t>(t)], combine);
    });
  for (auto& th : threads) th.join();
  return parts;
}

std::uint64_t bits(double x) { return std::bit_cast<std::uint64_t>(x); }

void expect_same(const PointResult& a, const PointResult& b) {
  ASSERT_EQ(a.statistics.size(), b.statistics.size());
  for (const auto& [name, s] : a.statistics) {
    const SeriesStatistics& t = b.statistics.at(name);
    EXPECT_EQ(bits(s.estimate.mean), bits(t.estimate.mean)) << name;
    EXPECT_EQ(bits(s.estimate.stderr_of_mean), bits(t.estimate.stderr_of_mean)) << name;
    EXPECT_EQ(s.estimate.samples, t.estimate.samples) << name;
    EXPECT_EQ(bits(s.correlation.r1), bits(t.correlation.r1)) << name;
    EXPECT_EQ(bits(s.scatter_ratio), bits(t.scatter_ratio)) << name;
    EXPECT_EQ(s.sequences, t.sequences) << name;
    EXPECT_EQ(s.longest, t.longest) << name;
  }
  EXPECT_EQ(a.array_widths, b.array_widths);
  EXPECT_EQ(a.merged.histograms, b.merged.histograms);
  EXPECT_EQ(a.merged.notes, b.merged.notes);
  const Verdicts va = diagnose(a), vb = diagnose(b);
  ASSERT_EQ(va.size(), vb.size());
  for (const auto& [name, v] : va) {
    EXPECT_EQ(v.status, vb.at(name).status) << name;
    EXPECT_EQ(v.reason, vb.at(name).reason) << name;
  }
}

TEST(Reduction, RanksGiveTheBitsOfOneProcess) {
  const PointResult whole = synthetic_point(11, 8);
  PointResult serial = whole;
  merge_replicas(serial);
  ASSERT_TRUE(serial.statistics.count("x"));
  EXPECT_EQ(serial.merged.notes.at("x"), "note of replica 10");  // the last replica's, as in a plain merge
  EXPECT_EQ(serial.merged.histograms.at("contact_pairs_log").counts[0], 11u * 10u);
  for (int ranks : {1, 2, 3, 5}) {
    SCOPED_TRACE("ranks " + std::to_string(ranks));
    for (const PointResult& part : reduce_on_threads(whole, ranks)) {
      expect_same(serial, part);
      EXPECT_TRUE(part.merged.series.empty());  // no rank holds every row's series
      // The contact fits the reduction prepared are those of the serial merged report.
      ASSERT_TRUE(part.contact_fits.count({"", 1e-2}));
      const obs::ContactExponent e = part.contact_fits.at({"", 1e-2});
      const obs::ContactExponent f = obs::fit_contact_exponent(serial.merged, "", 1e-2);
      ASSERT_TRUE(e.resolved);
      EXPECT_EQ(bits(e.exponent), bits(f.exponent));
      EXPECT_EQ(bits(e.stderr_of_exponent), bits(f.stderr_of_exponent));
      EXPECT_EQ(e.bins, f.bins);
    }
  }
}

// The messages of the reduction do not grow with the replicas: 300 series (as many as a run with
// every observable has) over 4 and over 40 replicas of 4 batches give combines of about one size.
TEST(Reduction, MessagesDoNotGrowWithReplicas) {
  std::vector<Traffic> traffic(2);
  for (int k = 0; k < 2; ++k) {
    PointResult p = synthetic_point(k == 0 ? 4 : 40, 4);
    for (auto& row : p.replicas)
      for (int n = 0; n < 300; ++n) {
        std::string name = "s";  // (not "s" + to_string: a false -Wrestrict in GCC 12)
        name += std::to_string(n);
        row.outcome.report.series[name] = row.outcome.report.series["x"];
      }
    (void)reduce_on_threads(p, 2, &traffic[static_cast<std::size_t>(k)]);
    const Traffic& t = traffic[static_cast<std::size_t>(k)];
    std::printf("  %zu replicas: %zu combines of", p.replicas.size(), t.sizes.size());
    for (std::size_t size : t.sizes) std::printf(" %zu", size);
    std::printf(" bytes; merges %.2f ms\n", 1e3 * t.merge_seconds);
  }
  // An exact sum of more, or more varied, terms may need more digits, but at most its 68: ten
  // times the replicas make each combine at most a quarter larger (plus a digit).
  ASSERT_EQ(traffic[0].sizes.size(), traffic[1].sizes.size());
  for (std::size_t c = 0; c < traffic[0].sizes.size(); ++c)
    EXPECT_LE(static_cast<double>(traffic[1].sizes[c]), 1.25 * static_cast<double>(traffic[0].sizes[c]) + 4.0)
        << "combine " << c;
  EXPECT_LT(traffic[0].largest, 300u * 200u);  // under 200 bytes per series
}

// The estimates are the exact sums rounded once: the mean of values that plain left-to-right
// summation gets wrong, and a zero spread for a constant series.
TEST(Reduction, EstimatesFromExactSums) {
  const Estimate e = estimate({1e16, 1.0, -1e16, 1.0});
  EXPECT_EQ(e.mean, 0.5);
  PointResult p = synthetic_point(3, 4);
  merge_replicas(p);
  EXPECT_EQ(p.statistics.at("constant").estimate.mean, 0.25);
  EXPECT_EQ(p.statistics.at("constant").estimate.stderr_of_mean, 0.0);
  EXPECT_FALSE(p.statistics.at("constant").correlation.testable);
}

}  // namespace
}  // namespace kickgas
