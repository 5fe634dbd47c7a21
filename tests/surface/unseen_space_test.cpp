// The unseen-space fill (surface/unseen_space.h): a hollow shell's inside is filled, an open cup's
// cavity seen from above is not (and is when no view looks in), points outside every image are left
// alone, the cameras' JSON round trip, determinism across thread counts, and bad inputs.
#include "surface/unseen_space.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <limits>

#include "capture/plan.h"
#include "datasets/core/error.h"
#include "tests/surface/occupancy_grid.h"
#include "tests/surface/test_views.h"

using namespace pong;
using namespace pong::surface;
using Eigen::Vector3d;

namespace {

constexpr int kN = 41;  // points per axis over [-0.05, 0.05]^3: 2.5 mm

using test_views::ring;
using test_views::view_from;

int64_t count_empty(const ScalarGrid& g) {
  int64_t n = 0;
  for (double v : g.values) n += v <= 0.5;
  return n;
}

}  // namespace

TEST(UnseenSpace, FillsTheInsideOfAHollowShellAndNothingOutsideIt) {
  // A sphere shell between r = 20 and 30 mm whose inside is empty: no ray gets past the shell.
  const auto shell = [](const Vector3d& p) { return p.norm() >= 0.02 && p.norm() <= 0.03; };
  ScalarGrid g = test_grids::occupancy(kN, shell);
  const ScalarGrid before = g;
  int64_t inner = 0;
  for (int64_t p = 0; p < g.num_points(); ++p) {
    const int k = int(p % kN), j = int(p / kN % kN), i = int(p / (kN * kN));
    inner += g.position(i, j, k).norm() < 0.02;
  }
  std::vector<ViewCamera> views = ring(8, 20);
  for (const auto& v : ring(8, -30)) views.push_back(v);  // from below too: the whole shell is seen
  const UnseenFill f = fill_unseen_space(g, 0.5, views, {});
  EXPECT_EQ(f.views, 16);
  EXPECT_EQ(f.empty_points, count_empty(before));
  EXPECT_EQ(f.filled_points, inner);
  EXPECT_EQ(f.fill_value, 1.0);
  for (int64_t p = 0; p < g.num_points(); ++p) {
    const int k = int(p % kN), j = int(p / kN % kN), i = int(p / (kN * kN));
    const double r = g.position(i, j, k).norm();
    if (r < 0.02) EXPECT_EQ(g.values[size_t(p)], 1.0) << "inside, r = " << r;
    else EXPECT_EQ(g.values[size_t(p)], before.values[size_t(p)]) << "r = " << r;  // the shell and the outside stay
  }
}

TEST(UnseenSpace, AnOpenCupIsLeftEmptyWhenAViewLooksInAndFilledWhenNoneDoes) {
  // A cup: walls 5 mm thick around a 30 x 30 mm cavity, floor at z = -20..-15 mm, open at z = 20 mm.
  const auto cup = [](const Vector3d& p) {
    const double a = std::max(std::abs(p.x()), std::abs(p.y()));
    return a <= 0.0201 && p.z() >= -0.0201 && p.z() <= 0.0201 && (a > 0.0151 || p.z() < -0.0149);
  };
  const auto in_cavity = [](const Vector3d& p) {
    return std::max(std::abs(p.x()), std::abs(p.y())) < 0.015 && p.z() > -0.015 && p.z() < 0.02;
  };
  ScalarGrid from_above = test_grids::occupancy(kN, cup), from_sides = from_above;
  const UnseenFill open = fill_unseen_space(from_above, 0.5, ring(12, 75), {});
  // Seen from 75 deg: the cavity's points stay empty, except those the walls hide from every view
  // (a few along the cavity's bottom edges).
  int64_t cavity = 0, cavity_filled = 0;
  for (int64_t p = 0; p < from_above.num_points(); ++p) {
    const int k = int(p % kN), j = int(p / kN % kN), i = int(p / (kN * kN));
    if (!in_cavity(from_above.position(i, j, k))) continue;
    ++cavity;
    cavity_filled += from_above.values[size_t(p)] > 0.5;
  }
  ASSERT_GT(cavity, 1500);
  EXPECT_LT(cavity_filled, cavity / 10) << "filled " << cavity_filled << " of " << cavity;
  // From the side (elevation 0) no ray enters the cavity: all of it is filled but the layer at the
  // rim, whose points lie beside rays that pass just over the wall (the 2 x 2 rule counts them seen).
  const UnseenFill closed = fill_unseen_space(from_sides, 0.5, ring(12, 0), {});
  int64_t deep = 0, deep_filled = 0;
  for (int64_t p = 0; p < from_sides.num_points(); ++p) {
    const int k = int(p % kN), j = int(p / kN % kN), i = int(p / (kN * kN));
    const Vector3d x = from_sides.position(i, j, k);
    if (!in_cavity(x) || x.z() > 0.015) continue;
    ++deep;
    deep_filled += from_sides.values[size_t(p)] == 1.0;
  }
  EXPECT_EQ(deep_filled, deep);
  EXPECT_GE(closed.filled_points, deep);
  EXPECT_GT(open.filled_points, 0);  // from above: the space under the cup, which no view sees
}

