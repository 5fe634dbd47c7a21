// Shared fixtures of the surface tests: density grids made from known shapes, temporary folders.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <functional>
#include <string>
#include <unistd.h>

#include "reconstruct/grid.h"

namespace pong::surface::testing {

// A density grid over [-half, half]^3 with `cells` cells whose activated density is
// peak * sigmoid(-(d(x) - shift) / width): d = signed distance of a shape, so the density's
// half-maximum sits at d = shift and the transition is `width` wide (m).
inline reconstruct::Grid density_grid(const std::function<double(const Eigen::Vector3d&)>& sdf, double half, int cells,
                                      double peak = 100, double width = 1e-3, double shift = 0) {
  reconstruct::Grid g = reconstruct::Grid::covering(
      Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-half), Eigen::Vector3d::Constant(half)), cells, 1.0, 0.0f);
  for (int i = 0; i < g.dims.x(); ++i)
    for (int j = 0; j < g.dims.y(); ++j)
      for (int k = 0; k < g.dims.z(); ++k) {
        const double d = sdf(g.point_position(i, j, k));
        const double rho = std::max(peak * reconstruct::sigmoid(-(d - shift) / width), 1e-30);
        g.at(i, j, k)[0] = float(reconstruct::softplus_inverse(rho));
      }
  return g;
}

inline double sphere_sdf(const Eigen::Vector3d& x, double r = 0.05) { return x.norm() - r; }

// A fresh empty folder under the system temporary folder.
inline std::filesystem::path temp_dir(const std::string& name) {
  const auto p = std::filesystem::temp_directory_path() / ("pong_surface_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

}  // namespace pong::surface::testing
