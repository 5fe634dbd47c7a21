// Inside-a-closed-mesh test for the points of a regular grid, one vertical ray per grid column.
//
// The volume metrics of a decomposition sample a grid of ~10^6 points; one closest-point query per
// point against a 50k-triangle mesh costs seconds. Here each triangle is instead rasterised once onto
// the (x, y) columns its projection covers, giving the height at which the column crosses it and whether
// the crossing enters the solid (outward normal pointing down, -z) or leaves it. A point is inside when
// more entries than exits lie below it (the winding number of the mesh about the point, along the ray).
//
// A column passing exactly through an edge or a vertex of the projection (common: meshes with vertices on
// grid-aligned coordinates, boxes with square faces) is decided by a symbolic perturbation of the column,
// (x + eps, y + eps^2), with exact 2D orientation predicates (CGAL). Every column then crosses a closed
// mesh a consistent number of times: a shared edge is counted by exactly one of its two triangles, or by
// both with opposite signs at a silhouette. So the answer equals the sign of the exact signed distance for
// every point not on the surface, up to the rounding of the crossing heights (~1e-16 of the extent).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "datasets/core/mesh.h"

namespace pong::surface {

class ColumnWinding {
 public:
  // Columns at x_i = origin.x() + h (i + 1/2), y_j = origin.y() + h (j + 1/2), 0 <= i < nx, 0 <= j < ny.
  // The mesh must be closed and consistently oriented (outward); triangles whose projection has zero area
  // (vertical faces) are crossed by no column and are skipped.
  ColumnWinding(const TriangleMesh& mesh, const Eigen::Vector2d& origin, double h, int nx, int ny);

  double column_x(int i) const { return origin_.x() + h_ * (i + 0.5); }
  double column_y(int j) const { return origin_.y() + h_ * (j + 0.5); }

  // Whether (column_x(i), column_y(j), z) lies inside the mesh.
  bool inside(int i, int j, double z) const;

  // Crossings of column (i, j), for tests and diagnosis.
  size_t crossings(int i, int j) const { return columns_[size_t(i) * ny_ + j].size(); }

 private:
  struct Crossing {
    double z;
    int winding_above;  // winding number just above this crossing
  };
  Eigen::Vector2d origin_;
  double h_;
  int nx_, ny_;
  std::vector<std::vector<Crossing>> columns_;
};

}  // namespace pong::surface
