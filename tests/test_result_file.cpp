// Unit tests of the HDF5 result file: write -> read round trip, the layout the Python readers
// rely on, atomic writes, `kickgas summary`, `kickgas merge` (equals one run; duplicates and
// incompatible configurations refused) and, under `mpiexec -n 2`, the collective write
// (tests named Parallel*).
//
// The binary has its own main (MPI_Init / MPI_Finalize around the tests).
#include <gtest/gtest.h>
#include <mpi.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "kickgas/commands.hpp"
#include "kickgas/config.hpp"
#include "kickgas/h5io.hpp"
#include "kickgas/result_file.hpp"
#include "kickgas/results.hpp"
#include "kickgas/run.hpp"

using namespace kickgas;
namespace fs = std::filesystem;

namespace {

int world_rank() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}
int world_size() {
  int s = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &s);
  return s;
}

// A fresh directory per test; shared by the ranks (named after rank 0's pid) when `shared`.
class Scratch {
 public:
  explicit Scratch(bool shared = false) : shared_(shared) {
    long long id = ::getpid();
    if (shared) MPI_Bcast(&id, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("kickgas_test_" + std::string(info->name()) + "_" + std::to_string(id) +
            (shared ? std::string() : "_" + std::to_string(world_rank())));
    if (!shared || world_rank() == 0) {
      fs::remove_all(dir_);
      fs::create_directories(dir_);
    }
    if (shared) MPI_Barrier(MPI_COMM_WORLD);
  }
  ~Scratch() {
    if (shared_) MPI_Barrier(MPI_COMM_WORLD);
    std::error_code ec;
    if (!shared_ || world_rank() == 0) fs::remove_all(dir_, ec);
  }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }
  std::vector<std::string> entries() const {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(dir_)) out.push_back(e.path().filename().string());
    return out;
  }

 private:
  bool shared_;
  fs::path dir_;
};

// The test configuration: tiny and fast; `extra` overrides or adds options.
RunConfig make_config(const std::map<std::string, std::string>& extra) {
  std::map<std::string, std::string> opts{{"N", "16"},         {"alpha", "0.7,0.95"}, {"phi", "0.3"},
                                          {"equilibration", "5"}, {"production", "24"}, {"batches", "4"},
                                          {"seed", "7"}};
  for (const auto& [k, v] : extra) opts[k] = v;
  std::vector<std::string> args{"run", "--quiet"};
  for (const auto& [k, v] : opts) {
    args.push_back("--" + k);
    args.push_back(v);
  }
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  RunConfig cfg;
  EXPECT_TRUE(parse_run_options(static_cast<int>(argv.size()), argv.data(), cfg));
  return cfg;
}

// What the driver does: every (point, replica) task, rank = task % ranks, merged per point.
std::vector<PointResult> run_points(const RunConfig& cfg, int ranks = 1) {
  std::vector<PointResult> points(cfg.points());
  int task = 0;
  for (int p = 0; p < cfg.points(); ++p) {
    PointResult& pt = points[p];
    pt.index = p;
    pt.model = cfg.point_model(p);
    pt.units = derive_units(pt.model);
    for (int r = 0; r < cfg.replicas; ++r, ++task) {
      ReplicaRow row;
      row.replica = cfg.first_replica + r;
      row.rank = task % ranks;
      row.outcome = run_replica(pt.model, cfg.control,
                                StreamKey{cfg.seed, static_cast<std::uint32_t>(p), static_cast<std::uint32_t>(row.replica)});
      pt.replicas.push_back(std::move(row));
    }
    merge_replicas(pt);
  }
  return points;
}

// Replicas [first, first + count) of every point, as a run with those options would have them.
std::vector<PointResult> slice(const std::vector<PointResult>& all, int first, int count) {
  std::vector<PointResult> out = all;
  for (auto& pt : out) {
    std::vector<ReplicaRow> rows;
    for (const auto& r : pt.replicas)
      if (r.replica >= first && r.replica < first + count) rows.push_back(r);
    pt.replicas = rows;
    merge_replicas(pt);
  }
  return out;
}

// Hand-made per-replica reports with the awkward cases: a replica that stopped early (shorter
// series, a series it never produced), an error message, histograms, notes.
void add_awkward_cases(std::vector<PointResult>& points) {
  PointResult& pt = points.front();
  ReplicaOutcome& last = pt.replicas.back().outcome;
  last.failed = true;
  last.error = "inelastic collapse at t = 1.5 (α = 0.7, ξ₀²)";
  for (auto& [name, values] : last.report.series) values.resize(values.size() / 2);
  last.report.series.erase("a2");
  Histogram h(0.0, 2.0, 5);
  for (double x : {-1.0, 0.1, 0.5, 0.5, 1.9, 2.0, 3.0}) h.add(x);
  pt.replicas.front().outcome.report.histograms["speed"] = h;
  pt.replicas[1].outcome.report.histograms["speed"] = h;
  pt.replicas.front().outcome.report.notes["a2"] = "heavy tail: the fourth moment may not converge";
  pt.replicas.front().outcome.report.notes["speed"] = "a note that is no series name";
  pt.replicas.front().outcome.report.arrays["g_r"] = {1.0, 2.0, 3.0, 1.5, 2.5, 3.5};  // 2 batches x 3 bins
  pt.replicas[1].outcome.report.arrays["g_r"] = {0.5, 0.25, 0.125};
  pt.replicas.front().outcome.report.arrays["empty"] = {};
  pt.replicas.front().outcome.report.notes["g_r"] = "g(r): one row of 3 bins per batch";
  merge_replicas(pt);
}