TEST(UnseenSpace, PointsOutsideEveryImageAreLeftAlone) {
  // One narrow view straight down the z axis at a small cube: the points under the cube inside its
  // image are filled; the grid's corners, outside that image, stay empty although no ray reaches them.
  ScalarGrid g = test_grids::occupancy(kN, [](const Vector3d& p) { return p.cwiseAbs().maxCoeff() <= 0.0101; });
  const ViewCamera v = view_from(Vector3d(0, 0, 0.3));  // look_at takes +y as image up straight down
  const UnseenFill f = fill_unseen_space(g, 0.5, {v}, {});
  EXPECT_GT(f.filled_points, 0);
  EXPECT_EQ(g.at(20, 20, 2), 1.0);  // under the cube, z = -45 mm
  EXPECT_EQ(g.at(0, 0, 0), 0.0);    // a corner
  EXPECT_EQ(g.at(40, 40, 40), 0.0);
  EXPECT_EQ(g.at(20, 20, 38), 0.0);  // above the cube: seen
}

TEST(UnseenSpace, CamerasRoundTripThroughJsonAndTheFillIsThreadIndependent) {
  const auto shell = [](const Vector3d& p) { return p.norm() >= 0.02 && p.norm() <= 0.03; };
  const std::vector<ViewCamera> views = ring(6, 30);
  const Json j = views_to_json(views);
  const std::vector<ViewCamera> back = views_from_json(JsonReader(j, "surface.json", "cameras"));
  ASSERT_EQ(back.size(), views.size());
  for (size_t i = 0; i < views.size(); ++i) {
    EXPECT_EQ(back[i].width, views[i].width);
    EXPECT_EQ(back[i].fx, views[i].fx);
    EXPECT_EQ(back[i].c2w_cv, views[i].c2w_cv);
  }
  ScalarGrid a = test_grids::occupancy(kN, shell), b = a;
  fill_unseen_space(a, 0.5, views, {});
  tbb::task_arena one(1);
  one.execute([&] { fill_unseen_space(b, 0.5, back, {}); });
  EXPECT_EQ(a.values, b.values);
  // A bad recorded camera is named.
  Json bad = j;
  bad[2]["f"] = {0.0, 10.0};
  try {
    views_from_json(JsonReader(bad, "surface.json", "cameras"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("view 2"), std::string::npos) << e.what();
  }
}

TEST(UnseenSpace, BadInputsAreClearErrorsAndChangeNothing) {
  ScalarGrid g = test_grids::occupancy(kN, [](const Vector3d& p) { return p.norm() <= 0.02; });
  const ScalarGrid before = g;
  const std::vector<ViewCamera> views = ring(4, 30);
  auto expect_refused = [&](const std::vector<ViewCamera>& vs, UnseenFillOptions o, double level, const std::string& what) {
    try {
      fill_unseen_space(g, level, vs, o);
      ADD_FAILURE() << "accepted; expected: " << what;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
    EXPECT_EQ(g.values, before.values);
  };
  UnseenFillOptions o;
  o.depth_stride = 0;
  expect_refused(views, o, 0.5, "depth stride must be >= 1");
  o = {};
  o.margin_voxels = std::numeric_limits<double>::quiet_NaN();
  expect_refused(views, o, 0.5, "margin must be finite");
  expect_refused(views, {}, std::numeric_limits<double>::infinity(), "the level must be finite");
  std::vector<ViewCamera> bad = views;
  bad[1].width = 0;
  expect_refused(bad, {}, 0.5, "view 1: needs a positive image size");
  ScalarGrid nan = g;
  nan.values[7] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(fill_unseen_space(nan, 0.5, views, {}), InputError);
  // Off, or no views: nothing changes.
  o = {};
  o.enabled = false;
  EXPECT_EQ(fill_unseen_space(g, 0.5, views, o).filled_points, 0);
  EXPECT_EQ(fill_unseen_space(g, 0.5, {}, {}).filled_points, 0);
  EXPECT_EQ(g.values, before.values);
}

TEST(UnseenSpace, TheDepthMapStrideGrowsWithTheImage) {
  // A view's depth map has at most max_depth_samples blocks: 200 x 200 keeps the stride of 2, a
  // 1920 x 1080 image gets the smallest stride that fits (so its cost is that of a small image).
  ViewCamera v = view_from(Vector3d(0, 0.3, 0));
  UnseenFillOptions o;
  v.width = v.height = 200;
  EXPECT_EQ(depth_stride_of(v, o), 2);
  v.width = 1920, v.height = 1080;
  const int s = depth_stride_of(v, o);
  const auto blocks = [&](int st) { return int64_t((1920 + st - 1) / st) * ((1080 + st - 1) / st); };
  EXPECT_LE(blocks(s), o.max_depth_samples);
  EXPECT_GT(blocks(s - 1), o.max_depth_samples);
  o.max_depth_samples = 0;
  ScalarGrid g = test_grids::occupancy(kN, [](const Vector3d& p) { return p.norm() <= 0.02; });
  EXPECT_THROW(fill_unseen_space(g, 0.5, {v}, o), InputError);
}
