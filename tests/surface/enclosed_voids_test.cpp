// Filling a density's enclosed voids (surface/enclosed_voids.h): a hollow shell, a shell with a
// pinhole (joined to the outside through an opening narrower than the ball), a cup whose mouth is
// wider than the ball (kept open), and bad inputs.
#include <gtest/gtest.h>

#include <cmath>

#include "datasets/core/error.h"
#include "surface/enclosed_voids.h"
#include "surface/marching_cubes.h"

using namespace pong;
using namespace pong::surface;
using Eigen::Vector3d;

namespace {

// 1 inside the shape, 0 outside, on a grid of `n` points per axis over [-0.05, 0.05]^3.
ScalarGrid occupancy(int n, const std::function<bool(const Vector3d&)>& inside) {
  ScalarGrid g;
  g.dims = Eigen::Vector3i::Constant(n);
  g.spacing = 0.1 / (n - 1);
  g.origin = Vector3d::Constant(-0.05);
  g.values.resize(g.num_points());
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) g.values[g.index(i, j, k)] = inside(g.position(i, j, k)) ? 1.0 : 0.0;
  return g;
}

// A spherical shell 0.03 < |x| < 0.04 (wall 4 voxels at 2.5 mm), optionally with a cylindrical hole
// of radius `hole` along +z through the wall.
ScalarGrid shell(double hole) {
  return occupancy(41, [&](const Vector3d& x) {
    const double r = x.norm();
    if (hole > 0 && x.z() > 0 && std::hypot(x.x(), x.y()) < hole) return false;
    return r > 0.03 && r < 0.04;
  });
}

double inside_value(const ScalarGrid& g) { return g.values[g.index(20, 20, 20)]; }  // the centre

}  // namespace

TEST(EnclosedVoids, FillsAHollowShellAndLeavesTheOutsideAlone) {
  ScalarGrid g = shell(0);
  const ScalarGrid before = g;
  const VoidFilling st = fill_enclosed_voids(g, 0.5, 0);
  EXPECT_EQ(inside_value(g), 1.0);  // the cavity is solid now
  EXPECT_EQ(st.fill_value, 1.0);
  // Exactly the cavity's points: |x| <= 0.03 (4/3 pi 12^3 voxels, about 7238 points).
  int64_t cavity = 0;
  for (int64_t i = 0; i < g.num_points(); ++i) {
    const double r = g.position(int(i / (41 * 41)), int(i / 41 % 41), int(i % 41)).norm();
    const bool in_cavity = before.values[i] == 0 && r <= 0.03 + 1e-12;
    cavity += in_cavity;
    if (!in_cavity) {
      EXPECT_EQ(g.values[i], before.values[i]) << i;
    }
  }
  EXPECT_EQ(st.filled_points, cavity);
  EXPECT_NEAR(double(cavity), 4.0 / 3 * M_PI * 12 * 12 * 12, 400);
  // The mesh of the filled grid is one surface (the outer sphere), not two.
  MeshStats ms;
  MeshOptions mo;
  mo.largest_component = false;
  extract_mesh(before, 0.5, true, mo, nullptr, &ms);
  EXPECT_EQ(ms.components, 2);
  extract_mesh(g, 0.5, true, mo, nullptr, &ms);
  EXPECT_EQ(ms.components, 1);
}

TEST(EnclosedVoids, ClosesOpeningsNarrowerThanTheBallOnly) {
  // A 3.5 mm hole (1.4 voxels radius): flood fill alone goes through it, a 2-voxel ball does not.
  ScalarGrid g = shell(0.0035);
  fill_enclosed_voids(g, 0.5, 0);
  EXPECT_EQ(inside_value(g), 0.0);
  g = shell(0.0035);
  const VoidFilling st = fill_enclosed_voids(g, 0.5, 2);
  EXPECT_EQ(inside_value(g), 1.0);
  EXPECT_GT(st.filled_points, 7000);
  // A wide mouth (15 mm, 6 voxels) stays open with the same ball: a cup is not filled.
  g = shell(0.015);
  fill_enclosed_voids(g, 0.5, 2);
  EXPECT_EQ(inside_value(g), 0.0);
  // Points next to the outer surface outside stay empty (the opening of empty space is exact on
  // convex parts): the value just outside the outer sphere is unchanged.
  EXPECT_EQ(g.values[g.index(20, 20, 37)], 0.0);  // (0, 0, 0.0425): in the mouth
  EXPECT_EQ(g.values[g.index(37, 20, 20)], 0.0);  // (0.0425, 0, 0)
}

TEST(EnclosedVoids, BadInputsAreClearErrors) {
  ScalarGrid g = shell(0);
  EXPECT_THROW(fill_enclosed_voids(g, 0.5, -1), InputError);
  ScalarGrid bad = g;
  bad.values[5] = NAN;
  EXPECT_THROW(fill_enclosed_voids(bad, 0.5, 1), InputError);
  ScalarGrid empty;
  EXPECT_THROW(fill_enclosed_voids(empty, 0.5, 1), InputError);
  // Nothing solid (level above every value): nothing is filled, no error.
  ScalarGrid all_empty = g;
  const VoidFilling st = fill_enclosed_voids(all_empty, 2.0, 1);
  EXPECT_EQ(st.filled_points, 0);
  EXPECT_EQ(all_empty.values, g.values);
}