void expect_same_series(const std::map<std::string, std::vector<double>>& a,
                        const std::map<std::string, std::vector<double>>& b, const std::string& where) {
  ASSERT_EQ(a.size(), b.size()) << where;
  for (const auto& [name, va] : a) {
    auto it = b.find(name);
    ASSERT_NE(it, b.end()) << where << " " << name;
    ASSERT_EQ(va.size(), it->second.size()) << where << " " << name;
    for (std::size_t k = 0; k < va.size(); ++k)  // bit-identical (and NaN where NaN)
      EXPECT_EQ(std::memcmp(&va[k], &it->second[k], sizeof(double)), 0) << where << " " << name << "[" << k << "]";
  }
}

void expect_same_points(const std::vector<PointResult>& a, const std::vector<PointResult>& b,
                        bool compare_performance = true) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t p = 0; p < a.size(); ++p) {
    const std::string where = "point " + std::to_string(p);
    EXPECT_EQ(a[p].model.alpha, b[p].model.alpha);
    EXPECT_EQ(a[p].model.phi, b[p].model.phi);
    EXPECT_EQ(a[p].model.N, b[p].model.N);
    EXPECT_EQ(a[p].model.kick_scheme, b[p].model.kick_scheme);
    EXPECT_EQ(a[p].model.lattice, b[p].model.lattice);
    EXPECT_EQ(a[p].model.subtract_mean_kick, b[p].model.subtract_mean_kick);
    EXPECT_EQ(a[p].units.omega_E, b[p].units.omega_E);
    EXPECT_EQ(a[p].units.kick_interval, b[p].units.kick_interval);
    EXPECT_EQ(a[p].units.injected_power, b[p].units.injected_power);
    ASSERT_EQ(a[p].replicas.size(), b[p].replicas.size()) << where;
    for (std::size_t k = 0; k < a[p].replicas.size(); ++k) {
      const auto& ra = a[p].replicas[k];
      const auto& rb = b[p].replicas[k];
      EXPECT_EQ(ra.replica, rb.replica);
      EXPECT_EQ(ra.outcome.collisions, rb.outcome.collisions);
      EXPECT_EQ(ra.outcome.kicks, rb.outcome.kicks);
      EXPECT_EQ(ra.outcome.simulated_time, rb.outcome.simulated_time);
      EXPECT_EQ(ra.outcome.windows, rb.outcome.windows);
      EXPECT_EQ(ra.outcome.cell_crossings, rb.outcome.cell_crossings);
      EXPECT_EQ(ra.outcome.failed, rb.outcome.failed);
      EXPECT_EQ(ra.outcome.error, rb.outcome.error);
      if (compare_performance) {
        EXPECT_EQ(ra.outcome.wall_seconds, rb.outcome.wall_seconds);
        EXPECT_EQ(ra.outcome.production_wall_seconds, rb.outcome.production_wall_seconds);
      }
      expect_same_series(ra.outcome.report.series, rb.outcome.report.series, where);
      expect_same_series(ra.outcome.report.arrays, rb.outcome.report.arrays, where + " arrays");
    }
    expect_same_series(a[p].merged.series, b[p].merged.series, where);
    expect_same_series(a[p].merged.arrays, b[p].merged.arrays, where + " arrays");
    EXPECT_EQ(a[p].merged.histograms, b[p].merged.histograms) << where;
    EXPECT_EQ(a[p].merged.notes, b[p].merged.notes) << where;
  }
}

std::vector<const char*> argv_of(const std::vector<std::string>& args) {
  std::vector<const char*> v;
  for (const auto& a : args) v.push_back(a.c_str());
  return v;
}

int merge(const std::vector<std::string>& args, std::string* err = nullptr) {
  std::vector<std::string> all{"merge"};
  all.insert(all.end(), args.begin(), args.end());
  const auto argv = argv_of(all);
  ::testing::internal::CaptureStderr();
  const int status = merge_command(static_cast<int>(argv.size()), argv.data());
  const std::string e = ::testing::internal::GetCapturedStderr();
  if (err) *err = e;
  return status;
}

// The series/observables datasets of a file, by path, for file-to-file comparisons.
std::map<std::string, std::vector<double>> numeric_datasets(const std::string& path) {
  std::map<std::string, std::vector<double>> out;
  const h5::File f = h5::File::open_read_only(path);
  const h5::Group points = f.open_group("points");
  for (const auto& pn : points.children()) {
    const h5::Group g = points.open_group(pn);
    for (const char* where : {"replicas/series", "observables"}) {
      const std::string w = where;
      const h5::Group s = w == "observables" ? g.open_group("observables")
                                             : g.open_group("replicas").open_group("series");
      for (const auto& name : s.children())
        out[pn + "/" + w + "/" + name] = s.open_dataset(name).read<double>();
    }
  }
  return out;
}

