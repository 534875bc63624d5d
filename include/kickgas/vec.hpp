#pragma once
#include <Eigen/Core>

namespace kickgas {
// Positions and velocities: fixed-size Eigen vectors, so the engine is one template for 2D and 3D.
template <int D>
using Vec = Eigen::Matrix<double, D, 1>;
}  // namespace kickgas
