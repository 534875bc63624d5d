#include "kickgas/result_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <set>
#include <stdexcept>

#include "kickgas/h5io.hpp"
#include "kickgas/observable_info.hpp"
#include "kickgas/theory.hpp"
#include "kickgas/observables/trajectory.hpp"

namespace kickgas {

namespace {

// /parameters attributes with a type of their own; an as_text entry of the same name ("seed") is
// stored only as the typed attribute.
const char* const kTypedParameters[] = {"code_version", "points", "replicas_per_point", "first_replica", "seed",
                                        "merged_from"};

bool is_typed_parameter(const std::string& key) {
  for (const char* t : kTypedParameters)
    if (key == t) return true;
  return false;
}

std::string point_name(std::size_t index) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "point_%03zu", index);
  return buf;
}

const char* kick_scheme_name(KickScheme s) { return s == KickScheme::Poisson ? "poisson" : "synchronous"; }
const char* lattice_name(Lattice l) { return l == Lattice::Square ? "square" : "hexagonal"; }

// ------------------------------------------------------------------------------------- writing

// Which rows of a point this rank writes.
std::vector<hsize_t> my_rows(const PointResult& pt, int rank, int ranks) {
  std::vector<hsize_t> rows;
  for (std::size_t k = 0; k < pt.replicas.size(); ++k) {
    const int r = pt.replicas[k].rank;
    const int owner = (r >= 0 && r < ranks) ? r : 0;
    if (owner == rank) rows.push_back(k);
  }
  return rows;
}

// A [R] dataset of T, each rank writing its rows' values get(row).
template <class T, class Get>
void write_column(const h5::Node& group, const std::string& name, const PointResult& pt,
                  const std::vector<hsize_t>& mine, h5::Transfer& xfer, Get get) {
  const h5::Dataset d = group.create_dataset<T>(name, {pt.replicas.size()});
  if (pt.replicas.empty()) return;
  std::vector<T> values;
  values.reserve(mine.size());
  for (hsize_t k : mine) values.push_back(static_cast<T>(get(pt.replicas[k])));
  d.write_rows<T>(mine, values, xfer);
}

// Rank 0 writes the whole dataset; the others take part with empty selections.
template <class T>
void write_from_rank0(const h5::Dataset& d, const std::vector<T>& values, int rank, h5::Transfer& xfer) {
  if (values.empty()) return;
  if (rank == 0) d.write_all<T>(values, xfer);
  else d.write_none<T>(xfer);
}

// Per-replica vectors of different lengths (Report::series or Report::arrays): values/NAME
// double [R, max length], NaN-padded, and lengths/NAME int64 [R] (-1: the replica has none).
void write_ragged(const h5::Group& replicas, const std::string& values_group, const std::string& lengths_group,
                  const PointResult& pt, const std::vector<hsize_t>& mine, h5::Transfer& xfer,
                  std::map<std::string, std::vector<double>> Report::*member) {
  // The names and widths of all replicas, from the reduction (this rank may hold few rows' reports).
  std::map<std::string, std::size_t> widths;
  if (pt.reduced && member == &Report::series) {
    for (const auto& [name, st] : pt.statistics) widths[name] = st.longest;
  } else if (pt.reduced) {
    widths = pt.array_widths;
  } else {
    for (const auto& row : pt.replicas)
      for (const auto& [name, values] : row.outcome.report.*member) widths[name] = std::max(widths[name], values.size());
  }
  std::erase_if(widths, [](const auto& entry) { return is_frame_array(entry.first); });  // frames: write_particles
  const h5::Group vg = replicas.create_group(values_group);
  const h5::Group lg = replicas.create_group(lengths_group);
  auto find = [&](const ReplicaRow& row, const std::string& name) -> const std::vector<double>* {
    const auto& m = row.outcome.report.*member;
    auto it = m.find(name);
    return it == m.end() ? nullptr : &it->second;
  };
  for (const auto& [name, width] : widths) {
    const h5::Dataset d = vg.create_dataset<double>(name, {pt.replicas.size(), width});
    std::vector<double> values;
    values.reserve(mine.size() * width);
    for (hsize_t k : mine) {
      const auto* v = find(pt.replicas[k], name);
      const std::size_t n = v ? v->size() : 0;
      for (std::size_t b = 0; b < width; ++b) values.push_back(b < n ? (*v)[b] : std::numeric_limits<double>::quiet_NaN());
    }
    if (width > 0 && !pt.replicas.empty()) d.write_rows<double>(mine, values, xfer);
    write_column<std::int64_t>(lg, name, pt, mine, xfer, [&](const ReplicaRow& row) {
      const auto* v = find(row, name);
      return v ? static_cast<std::int64_t>(v->size()) : std::int64_t{-1};
    });
  }
}