void expect_same_datasets(const std::map<std::string, std::vector<double>>& a,
                          const std::map<std::string, std::vector<double>>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [name, va] : a) {
    auto it = b.find(name);
    ASSERT_NE(it, b.end()) << name;
    ASSERT_EQ(va.size(), it->second.size()) << name;
    EXPECT_EQ(std::memcmp(va.data(), it->second.data(), va.size() * sizeof(double)), 0) << name;
  }
}

}  // namespace

TEST(ResultFile, RoundTripRestoresEveryReplicaAndTheSummaries) {
  const Scratch tmp;
  const RunConfig cfg = make_config({{"replicas", "3"}, {"trajectory-interval", "4"}, {"snapshot-times", "1"}});
  auto points = run_points(cfg);
  add_awkward_cases(points);
  const std::string path = tmp.file("run.h5");
  const ResultFileStats stats = write_result_file(MPI_COMM_SELF, path, cfg, points);
  EXPECT_EQ(stats.noncollective_transfers, 0u) << stats.noncollective_cause;
  EXPECT_GT(stats.transfers, 0u);
  EXPECT_EQ(stats.bytes, fs::file_size(path));
  EXPECT_GT(stats.seconds, 0.0);

  RunConfigParams params;
  std::vector<PointStreams> streams;
  const auto back = read_result_file(path, params, &streams);
  expect_same_points(points, back);
  EXPECT_EQ(summary_table(back), summary_table(points));
  EXPECT_EQ(summary_json(back), summary_json(points));
  for (std::size_t p = 0; p < back.size(); ++p) {
    EXPECT_EQ(back[p].index, static_cast<int>(p));
    EXPECT_EQ(streams[p].seed, 7u);
    EXPECT_EQ(streams[p].stream_point, std::vector<std::int64_t>(points[p].replicas.size(), static_cast<std::int64_t>(p)));
  }
  EXPECT_EQ(params.options, run_config_params(cfg).options);
  EXPECT_EQ(params.options.at("N"), "16");
  EXPECT_EQ(params.options.at("seed"), "7");
  EXPECT_EQ(params.seed, 7u);
  EXPECT_EQ(params.points, 2);
  EXPECT_EQ(params.replicas_per_point, 3);
  EXPECT_EQ(params.first_replica, 0);
  EXPECT_EQ(params.code_version, KICKGAS_VERSION);
  EXPECT_TRUE(params.merged_from.empty());
}

// The bridge engine's bound on missed contacts goes into the replica table and comes back.
TEST(ResultFile, BridgeMissedContactBoundRoundTrips) {
  const Scratch tmp;
  const RunConfig cfg = make_config({{"engine", "bridge"}, {"alpha", "0.7"}, {"kicks-per-collision", "300"}, {"N", "64"}});
  const auto points = run_points(cfg);
  const std::string path = tmp.file("bridge.h5");
  write_result_file(MPI_COMM_SELF, path, cfg, points);
  RunConfigParams params;
  const auto back = read_result_file(path, params, nullptr);
  ASSERT_EQ(back.size(), 1u);
  ASSERT_EQ(back[0].replicas.size(), points[0].replicas.size());
  for (std::size_t r = 0; r < back[0].replicas.size(); ++r) {
    const double bound = points[0].replicas[r].outcome.missed_contact_bound;
    EXPECT_GT(bound, 0.0);
    EXPECT_LT(bound, 1e-6);
    EXPECT_EQ(back[0].replicas[r].outcome.missed_contact_bound, bound);
  }
  EXPECT_EQ(params.options.at("engine"), "bridge");
}

