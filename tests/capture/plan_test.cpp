#include "capture/plan.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "datasets/core/error.h"

namespace pong::capture {
namespace {

TEST(Plan, ViewsLookAtTheTargetFromTheRadius) {
  PlanOptions o;
  o.views = 64;
  o.radius_m = 0.3;
  o.target = {0.01, -0.02, 0.05};
  const Plan p = make_plan(o);
  ASSERT_EQ(p.views.size(), 64u);
  for (const auto& v : p.views) {
    const Eigen::Matrix3d R = v.c2w_gl.block<3, 3>(0, 0);
    EXPECT_NEAR((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 0, 1e-12);
    EXPECT_NEAR(R.determinant(), 1, 1e-12);
    const Eigen::Vector3d eye = v.c2w_gl.block<3, 1>(0, 3);
    EXPECT_NEAR((eye - o.target).norm(), 0.3, 1e-12);
    // OpenGL cameras look down -z: the target is straight ahead.
    EXPECT_NEAR((-R.col(2) - (o.target - eye).normalized()).norm(), 0, 1e-12);
    // Image "up" has a positive world-z component (no upside-down views).
    EXPECT_GT(R.col(1).z(), 0);
    // Elevation matches the ring's.
    EXPECT_NEAR(std::asin((eye - o.target).z() / 0.3), v.elevation_rad, 1e-12);
  }
}

TEST(Plan, ViewsAreSpreadOverRingsByCircumference) {
  PlanOptions o;
  o.views = 40;
  o.elevations_deg = {0, 60};
  const Plan p = make_plan(o);
  int low = 0, high = 0;
  for (const auto& v : p.views) (v.ring == 0 ? low : high)++;
  EXPECT_EQ(low + high, 40);
  EXPECT_EQ(low, 27);  // cos 0 : cos 60 = 2 : 1 -> 26.67 : 13.33, largest remainder
  EXPECT_EQ(high, 13);
}

TEST(Plan, TopViewAndRoundTrip) {
  PlanOptions o;
  o.views = 9;
  o.elevations_deg = {20};
  o.top_view = true;
  const Plan p = make_plan(o);
  ASSERT_EQ(p.views.size(), 9u);
  EXPECT_EQ(p.views.back().ring, -1);
  EXPECT_NEAR(p.views.back().c2w_gl(2, 2), 1.0, 1e-12);  // camera +z (backwards) is world up
  const auto file = std::filesystem::temp_directory_path() / ("pong_plan_" + std::to_string(::getpid()) + ".json");
  write_plan(p, file);
  const Plan q = read_plan(file);
  ASSERT_EQ(q.views.size(), p.views.size());
  for (size_t i = 0; i < p.views.size(); ++i) {
    EXPECT_EQ(q.views[i].name, p.views[i].name);
    EXPECT_NEAR((q.views[i].c2w_gl - p.views[i].c2w_gl).norm(), 0, 1e-12);
  }
  EXPECT_EQ(q.intrinsics, p.intrinsics);
  std::filesystem::remove(file);
}

TEST(Plan, BadOptionsNameTheOption) {
  PlanOptions o;
  o.elevations_deg = {-10, 30};
  try {
    make_plan(o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("elevations_deg"), std::string::npos) << e.what();
  }
  o = PlanOptions{};
  o.views = 2;
  EXPECT_THROW(make_plan(o), InputError);
  o = PlanOptions{};
  o.radius_m = 0;
  EXPECT_THROW(make_plan(o), InputError);
  o = PlanOptions{};
  o.vertical_fov_deg = 0;
  EXPECT_THROW(make_plan(o), InputError);
}

TEST(Plan, FitRadiusFillsTheImage) {
  PlanOptions o;
  const double r = fit_radius(0.05, o, 0.7);
  // The sphere's angular radius at that distance spans 0.7 of half the image.
  const Intrinsics k = plan_intrinsics(o);
  const double half_px = k.fy * std::tan(std::asin(0.05 / r));
  EXPECT_NEAR(half_px, 0.35 * o.height, 1e-9);
}

}  // namespace
}  // namespace pong::capture