void write_header(const h5::File& f, const RunConfigParams& params, const std::string& author) {
  {
    const h5::Group h5md = f.create_group("h5md");
    h5md.write_attribute<std::vector<std::int32_t>>("version", {1, 1});
    const h5::Group a = h5md.create_group("author");
    a.write_attribute<std::string>("name", author);
    const h5::Group c = h5md.create_group("creator");
    c.write_attribute<std::string>("name", "kickgas");
    c.write_attribute<std::string>("version", KICKGAS_VERSION);
  }
  const h5::Group p = f.create_group("parameters");
  for (const auto& [key, value] : params.options)
    if (!is_typed_parameter(key)) p.write_attribute<std::string>(key, value);
  p.write_attribute<std::string>("code_version", params.code_version);
  p.write_attribute<std::int64_t>("points", params.points);
  p.write_attribute<std::int64_t>("replicas_per_point", params.replicas_per_point);
  p.write_attribute<std::int64_t>("first_replica", params.first_replica);
  p.write_attribute<std::uint64_t>("seed", params.seed);
  if (!params.merged_from.empty()) p.write_attribute<std::vector<std::string>>("merged_from", params.merged_from);
}

void write_histogram_attributes(const h5::Object& o, const Histogram& h) {
  o.write_attribute<double>("lo", h.lo);
  o.write_attribute<double>("hi", h.hi);
  o.write_attribute<std::uint64_t>("underflow", h.underflow);
  o.write_attribute<std::uint64_t>("overflow", h.overflow);
}

// What the point's theory references depend on (observable_info.hpp).
ReferencePoint reference_point(const PointResult& pt, const std::map<std::string, Estimate>& estimates) {
  ReferencePoint r;
  r.alpha = pt.model.alpha;
  r.phi = pt.model.phi;
  r.dim = pt.model.dim;
  r.driven = pt.units.driven;
  r.xi0_squared = pt.units.xi0_squared;
  const double uncorrected = static_cast<double>(pt.model.N) * 0.5 * pt.model.dim * pt.units.xi0_squared;
  if (r.driven && uncorrected > 0.0) r.injection_factor = pt.units.injected_power / uncorrected;
  if (auto t = estimates.find("T_over_TE"); t != estimates.end() && std::isfinite(t->second.mean))
    r.measured_T_over_TE = t->second.mean;
  return r;
}

// description, units, equation_label, equation: the entry of observable_info.hpp ("" when none).
void write_info_attributes(const h5::Object& o, const std::string& name) {
  const auto info = observable_info(name);
  o.write_attribute<std::string>("description", info ? info->description : "");
  o.write_attribute<std::string>("units", info ? info->units : "");
  o.write_attribute<std::string>("equation_label", info ? equation_labels(info->equations) : "");
  o.write_attribute<std::string>("equation", info ? equation_numbers(info->equations) : "");
}

// The attributes of observables/NAME beside its verdict (docs/output-format.md, "Observables").
void write_theory_attributes(const h5::Dataset& d, const std::string& name, const ReferencePoint& where,
                             const std::map<std::string, double>& means, const std::map<std::string, double>& stderrs) {
  write_info_attributes(d, name);
  if (const auto ref = observable_reference(name, where)) {
    d.write_attribute<double>("reference", ref->value);
    d.write_attribute<std::string>("reference_basis", ref->basis);
    d.write_attribute<std::string>("reference_kind", ref->kind);
    d.write_attribute<std::string>("reference_temperature", ref->temperature);
    d.write_attribute<std::string>("reference_equation_label", equation_labels(ref->equations));
    d.write_attribute<std::string>("reference_equation", equation_numbers(ref->equations));
  }
  if (const auto pred = moment_prediction(name, where, means, stderrs)) {
    d.write_attribute<double>("from_moments", pred->value);
    d.write_attribute<double>("from_moments_stderr", pred->stderr_of_mean);
    d.write_attribute<std::string>("from_moments_equation_label", equation_labels(pred->equations));
    d.write_attribute<std::string>("from_moments_equation", equation_numbers(pred->equations));
  }
}