TEST(ResultFile, LayoutIsTheAgreedOne) {
  const Scratch tmp;
  const RunConfig cfg = make_config({{"replicas", "3"}});
  auto points = run_points(cfg);
  add_awkward_cases(points);
  const std::string path = tmp.file("run.h5");
  write_result_file(MPI_COMM_SELF, path, cfg, points);

  const h5::File f = h5::File::open_read_only(path);
  const h5::Group h5md = f.open_group("h5md");
  EXPECT_EQ(h5md.read_attribute<std::vector<std::int32_t>>("version"), (std::vector<std::int32_t>{1, 1}));
  EXPECT_EQ(h5md.open_group("creator").read_attribute<std::string>("name"), "kickgas");
  EXPECT_EQ(h5md.open_group("creator").read_attribute<std::string>("version"), KICKGAS_VERSION);
  EXPECT_FALSE(h5md.open_group("author").read_attribute<std::string>("name").empty());
  const h5::Group par = f.open_group("parameters");
  EXPECT_EQ(par.read_attribute<std::string>("N"), "16");
  EXPECT_EQ(par.read_attribute<std::string>("kick-scheme"), "synchronous");
  EXPECT_EQ(par.read_attribute<std::uint64_t>("seed"), 7u);
  EXPECT_EQ(par.read_attribute<std::int64_t>("replicas_per_point"), 3);

  const h5::Group g = f.open_group("points").open_group("point_000");
  EXPECT_EQ(g.read_attribute<double>("alpha"), 0.7);
  EXPECT_EQ(g.read_attribute<std::int64_t>("N"), 16);
  EXPECT_EQ(g.read_attribute<std::int64_t>("driven"), 1);
  EXPECT_EQ(g.read_attribute<std::uint64_t>("collisions"), points[0].collisions());
  EXPECT_EQ(g.read_attribute<std::int64_t>("replicas"), 3);
  const h5::Group r = g.open_group("replicas");
  EXPECT_EQ(r.open_dataset("replica").read<std::int64_t>(), (std::vector<std::int64_t>{0, 1, 2}));
  EXPECT_EQ(r.open_dataset("failed").read<std::int64_t>(), (std::vector<std::int64_t>{0, 0, 1}));
  EXPECT_EQ(r.open_dataset("error").read_strings()[2], points[0].replicas[2].outcome.error);
  // Replica 2 stopped after 2 of 4 batches: its row of T is NaN-padded, and it has no a2.
  const h5::Dataset T = r.open_group("series").open_dataset("T");
  ASSERT_EQ(T.dims(), (std::vector<hsize_t>{3, 4}));
  const auto t = T.read<double>();
  EXPECT_EQ(t[0], points[0].replicas[0].outcome.report.series.at("T")[0]);
  EXPECT_FALSE(std::isnan(t[9]));
  EXPECT_TRUE(std::isnan(t[10]) && std::isnan(t[11]));
  EXPECT_EQ(r.open_group("batches").open_dataset("T").read<std::int64_t>(), (std::vector<std::int64_t>{4, 4, 2}));
  EXPECT_EQ(r.open_group("batches").open_dataset("a2").read<std::int64_t>(), (std::vector<std::int64_t>{4, 4, -1}));

  const h5::Dataset gr = r.open_group("arrays").open_dataset("g_r");
  ASSERT_EQ(gr.dims(), (std::vector<hsize_t>{3, 6}));
  EXPECT_TRUE(std::isnan(gr.read<double>()[9]));
  EXPECT_EQ(r.open_group("array_lengths").open_dataset("g_r").read<std::int64_t>(), (std::vector<std::int64_t>{6, 3, -1}));
  EXPECT_EQ(r.open_group("arrays").open_dataset("empty").dims(), (std::vector<hsize_t>{3, 0}));
  EXPECT_EQ(g.open_group("notes").read_attribute<std::string>("g_r"), "g(r): one row of 3 bins per batch");

  const auto est = point_estimates(points[0]);
  const h5::Dataset z = g.open_group("observables").open_dataset("Z");
  const auto zv = z.read<double>();
  ASSERT_EQ(zv.size(), 3u);
  EXPECT_EQ(zv[0], est.at("Z").mean);
  EXPECT_EQ(zv[1], est.at("Z").stderr_of_mean);
  EXPECT_EQ(zv[2], static_cast<double>(est.at("Z").samples));
  EXPECT_EQ(g.open_group("observables").open_dataset("a2").read_attribute<std::string>("note"),
            "heavy tail: the fourth moment may not converge");

  const h5::Group h = g.open_group("histograms").open_group("speed");
  EXPECT_EQ(h.open_dataset("counts").read<std::uint64_t>(), (std::vector<std::uint64_t>{2, 4, 0, 0, 2}));
  EXPECT_EQ(h.read_attribute<std::uint64_t>("underflow"), 2u);
  EXPECT_EQ(h.open_dataset("counts").read_attribute<std::uint64_t>("overflow"), 4u);
  const auto edges = h.open_dataset("edges").read<double>();
  ASSERT_EQ(edges.size(), 6u);
  EXPECT_EQ(edges.front(), 0.0);
  EXPECT_EQ(edges.back(), 2.0);
  EXPECT_DOUBLE_EQ(edges[2], 0.8);
}

TEST(ResultFile, FailureMidWriteLeavesNoFileAndKeepsAnOldOne) {
  const Scratch tmp;
  const RunConfig cfg = make_config({{"replicas", "2"}});
  auto points = run_points(cfg);
  const std::string path = tmp.file("run.h5");
  // A series name HDF5 cannot create ("/" needs a group "bad" that does not exist): the write
  // fails after the header and several datasets are in the temporary file.
  auto broken = points;
  broken.back().replicas.front().outcome.report.series["bad/name"] = {1.0};
  merge_replicas(broken.back());  // the writer takes the names from the reduction
  EXPECT_THROW(write_result_file(MPI_COMM_SELF, path, cfg, broken), std::exception);
  EXPECT_FALSE(fs::exists(path));
  EXPECT_TRUE(tmp.entries().empty());

  write_result_file(MPI_COMM_SELF, path, cfg, points);
  const auto before = fs::file_size(path);
  try {
    write_result_file(MPI_COMM_SELF, path, cfg, broken);
    ADD_FAILURE() << "the broken write did not throw";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("bad/name"), std::string::npos) << e.what();
  }
  EXPECT_EQ(tmp.entries(), std::vector<std::string>{"run.h5"});
  EXPECT_EQ(fs::file_size(path), before);
  RunConfigParams params;
  expect_same_points(points, read_result_file(path, params));
}

