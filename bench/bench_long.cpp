// A long run with no precision loss: elastic disks for 1e9 collisions (or --collisions C),
// comparing Z (collisional virial) and the collision frequency between the first and the last
// tenth of the run, and the kinetic energy and momentum at the end against the start.
//   bench_long [--collisions 1e9] [--N 1000] [--phi 0.2]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "kickgas/engine.hpp"
#include "kickgas/lattice.hpp"
#include "kickgas/params.hpp"

using namespace kickgas;

namespace {

class Tenths : public Observer<2> {
 public:
  std::string name() const override { return "tenths"; }
  void on_collision(const CollisionRecord<2>& c) override {
    if (!active) return;
    virial += c.distance * c.impulse;
    ++count;
  }
  void merge(const Observer<2>&) override {}
  void report(Report&) const override {}
  void save_state(ByteWriter&) const override {}
  void load_state(ByteReader&) override {}
  std::unique_ptr<Observer<2>> clone_empty() const override { return nullptr; }
  bool active = false;
  double virial = 0.0;
  std::uint64_t count = 0;
};

}  // namespace

int main(int argc, char** argv) {
  double total = 1e9, phi = 0.2;
  int N = 1000;
  for (int a = 1; a + 1 < argc; a += 2) {
    const std::string k = argv[a];
    if (k == "--collisions") total = std::atof(argv[a + 1]);
    else if (k == "--N") N = std::atoi(argv[a + 1]);
    else if (k == "--phi") phi = std::atof(argv[a + 1]);
    else { std::fprintf(stderr, "bench_long: unknown option %s\n", k.c_str()); return 2; }
  }
  ModelParams m;
  m.N = N;
  m.phi = phi;
  m.alpha = 1.0;
  const DerivedUnits u = derive_units(m);
  EngineConfig cfg;
  cfg.box_length = u.box_length;
  StreamKey key{7, 0, 0};
  RandomStream vs(key, StreamPurpose::InitialVelocities);
  Engine<2> e(cfg, lattice_positions<2>(N, u.box_length, Lattice::Hexagonal), maxwellian_velocities<2>(N, 1.0, vs), key);
  const auto kinetic = [&] {
    double k = 0.0;
    for (const auto& v : e.velocities()) k += 0.5 * v.squaredNorm();
    return k;
  };
  const double k0 = kinetic();
  const double T = 2.0 * k0 / (2.0 * (N - 1));
  Tenths obs;
  e.add_observer(&obs);
  const auto wall0 = std::chrono::steady_clock::now();
  double Z[2], omega[2];
  for (int part = 0; part < 2; ++part) {
    const double from = part == 0 ? 0.0 : 0.9 * total, to = part == 0 ? 0.1 * total : total;
    while (static_cast<double>(e.collisions()) < from) e.advance_window();
    obs.active = true;
    obs.virial = 0.0;
    obs.count = 0;
    const double t0 = e.time();
    while (static_cast<double>(e.collisions()) < to) e.advance_window();
    const double dt = e.time() - t0;
    obs.active = false;
    Z[part] = 1.0 + obs.virial / (2.0 * N * T * dt);
    omega[part] = 2.0 * static_cast<double>(obs.count) / (N * dt) / (u.omega_E * std::sqrt(T));
    std::printf("%s tenth: Z = %.6f, omega/omega_E(T) = %.6f (%llu collisions, t = %.6g)\n",
                part == 0 ? "first" : "last", Z[part], omega[part],
                static_cast<unsigned long long>(obs.count), e.time());
    std::fflush(stdout);
  }
  Vec<2> p = Vec<2>::Zero();
  for (const auto& v : e.velocities()) p += v;
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  std::printf("collisions %.3g in %.0f s (%.3g M/s); relative energy drift %.2e; |P| = %.2e; "
              "Z last - first = %.2e; omega last - first = %.2e\n",
              static_cast<double>(e.collisions()), s, static_cast<double>(e.collisions()) / s / 1e6,
              kinetic() / k0 - 1.0, p.norm(), Z[1] - Z[0], omega[1] - omega[0]);
  return 0;
}