void write_point(const h5::Group& points_group, std::size_t position, const PointResult& pt,
                 const PointStreams& streams, int rank, int ranks, h5::Transfer& xfer) {
  const h5::Group g = points_group.create_group(point_name(position));
  const ModelParams& m = pt.model;
  const DerivedUnits& u = pt.units;
  g.write_attribute<double>("alpha", m.alpha);
  g.write_attribute<double>("phi", m.phi);
  g.write_attribute<std::int64_t>("N", m.N);
  g.write_attribute<std::int64_t>("dim", m.dim);
  g.write_attribute<double>("kicks_per_collision", m.kicks_per_collision);
  g.write_attribute<std::int64_t>("driven", u.driven ? 1 : 0);
  g.write_attribute<double>("chi_E", u.chi_E);
  g.write_attribute<double>("omega_E", u.omega_E);
  g.write_attribute<double>("xi0_squared", u.xi0_squared);
  g.write_attribute<double>("box_length", u.box_length);
  g.write_attribute<double>("number_density", u.number_density);
  g.write_attribute<double>("injected_power", u.injected_power);
  g.write_attribute<std::uint64_t>("collisions", pt.collisions());
  g.write_attribute<std::int64_t>("replicas", static_cast<std::int64_t>(pt.replicas.size()));
  g.write_attribute<double>("kick_interval", u.kick_interval);
  g.write_attribute<double>("poisson_rate", u.poisson_rate);
  g.write_attribute<std::string>("kick_scheme", kick_scheme_name(m.kick_scheme));
  g.write_attribute<std::int64_t>("subtract_mean_kick", m.subtract_mean_kick ? 1 : 0);
  g.write_attribute<std::string>("lattice", lattice_name(m.lattice));
  g.write_attribute<std::uint64_t>("seed", streams.seed);

  const std::vector<hsize_t> mine = my_rows(pt, rank, ranks);
  {
    const h5::Group r = g.create_group("replicas");
    write_column<std::int64_t>(r, "replica", pt, mine, xfer, [](const ReplicaRow& row) { return row.replica; });
    {
      const h5::Dataset d = r.create_dataset<std::int64_t>("stream_point", {pt.replicas.size()});
      std::vector<std::int64_t> values;
      for (hsize_t k : mine) values.push_back(streams.stream_point[k]);
      if (!pt.replicas.empty()) d.write_rows<std::int64_t>(mine, values, xfer);
    }
    write_column<std::uint64_t>(r, "collisions", pt, mine, xfer, [](const ReplicaRow& row) { return row.outcome.collisions; });
    write_column<std::uint64_t>(r, "kicks", pt, mine, xfer, [](const ReplicaRow& row) { return row.outcome.kicks; });
    write_column<double>(r, "simulated_time", pt, mine, xfer, [](const ReplicaRow& row) { return row.outcome.simulated_time; });
    write_column<std::int64_t>(r, "failed", pt, mine, xfer, [](const ReplicaRow& row) { return row.outcome.failed ? 1 : 0; });
    write_column<std::uint64_t>(r, "windows", pt, mine, xfer, [](const ReplicaRow& row) { return row.outcome.windows; });
    write_column<std::uint64_t>(r, "cell_crossings", pt, mine, xfer,
                                [](const ReplicaRow& row) { return row.outcome.cell_crossings; });
    write_column<double>(r, "missed_contact_bound", pt, mine, xfer,
                         [](const ReplicaRow& row) { return row.outcome.missed_contact_bound; });
    // Variable-length strings cannot be written through MPI-IO (HDF5 1.10): the dataset is
    // created here, collectively, and filled by rank 0 after the parallel file is closed.
    (void)r.create_string_dataset("error", pt.replicas.size());

    write_ragged(r, "series", "batches", pt, mine, xfer, &Report::series);
    write_ragged(r, "arrays", "array_lengths", pt, mine, xfer, &Report::arrays);
  }
  {
    // What the replicas cost on this machine: kept apart, so that everything else in the file
    // is the same on any machine (docs/output-format.md, "performance").
    const h5::Group f = g.create_group("performance");
    const double N = static_cast<double>(m.N);
    write_column<double>(f, "wall_seconds", pt, mine, xfer, [](const ReplicaRow& row) { return row.outcome.wall_seconds; });
    write_column<double>(f, "production_wall_seconds", pt, mine, xfer,
                         [](const ReplicaRow& row) { return row.outcome.production_wall_seconds; });
    const auto ratio = [](double a, double b) { return b > 0.0 ? a / b : std::numeric_limits<double>::quiet_NaN(); };
    write_column<double>(f, "collisions_per_second", pt, mine, xfer, [&](const ReplicaRow& row) {
      return ratio(static_cast<double>(row.outcome.collisions), row.outcome.production_wall_seconds);
    });
    write_column<double>(f, "ns_per_particle_kick", pt, mine, xfer, [&](const ReplicaRow& row) {
      return ratio(1e9 * row.outcome.production_wall_seconds, N * static_cast<double>(row.outcome.kicks));
    });
    write_column<std::uint64_t>(f, "engine_bytes", pt, mine, xfer,
                                [](const ReplicaRow& row) { return row.outcome.engine_bytes; });
  }
  {
    const h5::Group o = g.create_group("observables");
    const Verdicts verdicts = point_verdicts(pt);
    const std::map<std::string, Estimate> estimates = point_estimates(pt);
    std::map<std::string, double> means, stderrs;
    for (const auto& [name, est] : estimates) {
      means[name] = est.mean;
      stderrs[name] = est.stderr_of_mean;
    }
    const ReferencePoint where = reference_point(pt, estimates);
    for (const auto& [name, est] : estimates) {
      const h5::Dataset d = o.create_dataset<double>(name, {3});
      write_from_rank0<double>(d, {est.mean, est.stderr_of_mean, static_cast<double>(est.samples)}, rank, xfer);
      write_theory_attributes(d, name, where, means, stderrs);
      auto note = pt.merged.notes.find(name);
      if (note != pt.merged.notes.end()) d.write_attribute<std::string>("note", note->second);
      if (auto v = verdicts.find(name); v != verdicts.end()) {
        d.write_attribute<std::string>("status", v->second.status);
        d.write_attribute<std::string>("reason", v->second.reason);
        d.write_attribute<std::int64_t>("stderr_meaningful", v->second.stderr_meaningful ? 1 : 0);
      }
    }
  }
  {
    const h5::Group n = g.create_group("notes");
    for (const auto& [key, text] : pt.merged.notes) n.write_attribute<std::string>(key, text);
  }
  {
    const h5::Group hs = g.create_group("histograms");
    for (const auto& [name, h] : pt.merged.histograms) {
      const h5::Group hg = hs.create_group(name);
      write_histogram_attributes(hg, h);
      const std::size_t bins = h.counts.size();
      const h5::Dataset counts = hg.create_dataset<std::uint64_t>("counts", {bins});
      write_histogram_attributes(counts, h);
      write_from_rank0<std::uint64_t>(counts, h.counts, rank, xfer);
      std::vector<double> edges(bins + 1);
      for (std::size_t k = 0; k <= bins; ++k)
        edges[k] = k == bins ? h.hi : h.lo + (h.hi - h.lo) * static_cast<double>(k) / static_cast<double>(bins);
      const h5::Dataset e = hg.create_dataset<double>("edges", {bins + 1});
      write_from_rank0<double>(e, edges, rank, xfer);
      write_info_attributes(hg, name);
      const double a2 = theory::a2_sonine(m.alpha, m.dim);
      if (const auto density = histogram_theory_density(name, edges, a2, m.dim)) {
        const h5::Dataset t = hg.create_dataset<double>("theory_density", {bins});
        write_from_rank0<double>(t, density->density, rank, xfer);
        for (const auto& known : theory_histograms())
          if (known.name == name && known.depends_on_a2) t.write_attribute<double>("a2", a2);
        t.write_attribute<std::string>("basis", density->basis);
        t.write_attribute<std::string>("equation_label", equation_labels(density->equations));
        t.write_attribute<std::string>("equation", equation_numbers(density->equations));
      }
    }
  }
}