TEST(ResultFile, ReadRefusesWhatIsNoResultFile) {
  const Scratch tmp;
  RunConfigParams params;
  EXPECT_THROW(read_result_file(tmp.file("missing.h5"), params), std::runtime_error);
  {
    std::ofstream(tmp.file("text.h5")) << "not hdf5\n";
  }
  EXPECT_THROW(read_result_file(tmp.file("text.h5"), params), std::runtime_error);
  {
    h5::File f = h5::File::create(tmp.file("other.h5"));
    f.create_group("data");
  }
  try {
    read_result_file(tmp.file("other.h5"), params);
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("not a kickgas result file"), std::string::npos) << e.what();
  }
}

TEST(ResultFile, SummaryCommandPrintsWhatTheRunPrinted) {
  const Scratch tmp;
  const RunConfig cfg = make_config({{"replicas", "2"}});
  auto points = run_points(cfg);
  add_awkward_cases(points);
  const std::string path = tmp.file("run.h5");
  write_result_file(MPI_COMM_SELF, path, cfg, points);
  for (bool json : {false, true}) {
    std::vector<std::string> args{"summary", path};
    if (json) args.push_back("--json");
    const auto argv = argv_of(args);
    ::testing::internal::CaptureStdout();
    EXPECT_EQ(summary_command(static_cast<int>(argv.size()), argv.data()), 0);
    EXPECT_EQ(::testing::internal::GetCapturedStdout(), json ? summary_json(points) : summary_table(points));
  }
  const std::vector<std::string> args{"summary", tmp.file("missing.h5")};
  const auto argv = argv_of(args);
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(summary_command(static_cast<int>(argv.size()), argv.data()), 2);
  EXPECT_NE(::testing::internal::GetCapturedStderr().find("missing.h5"), std::string::npos);
}

// Every printed result states its K, beside alpha and phi.
TEST(ResultFile, SummaryStatesK) {
  const Scratch tmp;
  const RunConfig cfg = make_config({{"replicas", "1"}, {"kicks-per-collision", "3.5"}});
  const std::string path = tmp.file("run.h5");
  write_result_file(MPI_COMM_SELF, path, cfg, run_points(cfg));
  for (bool json : {false, true}) {
    std::vector<std::string> args{"summary", path};
    if (json) args.push_back("--json");
    const auto argv = argv_of(args);
    ::testing::internal::CaptureStdout();
    EXPECT_EQ(summary_command(static_cast<int>(argv.size()), argv.data()), 0);
    const std::string out = ::testing::internal::GetCapturedStdout();
    if (json) {
      EXPECT_NE(out.find("{\"alpha\":0.7,\"phi\":0.3,\"N\":16,\"dim\":2,\"K\":3.5,"),
                std::string::npos) << out;
    } else {
      EXPECT_EQ(out.rfind("alpha  phi    K      N", 0), 0u) << out;
      EXPECT_NE(out.find("\n0.7    0.3    3.5    16 "), std::string::npos) << out;
      EXPECT_NE(out.find("\n0.95   0.3    3.5    16 "), std::string::npos) << out;
    }
  }
}

TEST(Merge, DisjointReplicasEqualOneRun) {
  const Scratch tmp;
  // With frames: the merged file keeps every replica's particles group, renamed by its position.
  const RunConfig whole_cfg = make_config({{"replicas", "4"}, {"trajectory-interval", "4"}});
  auto whole = run_points(whole_cfg);
  Histogram h(0.0, 1.0, 4);
  for (auto& pt : whole) {  // per-replica histograms, so that the sums are tested
    for (auto& r : pt.replicas) {
      Histogram hr = h;
      for (int k = 0; k <= r.replica; ++k) hr.add(0.2 * k);
      r.outcome.report.histograms["x"] = hr;
    }
    merge_replicas(pt);
  }
  write_result_file(MPI_COMM_SELF, tmp.file("whole.h5"), whole_cfg, whole);
  write_result_file(MPI_COMM_SELF, tmp.file("a.h5"), make_config({{"replicas", "2"}, {"trajectory-interval", "4"}}),
                    slice(whole, 0, 2));
  write_result_file(MPI_COMM_SELF, tmp.file("b.h5"), make_config({{"replicas", "2"}, {"first-replica", "2"}, {"trajectory-interval", "4"}}),
                    slice(whole, 2, 2));

  for (const auto& order : {std::vector<std::string>{"a.h5", "b.h5"}, std::vector<std::string>{"b.h5", "a.h5"}}) {
    std::string err;
    ASSERT_EQ(merge({"--overwrite", "-o", tmp.file("merged.h5"), tmp.file(order[0]), tmp.file(order[1])}, &err), 0)
        << err;
    RunConfigParams params;
    std::vector<PointStreams> streams;
    const auto merged = read_result_file(tmp.file("merged.h5"), params, &streams);
    expect_same_points(whole, merged);
    EXPECT_EQ(summary_json(merged), summary_json(whole));
    EXPECT_EQ(summary_table(merged), summary_table(whole));
    expect_same_datasets(numeric_datasets(tmp.file("merged.h5")), numeric_datasets(tmp.file("whole.h5")));
    EXPECT_EQ(params.replicas_per_point, 4);
    EXPECT_EQ(params.first_replica, 0);
    EXPECT_EQ(params.options.at("alpha"), "0.7,0.95");
    EXPECT_EQ(params.merged_from, (std::vector<std::string>{tmp.file(order[0]), tmp.file(order[1])}));
    EXPECT_EQ(streams, (std::vector<PointStreams>{{7, {0, 0, 0, 0}}, {7, {1, 1, 1, 1}}}));
    EXPECT_TRUE(err.empty()) << err;
  }
}

