// Test grids for the surface stage's field operations: 1 inside a shape, 0 outside.
#pragma once

#include <functional>

#include "surface/bspline_grid.h"

namespace pong::surface::test_grids {

// 1 inside the shape, 0 outside, on a grid of `n` points per axis over [-0.05, 0.05]^3 (metres).
inline ScalarGrid occupancy(int n, const std::function<bool(const Eigen::Vector3d&)>& inside) {
  ScalarGrid g;
  g.dims = Eigen::Vector3i::Constant(n);
  g.spacing = 0.1 / (n - 1);
  g.origin = Eigen::Vector3d::Constant(-0.05);
  g.values.resize(g.num_points());
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) g.values[g.index(i, j, k)] = inside(g.position(i, j, k)) ? 1.0 : 0.0;
  return g;
}

}  // namespace pong::surface::test_grids