// ----------------------------------------------------------------------------- H5MD particles

// The particles group of replica `replica` of point `position` (docs/output-format.md).
std::string particles_group_name(std::size_t position, int replica) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "point_%03zu_replica_%04d", position, replica);
  return buf;
}

// Frames of one replica as H5MD time series: D-component values per particle.
struct Frames {
  const std::vector<double>* time = nullptr;
  const std::vector<double>* step = nullptr;
  const std::vector<double>* position = nullptr;
  const std::vector<double>* velocity = nullptr;
};

Frames frames_of(const Report& r) {
  auto find = [&](const char* name) -> const std::vector<double>* {
    auto it = r.arrays.find(name);
    return it == r.arrays.end() ? nullptr : &it->second;
  };
  return {find(kFrameTime), find(kFrameStep), find(kFramePosition), find(kFrameVelocity)};
}

// One H5MD time-dependent element: value [F, ...], step int64 [F], time double [F]. The owning
// rank writes, the others take part with empty selections.
void write_element(const h5::Group& parent, const std::string& name, std::vector<hsize_t> value_dims,
                   const std::vector<double>& values, const std::vector<double>& time,
                   const std::vector<double>& step, const char* value_unit, bool mine, h5::Transfer& xfer) {
  const hsize_t frames = value_dims.front();
  const h5::Group e = parent.create_group(name);
  const h5::Dataset v = e.create_dataset<double>("value", value_dims);
  v.write_attribute<std::string>("reduced_unit", value_unit);
  const h5::Dataset s = e.create_dataset<std::int64_t>("step", {frames});
  const h5::Dataset t = e.create_dataset<double>("time", {frames});
  t.write_attribute<std::string>("reduced_unit", "tau");
  if (mine) {
    std::vector<std::int64_t> steps(step.begin(), step.end());
    v.write_all<double>(values, xfer);
    s.write_all<std::int64_t>(steps, xfer);
    t.write_all<double>(time, xfer);
  } else {
    v.write_none<double>(xfer);
    s.write_none<std::int64_t>(xfer);
    t.write_none<double>(xfer);
  }
}