TEST(Merge, OtherPointsAreUnitedAndKeepTheirStreams) {
  const Scratch tmp;
  const RunConfig low_cfg = make_config({{"alpha", "0.7"}, {"replicas", "2"}});
  const RunConfig both_cfg = make_config({{"alpha", "0.95,0.7"}, {"replicas", "1"}, {"first-replica", "5"}});
  write_result_file(MPI_COMM_SELF, tmp.file("low.h5"), low_cfg, run_points(low_cfg));
  write_result_file(MPI_COMM_SELF, tmp.file("both.h5"), both_cfg, run_points(both_cfg));
  std::string err;
  ASSERT_EQ(merge({"-o", tmp.file("m.h5"), tmp.file("low.h5"), tmp.file("both.h5")}, &err), 0) << err;
  RunConfigParams params;
  std::vector<PointStreams> streams;
  const auto m = read_result_file(tmp.file("m.h5"), params, &streams);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].model.alpha, 0.7);
  EXPECT_EQ(m[1].model.alpha, 0.95);
  ASSERT_EQ(m[0].replicas.size(), 3u);
  EXPECT_EQ(m[0].replicas[2].replica, 5);
  // alpha 0.7 was point 1 of both.h5
  EXPECT_EQ(streams, (std::vector<PointStreams>{{7, {0, 0, 1}}, {7, {0}}}));
  EXPECT_EQ(params.replicas_per_point, 0);  // the points have different numbers of replicas
  EXPECT_EQ(params.options.at("alpha"), "0.7,0.95");
}

// A scan run as one job per point, each with a seed of its own (jobs/scans/paper-*.tsv).
TEST(Merge, PointsOfTheirOwnMayHaveSeedsOfTheirOwn) {
  const Scratch tmp;
  const RunConfig low = make_config({{"alpha", "0.7"}, {"replicas", "2"}, {"seed", "1000"}});
  const RunConfig high = make_config({{"alpha", "0.95"}, {"replicas", "2"}, {"seed", "1001"}});
  write_result_file(MPI_COMM_SELF, tmp.file("low.h5"), low, run_points(low));
  write_result_file(MPI_COMM_SELF, tmp.file("high.h5"), high, run_points(high));
  std::string err;
  ASSERT_EQ(merge({"-o", tmp.file("m.h5"), tmp.file("low.h5"), tmp.file("high.h5")}, &err), 0) << err;
  EXPECT_TRUE(err.empty()) << err;
  RunConfigParams params;
  std::vector<PointStreams> streams;
  const auto m = read_result_file(tmp.file("m.h5"), params, &streams);
  EXPECT_EQ(streams, (std::vector<PointStreams>{{1000, {0, 0}}, {1001, {0, 0}}}));
  EXPECT_EQ(params.seed, 1000u);
  EXPECT_EQ(h5::File::open_read_only(tmp.file("m.h5")).open_group("points").open_group("point_001")
                .read_attribute<std::uint64_t>("seed"),
            1001u);

  // The same seed for both: every replica of one point has the streams of one of the other.
  const RunConfig same = make_config({{"alpha", "0.95"}, {"replicas", "2"}, {"seed", "1000"}});
  write_result_file(MPI_COMM_SELF, tmp.file("same.h5"), same, run_points(same));
  ASSERT_EQ(merge({"-o", tmp.file("m2.h5"), tmp.file("low.h5"), tmp.file("same.h5")}, &err), 0) << err;
  EXPECT_NE(err.find("warning: points alpha=0.7 phi=0.3 and alpha=0.95 phi=0.3 share the random streams of 2 "
                     "replica(s) (seed 1000)"),
            std::string::npos)
      << err;
}

