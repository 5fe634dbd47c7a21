// A triangle mesh: the geometry type passed between stages (objects, reconstructed surfaces,
// convex pieces). Units are metres; faces are counter-clockwise seen from outside (outward normals).
#pragma once

#include <Eigen/Core>
#include <map>
#include <string>

namespace pong {

struct TriangleMesh {
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> vertices;  // V x 3, metres
  Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor> faces;        // F x 3, vertex indices
  // Optional per-vertex albedo in [0, 1] (linear RGB); empty or V x 3.
  Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor> colors;
  // Optional named per-vertex scalars written to PLY (e.g. "mean_curvature", "sigma1"); each V long.
  std::map<std::string, Eigen::VectorXf> vertex_scalars;

  Eigen::Index num_vertices() const { return vertices.rows(); }
  Eigen::Index num_faces() const { return faces.rows(); }
  bool has_colors() const { return colors.rows() == vertices.rows() && colors.rows() > 0; }

  Eigen::Vector3d bbox_min() const { return vertices.colwise().minCoeff().transpose(); }
  Eigen::Vector3d bbox_max() const { return vertices.colwise().maxCoeff().transpose(); }
};

}  // namespace pong