// /particles: one H5MD particles group per replica that has frames (observables/trajectory.hpp).
// Every rank creates every group and dataset; the rank that ran the replica writes its data.
void write_particles(const h5::File& f, const std::vector<PointResult>& points, int rank, int ranks,
                     h5::Transfer& xfer) {
  bool any = false;
  for (const auto& pt : points)
    for (const auto& row : pt.replicas) any = any || row.outcome.frames > 0;
  if (!any) return;
  const h5::Group particles = f.create_group("particles");
  for (std::size_t p = 0; p < points.size(); ++p) {
    const PointResult& pt = points[p];
    const auto D = static_cast<hsize_t>(pt.model.dim);
    const auto N = static_cast<hsize_t>(pt.model.N);
    const std::vector<hsize_t> mine = my_rows(pt, rank, ranks);
    for (std::size_t k = 0; k < pt.replicas.size(); ++k) {
      const ReplicaRow& row = pt.replicas[k];
      // Every rank knows each replica's frame count (a counter); only the rank that ran it holds
      // the frames.
      const hsize_t F = row.outcome.frames;
      if (F == 0) continue;
      const bool owner = std::find(mine.begin(), mine.end(), k) != mine.end();
      static const std::vector<double> none;
      Frames fr = frames_of(row.outcome.report);
      if (owner && (!fr.time || !fr.step || !fr.position || !fr.velocity || fr.time->size() != F ||
                    fr.step->size() != F || fr.position->size() != F * N * D || fr.velocity->size() != F * N * D))
        throw std::logic_error("replica " + std::to_string(row.replica) + " of " + point_name(p) +
                               ": frame arrays of inconsistent sizes");
      if (!owner) fr = {&none, &none, &none, &none};
      const h5::Group g = particles.create_group(particles_group_name(p, row.replica));
      g.write_attribute<std::string>("point", "/points/" + point_name(p));
      g.write_attribute<std::int64_t>("replica", row.replica);
      {
        const h5::Group box = g.create_group("box");
        box.write_attribute<std::int64_t>("dimension", static_cast<std::int64_t>(D));
        box.write_attribute<std::vector<std::string>>("boundary", std::vector<std::string>(D, "periodic"));
        // The edge vectors as the rows of a D x D matrix per frame (H5MD's triclinic form, which
        // MDAnalysis reads; the box is the cube of side L).
        std::vector<double> edges(F * D * D, 0.0);
        for (hsize_t t = 0; t < F; ++t)
          for (hsize_t a = 0; a < D; ++a) edges[(t * D + a) * D + a] = pt.units.box_length;
        write_element(box, "edges", {F, D, D}, edges, *fr.time, *fr.step, "sigma", owner, xfer);
      }
      write_element(g, "position", {F, N, D}, *fr.position, *fr.time, *fr.step, "sigma", owner, xfer);
      write_element(g, "velocity", {F, N, D}, *fr.velocity, *fr.time, *fr.step, "sigma/tau", owner, xfer);
    }
  }
}

// The frames of point `position`'s replicas from /particles, into their Report.arrays (and the
// point's merged report, as in a run).
void read_particles(const h5::Group& particles, int position, PointResult& pt) {
  for (auto& row : pt.replicas) {
    const std::string name = particles_group_name(static_cast<std::size_t>(position), row.replica);
    if (!particles.has_group(name)) continue;
    const h5::Group g = particles.open_group(name);
    auto& arrays = row.outcome.report.arrays;
    const h5::Group pos = g.open_group("position");
    arrays[kFrameTime] = pos.open_dataset("time").read<double>();
    const auto steps = pos.open_dataset("step").read<std::int64_t>();
    arrays[kFrameStep].assign(steps.begin(), steps.end());
    arrays[kFramePosition] = pos.open_dataset("value").read<double>();
    arrays[kFrameVelocity] = g.open_group("velocity").open_dataset("value").read<double>();
    row.outcome.frames = arrays[kFrameTime].size();
    for (const char* frame_array : {kFrameTime, kFrameStep, kFramePosition, kFrameVelocity}) {
      auto& merged = pt.merged.arrays[frame_array];
      merged.insert(merged.end(), arrays[frame_array].begin(), arrays[frame_array].end());
    }
  }
}

// Rank 0, after the parallel file is closed: the variable-length string datasets.
void write_strings_serially(const std::string& tmp, const std::vector<PointResult>& points) {
  h5::File f = h5::File::open_read_write(tmp);
  {
    const h5::Group pg = f.open_group("points");
    for (std::size_t p = 0; p < points.size(); ++p) {
      std::vector<std::string> errors;
      for (const auto& row : points[p].replicas) errors.push_back(row.outcome.error);
      pg.open_group(point_name(p)).open_group("replicas").open_dataset("error").write_strings(errors);
    }
  }
  f.close();
}

void sync_file(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) throw std::runtime_error("cannot open " + path + " to flush it to disk");
  const int rc = ::fsync(fd);
  ::close(fd);
  if (rc != 0) throw std::runtime_error("cannot flush " + path + " to disk");
}

std::string broadcast_string(std::string s, int root, MPI_Comm comm) {
  unsigned long long n = s.size();
  MPI_Bcast(&n, 1, MPI_UNSIGNED_LONG_LONG, root, comm);
  s.resize(n);
  if (n > 0) MPI_Bcast(s.data(), static_cast<int>(n), MPI_CHAR, root, comm);
  return s;
}

// ------------------------------------------------------------------------------------- reading

std::string option_or(const RunConfigParams& params, const std::string& key, const std::string& fallback) {
  auto it = params.options.find(key);
  return it == params.options.end() ? fallback : it->second;
}