TEST(Merge, DuplicatedReplicasAreRefused) {
  const Scratch tmp;
  const RunConfig cfg = make_config({{"replicas", "2"}});
  write_result_file(MPI_COMM_SELF, tmp.file("a.h5"), cfg, run_points(cfg));
  const RunConfig overlap = make_config({{"replicas", "2"}, {"first-replica", "1"}});
  write_result_file(MPI_COMM_SELF, tmp.file("b.h5"), overlap, run_points(overlap));
  std::string err;
  EXPECT_EQ(merge({"-o", tmp.file("m.h5"), tmp.file("a.h5"), tmp.file("b.h5")}, &err), 2);
  EXPECT_NE(err.find("replica 1 of point alpha=0.7 phi=0.3 (seed 7) is in both"), std::string::npos) << err;
  EXPECT_EQ(merge({"-o", tmp.file("m.h5"), tmp.file("a.h5"), tmp.file("a.h5")}, &err), 2);
  EXPECT_FALSE(fs::exists(tmp.file("m.h5")));
}

TEST(Merge, IncompatibleConfigurationsAreRefused) {
  const Scratch tmp;
  const RunConfig cfg = make_config({{"replicas", "1"}});
  write_result_file(MPI_COMM_SELF, tmp.file("a.h5"), cfg, run_points(cfg));
  const RunConfig bigger = make_config({{"replicas", "1"}, {"first-replica", "1"}, {"N", "20"}});
  write_result_file(MPI_COMM_SELF, tmp.file("n20.h5"), bigger, run_points(bigger));
  const RunConfig seeded = make_config({{"replicas", "1"}, {"first-replica", "1"}, {"seed", "8"}});
  write_result_file(MPI_COMM_SELF, tmp.file("seed8.h5"), seeded, run_points(seeded));
  std::string err;
  EXPECT_EQ(merge({"-o", tmp.file("m.h5"), tmp.file("a.h5"), tmp.file("n20.h5")}, &err), 2);
  EXPECT_NE(err.find("N is 16 in " + tmp.file("a.h5") + " but 20 in " + tmp.file("n20.h5")), std::string::npos) << err;
  EXPECT_EQ(merge({"-o", tmp.file("m.h5"), tmp.file("a.h5"), tmp.file("seed8.h5")}, &err), 2);
  EXPECT_NE(err.find("point alpha=0.7 phi=0.3 has seed 7 in " + tmp.file("a.h5") + " but 8 in " + tmp.file("seed8.h5")),
            std::string::npos) << err;
  const RunConfig longer = make_config({{"replicas", "1"}, {"first-replica", "1"}, {"production", "32"}});
  write_result_file(MPI_COMM_SELF, tmp.file("long.h5"), longer, run_points(longer));
  EXPECT_EQ(merge({"-o", tmp.file("m.h5"), tmp.file("a.h5"), tmp.file("long.h5")}, &err), 2);
  EXPECT_NE(err.find("production is 24 in"), std::string::npos) << err;
  const RunConfig other_K = make_config({{"replicas", "1"}, {"first-replica", "1"}, {"kicks-per-collision", "3.5"}});
  write_result_file(MPI_COMM_SELF, tmp.file("k3.5.h5"), other_K, run_points(other_K));
  EXPECT_EQ(merge({"-o", tmp.file("m.h5"), tmp.file("a.h5"), tmp.file("k3.5.h5")}, &err), 2);
  EXPECT_NE(err.find("kicks-per-collision is 10 in " + tmp.file("a.h5") + " but 3.5 in " + tmp.file("k3.5.h5")),
            std::string::npos) << err;
  EXPECT_FALSE(fs::exists(tmp.file("m.h5")));
}

TEST(Merge, BadCommandLinesAreRefused) {
  const Scratch tmp;
  std::string err;
  EXPECT_EQ(merge({tmp.file("a.h5")}, &err), 2);
  EXPECT_NE(err.find("-o OUT.h5 is required"), std::string::npos) << err;
  EXPECT_EQ(merge({"-o", tmp.file("m.h5")}, &err), 2);
  EXPECT_EQ(merge({"-o", tmp.file("m.h5"), tmp.file("missing.h5")}, &err), 2);
  EXPECT_NE(err.find("cannot read"), std::string::npos) << err;
  EXPECT_EQ(merge({"-o", tmp.file("no/such/dir/m.h5"), tmp.file("a.h5")}, &err), 2);
  EXPECT_NE(err.find("does not exist"), std::string::npos) << err;
  EXPECT_EQ(merge({"--frobnicate"}, &err), 2);
}

TEST(H5io, TransferCountsWritesThatWereNotCollective) {
  const Scratch tmp;
  const h5::File f = h5::File::create(tmp.file("x.h5"), MPI_COMM_SELF);
  const h5::Dataset d = f.create_dataset<double>("d", {4});
  const std::vector<double> v{1, 2, 3, 4};
  h5::Transfer collective;
  d.write_all<double>(v, collective);
  EXPECT_EQ(collective.transfers(), 1u);
  EXPECT_EQ(collective.noncollective(), 0u);
  h5::Transfer transformed;  // a data transform makes HDF5 fall back to independent I/O
  ASSERT_GE(H5Pset_data_transform(transformed.id(), "x+1"), 0);
  d.write_all<double>(v, transformed);
  EXPECT_EQ(transformed.noncollective(), 1u);
  EXPECT_NE(transformed.noncollective_cause().find("data transform"), std::string::npos)
      << transformed.noncollective_cause();
}

