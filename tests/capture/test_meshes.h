// Small meshes with known geometry for renderer tests (independent of the dataset objects).
#pragma once

#include "datasets/core/mesh.h"

namespace pong::capture::testing {

// Icosphere: every vertex lies exactly on the sphere; faces CCW seen from outside.
TriangleMesh icosphere(const Eigen::Vector3d& centre, double radius, int subdivisions);
// Axis-aligned box [lo, hi] as 12 triangles, faces CCW seen from outside.
TriangleMesh box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);

}  // namespace pong::capture::testing

#include <Eigen/Core>
#include <vector>

namespace pong::capture::testing {
// Convex hull of 2-D points, counter-clockwise (monotone chain).
std::vector<Eigen::Vector2d> convex_hull_2d(std::vector<Eigen::Vector2d> pts);
// Signed distance from p to a convex CCW polygon: negative inside.
double signed_distance_to_polygon(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& p);
}  // namespace pong::capture::testing