Histogram read_histogram(const h5::Group& hg) {
  Histogram h;
  h.lo = hg.read_attribute<double>("lo");
  h.hi = hg.read_attribute<double>("hi");
  h.underflow = hg.read_attribute<std::uint64_t>("underflow");
  h.overflow = hg.read_attribute<std::uint64_t>("overflow");
  h.counts = hg.open_dataset("counts").read<std::uint64_t>();
  return h;
}

void read_ragged(const h5::Group& r, const std::string& values_group, const std::string& lengths_group,
                 PointResult& pt, std::map<std::string, std::vector<double>> Report::*member) {
  if (!r.has_group(values_group)) return;
  const std::size_t R = pt.replicas.size();
  const h5::Group vg = r.open_group(values_group);
  const bool have_lengths = r.has_group(lengths_group);
  for (const auto& name : vg.children()) {
    const h5::Dataset d = vg.open_dataset(name);
    const auto dims = d.dims();
    if (dims.size() != 2 || dims[0] != R)
      throw std::runtime_error(d.path() + ": expected shape [" + std::to_string(R) + ", B]");
    const std::size_t width = dims[1];
    const auto values = d.read<double>();
    std::vector<std::int64_t> lengths;
    if (have_lengths && r.open_group(lengths_group).has(name)) {
      lengths = r.open_group(lengths_group).open_dataset(name).read<std::int64_t>();
    } else {  // without the lengths, trailing NaN is padding
      for (std::size_t k = 0; k < R; ++k) {
        std::size_t n = width;
        while (n > 0 && std::isnan(values[k * width + n - 1])) --n;
        lengths.push_back(static_cast<std::int64_t>(n));
      }
    }
    if (lengths.size() != R)
      throw std::runtime_error(r.path() + "/" + lengths_group + "/" + name + ": wrong number of rows");
    for (std::size_t k = 0; k < R; ++k) {
      if (lengths[k] < 0) continue;  // this replica has none
      const auto n = std::min<std::size_t>(static_cast<std::size_t>(lengths[k]), width);
      const double* first = values.data() + k * width;
      (pt.replicas[k].outcome.report.*member)[name].assign(first, first + n);
    }
  }
}

