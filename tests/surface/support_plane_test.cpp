// The support plane (surface/support_plane.h): filling the unseen gap between the table and a solid
// that starts just above it, leaving overhangs alone, the cut that follows, and bad inputs.
#include "surface/support_plane.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "datasets/core/error.h"
#include "tests/surface/occupancy_grid.h"

using namespace pong;
using namespace pong::surface;
using Eigen::Vector3d;

namespace {

constexpr double kTableZ = -0.02;
constexpr int kN = 41;
constexpr double kH = 0.1 / (kN - 1);  // 2.5 mm

// A box over |x|, |y| <= 10 mm from `bottom` to z = 20 mm on 41^3 points over [-0.05, 0.05]^3 (1 inside,
// 0 outside: surface at level 0.5); the table (z = -20 mm) is grid layer 12.
ScalarGrid box_from(double bottom) {
  return test_grids::occupancy(kN, [=](const Vector3d& p) {
    return std::abs(p.x()) <= 0.0101 && std::abs(p.y()) <= 0.0101 && p.z() >= bottom - 1e-9 && p.z() <= 0.02;
  });
}

int layer(double z) { return int(std::lround((z + 0.05) / kH)); }

}  // namespace

TEST(SupportPlane, FillsTheGapUnderASolidThatStartsJustAboveTheTable) {
  // The solid starts 2 layers (5 mm) above the table: a 3.5-voxel contact height reaches it.
  ScalarGrid g = box_from(kTableZ + 2 * kH);
  const ScalarGrid decide = g;
  const SupportFill f = fill_to_support_plane(g, decide, 0.5, kTableZ, 3.5 * kH);
  // Footprint: |x|, |y| <= 10 mm is 9 x 9 columns; each gets its 2 gap layers and 3 under the table.
  EXPECT_EQ(f.filled_columns, 81);
  EXPECT_EQ(f.filled_points, 81 * 5);
  const int i0 = 20, t = layer(kTableZ);
  for (int k = t - 3; k < t + 2; ++k) EXPECT_EQ(g.at(i0, i0, k), 1.0) << "layer " << k;
  EXPECT_EQ(g.at(i0, i0, t - 4), 0.0);        // deeper under the table: left to the cut
  EXPECT_EQ(g.at(i0 + 5, i0, t), 0.0);        // beside the footprint: left alone
  // The cut then makes the filled bottom the plane itself: inside above the table layer, outside below.
  const SupportCut c = cut_below_support_plane(g, 0.5, kTableZ);
  EXPECT_GT(c.changed_points, 0);
  EXPECT_NEAR(g.at(i0, i0, t), 0.5, 1e-9);  // the plane passes through the table layer
  EXPECT_GT(g.at(i0, i0, t + 1), 0.5);
  EXPECT_LT(g.at(i0, i0, t - 1), 0.5);
}

TEST(SupportPlane, LeavesAnOverhangHigherThanTheContactHeightAlone) {
  // Starts 4 layers (10 mm) above the table: beyond a 2-voxel contact height, so it is an overhang.
  ScalarGrid g = box_from(kTableZ + 4 * kH);
  const ScalarGrid before = g;
  const SupportFill f = fill_to_support_plane(g, before, 0.5, kTableZ, 2 * kH);
  EXPECT_EQ(f.filled_columns, 0);
  EXPECT_EQ(f.filled_points, 0);
  EXPECT_EQ(g.values, before.values);
  // Height 0 is off.
  ScalarGrid touching = box_from(kTableZ + kH);
  const ScalarGrid t0 = touching;
  EXPECT_EQ(fill_to_support_plane(touching, t0, 0.5, kTableZ, 0).filled_points, 0);
  EXPECT_EQ(touching.values, t0.values);
}

TEST(SupportPlane, ASolidStandingOnTheTableOnlyGainsTheLayersUnderIt) {
  ScalarGrid g = box_from(kTableZ);
  const ScalarGrid decide = g;
  const SupportFill f = fill_to_support_plane(g, decide, 0.5, kTableZ, 2 * kH);
  EXPECT_EQ(f.filled_columns, 81);
  EXPECT_EQ(f.filled_points, 81 * 3);  // the 3 layers under the table, which the cut removes again
  cut_below_support_plane(g, 0.5, kTableZ);
  const int t = layer(kTableZ);
  EXPECT_NEAR(g.at(20, 20, t), 0.5, 1e-9);
  EXPECT_GT(g.at(20, 20, t + 1), 0.5);
  EXPECT_LT(g.at(20, 20, t - 1), 0.5);
}

TEST(SupportPlane, BadInputsAreClearErrors) {
  ScalarGrid g = box_from(kTableZ + kH);
  const ScalarGrid decide = g;
  EXPECT_THROW(fill_to_support_plane(g, decide, 0.5, kTableZ, -kH), InputError);
  EXPECT_THROW(fill_to_support_plane(g, decide, 0.5, kTableZ, std::numeric_limits<double>::quiet_NaN()), InputError);
  EXPECT_THROW(fill_to_support_plane(g, decide, 0.5, std::numeric_limits<double>::infinity(), kH), InputError);
  ScalarGrid small = g;
  small.dims.z() -= 1;
  small.values.resize(small.num_points());
  EXPECT_THROW(fill_to_support_plane(small, decide, 0.5, kTableZ, kH), InputError);
  EXPECT_EQ(g.values, decide.values);  // nothing changed by the refused calls
  EXPECT_THROW(cut_below_support_plane(g, 0.5, std::numeric_limits<double>::quiet_NaN()), InputError);
}
