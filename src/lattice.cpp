#include "kickgas/lattice.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace kickgas {

namespace {

struct Layout {
  int nx = 0, ny = 0;
  double min_distance = 0.0;
};

Layout best_2d_layout(int N, double box, Lattice kind) {
  Layout best;
  for (int nx = 1; nx <= N; ++nx) {
    int ny = (N + nx - 1) / nx;
    if (kind == Lattice::Hexagonal && ny % 2 == 1 && ny > 1) ++ny;  // periodic hexagonal rows
    const double a = box / nx, h = box / ny;
    double dmin = std::min(a, box);
    if (kind == Lattice::Hexagonal && ny > 1) dmin = std::min({dmin, std::hypot(0.5 * a, h), 2 * h});
    if (kind == Lattice::Square) dmin = std::min(dmin, ny > 1 ? h : box);
    if (dmin > best.min_distance) best = {nx, ny, dmin};
  }
  return best;
}

}  // namespace

template <>
std::vector<Vec<2>> lattice_positions<2>(int N, double box, Lattice kind) {
  const Layout lay = best_2d_layout(N, box, kind);
  if (lay.min_distance < 1.0 + 1e-9)
    throw std::invalid_argument("phi too high for a " +
                                std::string(kind == Lattice::Hexagonal ? "hexagonal" : "square") +
                                " lattice start: nearest sites " + std::to_string(lay.min_distance) +
                                " sigma apart (need > 1)");
  std::vector<Vec<2>> out;
  out.reserve(N);
  const double a = box / lay.nx, h = box / lay.ny;
  for (int r = 0; r < lay.ny && static_cast<int>(out.size()) < N; ++r)
    for (int c = 0; c < lay.nx && static_cast<int>(out.size()) < N; ++c) {
      const double shift = (kind == Lattice::Hexagonal && r % 2 == 1) ? 0.5 : 0.0;
      out.emplace_back((c + 0.25 + shift) * a, (r + 0.5) * h);
    }
  return out;
}

template <>
std::vector<Vec<3>> lattice_positions<3>(int N, double box, Lattice) {
  const int per_side = static_cast<int>(std::ceil(std::cbrt(static_cast<double>(N)) - 1e-12));
  const double a = box / per_side;
  if (a < 1.0 + 1e-9)
    throw std::invalid_argument("phi too high for a simple cubic lattice start: sites " +
                                std::to_string(a) + " sigma apart (need > 1)");
  std::vector<Vec<3>> out;
  out.reserve(N);
  for (int z = 0; z < per_side; ++z)
    for (int y = 0; y < per_side; ++y)
      for (int x = 0; x < per_side && static_cast<int>(out.size()) < N; ++x)
        if (static_cast<int>(out.size()) < N) out.emplace_back((x + 0.5) * a, (y + 0.5) * a, (z + 0.5) * a);
  return out;
}

template <int D>
std::vector<Vec<D>> maxwellian_velocities(int N, double T, RandomStream& stream) {
  std::vector<Vec<D>> v(N);
  Vec<D> mean = Vec<D>::Zero();
  for (auto& vi : v) {
    for (int k = 0; k < D; ++k) vi[k] = stream.normal();
    mean += vi;
  }
  mean /= N;
  double kinetic = 0.0;
  for (auto& vi : v) {
    vi -= mean;
    kinetic += 0.5 * vi.squaredNorm();
  }
  const double target = 0.5 * D * (N - 1) * T;
  const double scale = std::sqrt(target / kinetic);
  for (auto& vi : v) vi *= scale;
  return v;
}

template std::vector<Vec<2>> maxwellian_velocities<2>(int, double, RandomStream&);
template std::vector<Vec<3>> maxwellian_velocities<3>(int, double, RandomStream&);

}  // namespace kickgas