TEST(H5io, RowSelectionsOfAnyShape) {
  const Scratch tmp;
  {
    const h5::File f = h5::File::create(tmp.file("rows.h5"), MPI_COMM_SELF);
    const h5::Dataset d = f.create_dataset<std::int64_t>("d", {7, 2});
    h5::Transfer x;
    // Evenly spaced, contiguous and irregular rows, in three writes.
    const std::vector<hsize_t> even{0, 3, 6}, run{1, 2}, odd{4, 5};
    d.write_rows<std::int64_t>(even, std::vector<std::int64_t>{0, 0, 3, 3, 6, 6}, x);
    d.write_rows<std::int64_t>(run, std::vector<std::int64_t>{1, 1, 2, 2}, x);
    d.write_rows<std::int64_t>(odd, std::vector<std::int64_t>{4, 4, 5, 5}, x);
    d.write_rows<std::int64_t>({}, {}, x);
    EXPECT_EQ(x.noncollective(), 0u);
    const std::vector<hsize_t> unsorted{2, 1};
    EXPECT_THROW(d.write_rows<std::int64_t>(unsorted, std::vector<std::int64_t>{0, 0, 0, 0}, x), h5::Error);
    const std::vector<hsize_t> irregular{0, 1, 5};
    const h5::Dataset e = f.create_dataset<double>("e", {6});
    e.write_rows<double>(irregular, std::vector<double>{1, 2, 6}, x);
  }
  const h5::File f = h5::File::open_read_only(tmp.file("rows.h5"));
  EXPECT_EQ(f.open_dataset("d").read<std::int64_t>(),
            (std::vector<std::int64_t>{0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6}));
  const auto e = f.open_dataset("e").read<double>();
  EXPECT_EQ(e[0], 1.0);
  EXPECT_EQ(e[1], 2.0);
  EXPECT_EQ(e[5], 6.0);
}

// Under mpiexec -n P: every rank writes the rows of "its" replicas (cyclic, like the driver);
// the file holds what one process writes alone, and every transfer was collective.
TEST(Parallel, CollectiveWriteEqualsSerialWrite) {
  const Scratch shared(true);
  const int ranks = world_size(), rank = world_rank();
  const RunConfig cfg = make_config({{"replicas", "5"}, {"trajectory-interval", "3"}});
  auto points = run_points(cfg, ranks);
  // Every rank must hold the same outcomes (the driver allgathers them); the ranks measured their
  // own wall times here, so replace those by values every rank agrees on.
  for (auto& pt : points) {
    for (auto& row : pt.replicas) {
      row.outcome.wall_seconds = 1.0 + row.replica;
      row.outcome.production_wall_seconds = 0.5 + row.replica;
    }
    merge_replicas(pt);
  }
  add_awkward_cases(points);
  const std::string path = shared.file("parallel.h5");
  const ResultFileStats stats = write_result_file(MPI_COMM_WORLD, path, cfg, points);
  EXPECT_EQ(stats.noncollective_transfers, 0u) << stats.noncollective_cause;
  EXPECT_GT(stats.transfers, 0u);
  EXPECT_TRUE(fs::exists(path));  // on every rank, as soon as the write returns
  if (rank == 0) {
    write_result_file(MPI_COMM_SELF, shared.file("serial.h5"), cfg, points);
    expect_same_datasets(numeric_datasets(path), numeric_datasets(shared.file("serial.h5")));
    RunConfigParams params;
    expect_same_points(points, read_result_file(path, params));
  }
  MPI_Barrier(MPI_COMM_WORLD);
  for (const auto& e : shared.entries()) EXPECT_EQ(e.find(".tmp."), std::string::npos) << e;

  // A failure in the collective part happens on every rank (they make the same calls): all
  // throw, none hangs, and neither the file nor its temporary is left.
  auto broken = points;
  broken.back().replicas.back().outcome.report.series["bad/name"] = {1.0};
  merge_replicas(broken.back());
  EXPECT_THROW(write_result_file(MPI_COMM_WORLD, shared.file("broken.h5"), cfg, broken), std::exception);
  MPI_Barrier(MPI_COMM_WORLD);
  for (const auto& e : shared.entries()) EXPECT_EQ(e.find("broken"), std::string::npos) << e;
}

// Sanitizer builds (KICKGAS_SANITIZE): Open MPI leaks in MPI_Init by design, partly from plugins
// already unloaded at exit (no suppression can name them), so leak checking is off for this
// binary; AddressSanitizer's other checks and UBSan stay on. Unused in other builds.
extern "C" const char* __asan_default_options() { return "detect_leaks=0"; }

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  ::testing::InitGoogleTest(&argc, argv);
  const int status = RUN_ALL_TESTS();
  MPI_Finalize();
  return status;
}