PointResult read_point(const h5::Group& g, int index, const RunConfigParams& params,
                       PointStreams& streams) {
  PointResult pt;
  pt.index = index;
  ModelParams& m = pt.model;
  m.alpha = g.read_attribute<double>("alpha");
  m.phi = g.read_attribute<double>("phi");
  m.N = static_cast<int>(g.read_attribute<std::int64_t>("N"));
  m.dim = static_cast<int>(g.read_attribute<std::int64_t>("dim"));
  m.kicks_per_collision = g.read_attribute<double>("kicks_per_collision");
  const std::string scheme = g.has_attribute("kick_scheme") ? g.read_attribute<std::string>("kick_scheme")
                                                            : option_or(params, "kick-scheme", "synchronous");
  m.kick_scheme = scheme == "poisson" ? KickScheme::Poisson : KickScheme::Synchronous;
  m.subtract_mean_kick = g.has_attribute("subtract_mean_kick")
                             ? g.read_attribute<std::int64_t>("subtract_mean_kick") != 0
                             : option_or(params, "keep-mean-kick", "false") != "true";
  const std::string lattice = g.has_attribute("lattice") ? g.read_attribute<std::string>("lattice")
                                                         : option_or(params, "lattice", "hexagonal");
  m.lattice = lattice == "square" ? Lattice::Square : Lattice::Hexagonal;

  DerivedUnits& u = pt.units;
  u.driven = g.read_attribute<std::int64_t>("driven") != 0;
  u.chi_E = g.read_attribute<double>("chi_E");
  u.omega_E = g.read_attribute<double>("omega_E");
  u.xi0_squared = g.read_attribute<double>("xi0_squared");
  u.box_length = g.read_attribute<double>("box_length");
  u.number_density = g.read_attribute<double>("number_density");
  u.injected_power = g.read_attribute<double>("injected_power");
  if (g.has_attribute("kick_interval") && g.has_attribute("poisson_rate")) {
    u.kick_interval = g.read_attribute<double>("kick_interval");
    u.poisson_rate = g.read_attribute<double>("poisson_rate");
  } else {
    const DerivedUnits d = derive_units(m);
    u.kick_interval = d.kick_interval;
    u.poisson_rate = d.poisson_rate;
  }

  const h5::Group r = g.open_group("replicas");
  const auto replica = r.open_dataset("replica").read<std::int64_t>();
  const std::size_t R = replica.size();
  auto column_of = [&](const h5::Group& group, const std::string& name, auto zero) {
    using T = decltype(zero);
    if (!group.has(name)) return std::vector<T>(R, zero);
    auto v = group.open_dataset(name).read<T>();
    if (v.size() != R)
      throw std::runtime_error(group.path() + "/" + name + ": " + std::to_string(v.size()) + " rows, expected " +
                               std::to_string(R));
    return v;
  };
  auto column = [&](const std::string& name, auto zero) { return column_of(r, name, zero); };
  const auto collisions = column("collisions", std::uint64_t{0});
  const auto kicks = column("kicks", std::uint64_t{0});
  const auto simulated_time = column("simulated_time", 0.0);
  const auto failed = column("failed", std::int64_t{0});
  const auto windows = column("windows", std::uint64_t{0});
  const auto cell_crossings = column("cell_crossings", std::uint64_t{0});
  const auto missed_contact_bound = column("missed_contact_bound", 0.0);
  if (!g.has_group("performance")) throw std::runtime_error(g.path() + ": no performance group");
  const h5::Group f = g.open_group("performance");
  const auto wall_seconds = column_of(f, "wall_seconds", 0.0);
  const auto production_wall_seconds = column_of(f, "production_wall_seconds", 0.0);
  const auto engine_bytes = column_of(f, "engine_bytes", std::uint64_t{0});
  streams.stream_point = column("stream_point", std::int64_t{index});
  streams.seed = g.has_attribute("seed") ? g.read_attribute<std::uint64_t>("seed") : params.seed;
  std::vector<std::string> errors(R);
  if (r.has("error")) {
    errors = r.open_dataset("error").read_strings();
    if (errors.size() != R) throw std::runtime_error(r.path() + "/error: wrong number of rows");
  }

  pt.replicas.resize(R);
  for (std::size_t k = 0; k < R; ++k) {
    ReplicaRow& row = pt.replicas[k];
    row.replica = static_cast<int>(replica[k]);
    row.rank = 0;
    ReplicaOutcome& o = row.outcome;
    o.collisions = collisions[k];
    o.kicks = kicks[k];
    o.simulated_time = simulated_time[k];
    o.wall_seconds = wall_seconds[k];
    o.production_wall_seconds = production_wall_seconds[k];
    o.failed = failed[k] != 0;
    o.windows = windows[k];
    o.cell_crossings = cell_crossings[k];
    o.missed_contact_bound = missed_contact_bound[k];
    o.engine_bytes = static_cast<std::size_t>(engine_bytes[k]);
    o.error = errors[k];
  }
  read_ragged(r, "series", "batches", pt, &Report::series);
  read_ragged(r, "arrays", "array_lengths", pt, &Report::arrays);
  merge_replicas(pt);
  if (g.has_group("histograms")) {
    const h5::Group hs = g.open_group("histograms");
    for (const auto& name : hs.children()) pt.merged.histograms[name] = read_histogram(hs.open_group(name));
  }
  if (g.has_group("notes")) {
    const h5::Group n = g.open_group("notes");
    for (const auto& key : n.attribute_names()) pt.merged.notes[key] = n.read_attribute<std::string>(key);
  } else if (g.has_group("observables")) {
    const h5::Group o = g.open_group("observables");
    for (const auto& name : o.children()) {
      const h5::Dataset d = o.open_dataset(name);
      if (d.has_attribute("note")) pt.merged.notes[name] = d.read_attribute<std::string>("note");
    }
  }
  return pt;
}

// "point_NNN" -> NNN, or -1.
int point_number(const std::string& name) {
  if (name.rfind("point_", 0) != 0 || name.size() == 6) return -1;
  int n = 0;
  for (std::size_t k = 6; k < name.size(); ++k) {
    if (name[k] < '0' || name[k] > '9' || n > 100000000) return -1;
    n = n * 10 + (name[k] - '0');
  }
  return n;
}

}  // namespace

RunConfigParams config_params(const std::map<std::string, std::string>& options, std::uint64_t seed, int points,
                              int replicas_per_point, int first_replica) {
  RunConfigParams p;
  p.options = options;
  p.options["seed"] = std::to_string(seed);
  p.code_version = KICKGAS_VERSION;
  p.points = points;
  p.replicas_per_point = replicas_per_point;
  p.first_replica = first_replica;
  p.seed = seed;
  return p;
}

RunConfigParams run_config_params(const RunConfig& cfg) {
  return config_params(cfg.as_text, cfg.seed, cfg.points(), cfg.replicas, cfg.first_replica);
}

ResultFileStats write_result_file(MPI_Comm comm, const std::string& path, const RunConfig& cfg,
                                  const std::vector<PointResult>& points) {
  return write_result_file(comm, path, run_config_params(cfg), points, nullptr);
}

ResultFileStats write_result_file(MPI_Comm comm, const std::string& path, const RunConfigParams& params,
                                  const std::vector<PointResult>& points, const std::vector<PointStreams>* given) {
  const auto t0 = std::chrono::steady_clock::now();
  int rank = 0, ranks = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &ranks);

  std::vector<PointStreams> streams;
  if (given) {
    streams = *given;
    bool ok = streams.size() == points.size();
    for (std::size_t p = 0; ok && p < points.size(); ++p)
      ok = streams[p].stream_point.size() == points[p].replicas.size();
    if (!ok) throw std::invalid_argument("write_result_file: streams do not match the points' rows");
  } else {
    for (const auto& pt : points)
      streams.push_back({params.seed, std::vector<std::int64_t>(pt.replicas.size(), pt.index)});
  }

  // Every rank must use the same names and attribute values: rank 0's.
  long long pid = rank == 0 ? static_cast<long long>(::getpid()) : 0;
  MPI_Bcast(&pid, 1, MPI_LONG_LONG, 0, comm);
  const std::string tmp = path + ".tmp." + std::to_string(pid);
  const char* user = std::getenv("USER");
  const std::string author = broadcast_string(rank == 0 && user && *user ? user : "unknown", 0, comm);

  h5::Transfer xfer;
  try {
    h5::File f = h5::File::create(tmp, comm);
    write_header(f, params, author);
    {
      const h5::Group pg = f.create_group("points");
      for (std::size_t p = 0; p < points.size(); ++p) write_point(pg, p, points[p], streams[p], rank, ranks, xfer);
    }
    write_particles(f, points, rank, ranks, xfer);
    f.close();
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw;
  }
  MPI_Barrier(comm);

  // Rank 0 alone: the string datasets, flush, rename. The outcome is broadcast so that every
  // rank returns (or throws) together, and PATH exists when any rank returns.
  std::string failure;
  unsigned long long bytes = 0;
  if (rank == 0) {
    try {
      write_strings_serially(tmp, points);
      sync_file(tmp);
      std::filesystem::rename(tmp, path);
      bytes = std::filesystem::file_size(path);
    } catch (const std::exception& e) {
      failure = e.what();
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
    }
  }
  failure = broadcast_string(failure, 0, comm);
  if (!failure.empty()) throw std::runtime_error("writing " + path + ": " + failure);
  MPI_Bcast(&bytes, 1, MPI_UNSIGNED_LONG_LONG, 0, comm);

  ResultFileStats stats;
  stats.bytes = bytes;
  unsigned long long mine[2] = {xfer.transfers(), xfer.noncollective()}, sums[2] = {0, 0};
  MPI_Allreduce(mine, sums, 2, MPI_UNSIGNED_LONG_LONG, MPI_SUM, comm);
  stats.transfers = sums[0];
  stats.noncollective_transfers = sums[1];
  stats.noncollective_cause = xfer.noncollective_cause();
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  MPI_Allreduce(MPI_IN_PLACE, &seconds, 1, MPI_DOUBLE, MPI_MAX, comm);
  stats.seconds = seconds;
  return stats;
}

std::vector<PointResult> read_result_file(const std::string& path, RunConfigParams& params_out,
                                          std::vector<PointStreams>* streams_out) {
  try {
    const h5::File f = h5::File::open_read_only(path);
    if (!f.has_group("h5md") || !f.has_group("parameters") || !f.has_group("points"))
      throw std::runtime_error("not a kickgas result file (no /h5md, /parameters or /points group)");
    {
      const h5::Group h5md = f.open_group("h5md");
      const std::string creator = h5md.open_group("creator").read_attribute<std::string>("name");
      if (creator != "kickgas") throw std::runtime_error("written by '" + creator + "', not by kickgas");
      params_out.author = h5md.open_group("author").read_attribute<std::string>("name");
    }
    RunConfigParams& params = params_out;
    params.options.clear();
    params.merged_from.clear();
    const h5::Group pg = f.open_group("parameters");
    for (const auto& key : pg.attribute_names()) {
      if (key == "code_version") params.code_version = pg.read_attribute<std::string>(key);
      else if (key == "points") params.points = pg.read_attribute<std::int64_t>(key);
      else if (key == "replicas_per_point") params.replicas_per_point = pg.read_attribute<std::int64_t>(key);
      else if (key == "first_replica") params.first_replica = pg.read_attribute<std::int64_t>(key);
      else if (key == "seed") params.seed = pg.read_attribute<std::uint64_t>(key);
      else if (key == "merged_from") params.merged_from = pg.read_attribute<std::vector<std::string>>(key);
      else if (pg.attribute_is_string(key)) params.options[key] = pg.read_attribute<std::string>(key);
    }
    params.options["seed"] = std::to_string(params.seed);

    const h5::Group points_group = f.open_group("points");
    std::vector<std::pair<int, std::string>> names;
    for (const auto& name : points_group.children())
      if (const int n = point_number(name); n >= 0) names.emplace_back(n, name);
    std::sort(names.begin(), names.end());
    std::vector<PointResult> points;
    std::vector<PointStreams> streams;
    for (const auto& [n, name] : names) {
      streams.emplace_back();
      points.push_back(read_point(points_group.open_group(name), n, params, streams.back()));
      if (f.has_group("particles")) read_particles(f.open_group("particles"), n, points.back());
    }
    if (streams_out) *streams_out = std::move(streams);
    return points;
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
}

}  // namespace kickgas
