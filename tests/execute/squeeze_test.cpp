// The balanced squeeze (execute/squeeze.h): the per-finger depths against hand-computed cases, the
// uniform mode's eq. 14 unchanged, the options' round trip through sim.json settings, bad inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <unistd.h>

#include "datasets/core/error.h"
#include "execute/grasp_input.h"
#include "execute/simulation.h"
#include "execute/squeeze.h"
#include "test_grasps.h"

namespace fs = std::filesystem;
using namespace pong::execute;

namespace {

double vertical(const std::vector<Eigen::Vector3d>& n, const std::vector<double>& k, const std::vector<double>& d) {
  double g = 0;
  for (size_t i = 0; i < n.size(); ++i) g += k[i] * d[i] * n[i].z();
  return g;
}

}  // namespace

TEST(ExecuteBalancedSqueeze, AlreadyUpwardNetPushKeepsEq14) {
  // Two side contacts and one from below: the uniform squeeze pushes up already.
  const std::vector<Eigen::Vector3d> n = {{1, 0, 0}, {-1, 0, 0}, Eigen::Vector3d(0, 0.6, 0.8)};
  bool balanced = false;
  const std::vector<double> d = balanced_depths(n, {1, 1, 1}, SqueezeSpec{}, &balanced);
  EXPECT_TRUE(balanced);
  for (double x : d) EXPECT_DOUBLE_EQ(x, 0.01);
}

TEST(ExecuteBalancedSqueeze, DownwardContactIsSqueezedLessUntilTheNetPushIsLevel) {
  // Contact 0 presses down at 45 deg, contact 1 lifts at 30 deg, contact 2 is level; equal stiffness.
  const double s = std::sqrt(0.5);
  const std::vector<Eigen::Vector3d> n = {{s, 0, -s}, Eigen::Vector3d(-std::cos(M_PI / 6), 0, 0.5), {0, 1, 0}};
  const std::vector<double> k = {1, 1, 1};
  bool balanced = false;
  const std::vector<double> d = balanced_depths(n, k, SqueezeSpec{}, &balanced);
  EXPECT_TRUE(balanced);
  EXPECT_NEAR(vertical(n, k, d), 0, 1e-12);
  // KKT by hand (no bound active): d = d0 + lambda n_z with sum n_z d = 0 ->
  // lambda = -d0 (n_z0 + n_z1) / (n_z0^2 + n_z1^2) = -0.01 (0.5 - 0.7071) / 0.75.
  const double lambda = -0.01 * (0.5 - s) / 0.75;
  EXPECT_NEAR(d[0], 0.01 - lambda * s, 1e-9);
  EXPECT_NEAR(d[1], 0.01 + lambda * 0.5, 1e-9);
  EXPECT_DOUBLE_EQ(d[2], 0.01);  // a level contact keeps eq. 14
}

TEST(ExecuteBalancedSqueeze, StiffnessWeightsTheBalanceAndBoundsHold) {
  // Opposite normals, the downward finger 4x stiffer: it is squeezed less than the other, in the bounds.
  const double s = std::sqrt(0.5);
  const std::vector<Eigen::Vector3d> n = {{s, 0, -s}, {-s, 0, s}};
  const std::vector<double> k = {4, 1};
  SqueezeSpec spec;
  bool balanced = false;
  const std::vector<double> d = balanced_depths(n, k, spec, &balanced);
  EXPECT_TRUE(balanced);
  EXPECT_GE(vertical(n, k, d), -1e-12);
  for (double x : d) {
    EXPECT_GE(x, spec.min_fraction * spec.depth_m - 1e-15);
    EXPECT_LE(x, spec.max_fraction * spec.depth_m + 1e-15);
  }
  EXPECT_LT(d[0], d[1]);
}

TEST(ExecuteBalancedSqueeze, TopEdgeGraspCannotBeBalancedAndSaysSo) {
  // Every inward normal points down (a grasp on the top edges): the least downward squeeze is used.
  const std::vector<Eigen::Vector3d> n = {Eigen::Vector3d(0.8, 0, -0.6), Eigen::Vector3d(-0.8, 0, -0.6)};
  SqueezeSpec spec;
  bool balanced = true;
  const std::vector<double> d = balanced_depths(n, {1, 1}, spec, &balanced);
  EXPECT_FALSE(balanced);
  for (double x : d) EXPECT_NEAR(x, spec.min_fraction * spec.depth_m, 1e-15);
}

TEST(ExecuteBalancedSqueeze, BadInputsAreRefused) {
  const std::vector<Eigen::Vector3d> n = {{1, 0, 0}, {-1, 0, 0}};
  EXPECT_THROW(balanced_depths(n, {1}, SqueezeSpec{}), pong::InputError);
  EXPECT_THROW(balanced_depths(n, {1, 0}, SqueezeSpec{}), pong::InputError);
  EXPECT_THROW(balanced_depths({Eigen::Vector3d(NAN, 0, 0), {-1, 0, 0}}, {1, 1}, SqueezeSpec{}), pong::InputError);
  SqueezeSpec bad;
  bad.min_fraction = 1.5;
  EXPECT_THROW(balanced_depths(n, {1, 1}, bad), pong::InputError);
  EXPECT_THROW(parse_squeeze_mode("gentle"), pong::InputError);
  EXPECT_THROW(PickupOptions::from_json(pong::Json{{"squeeze_mode", "gentle"}}), pong::InputError);
  EXPECT_THROW(PickupOptions::from_json(pong::Json{{"squeeze_mode", 1}}), pong::InputError);
  PickupOptions o;
  o.squeeze_max_fraction = 0.5;
  EXPECT_THROW(o.check(), pong::InputError);
}

TEST(ExecuteBalancedSqueeze, ModeRoundTripsThroughTheSettings) {
  PickupOptions o;
  o.squeeze_mode = SqueezeMode::Balanced;
  o.squeeze_min_fraction = 0.1;
  const PickupOptions back = PickupOptions::from_json(o.to_json());
  EXPECT_EQ(back.squeeze_mode, SqueezeMode::Balanced);
  EXPECT_DOUBLE_EQ(back.squeeze_min_fraction, 0.1);
  EXPECT_EQ(o.to_json()["squeeze_mode"], "balanced");
}

TEST(ExecuteBalancedSqueeze, SphereGraspTargetsFollowTheDepths) {
  // The test grasp from above a sphere: fingertips on the upper half, so the uniform push is downward and
  // the balanced one is level (or the least downward within the bounds); each target moves d_i along n_i.
  const fs::path dir = fs::temp_directory_path() / ("pong_squeeze_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const auto tg = test_support::make_sphere_grasp(dir);
  const GraspsFile f = read_grasps_file(tg.grasps_json);
  std::unique_ptr<pong::grasp::RobotModel> h0, h1;
  SqueezeSpec spec;
  const PreparedGrasp u = prepare_grasp(f, f.grasps[0], load_convex_pieces(tg.hulls), tg.mass_kg, spec, h0);
  spec.mode = SqueezeMode::Balanced;
  const PreparedGrasp b = prepare_grasp(f, f.grasps[0], load_convex_pieces(tg.hulls), tg.mass_kg, spec, h1);
  ASSERT_EQ(b.squeeze.depths_m.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    EXPECT_DOUBLE_EQ(u.squeeze.depths_m[i], 0.01);
    EXPECT_GT(u.squeeze.stiffness_rel[i], 0);
    EXPECT_NEAR((b.squeeze.tip_targets_world[i] - b.squeeze.tip_centres_world[i]).norm(), b.squeeze.depths_m[i], 1e-12);
  }
  EXPECT_GE(b.squeeze.net_force_rel.z(), std::min(0.0, u.squeeze.net_force_rel.z()) - 1e-12);
  if (b.squeeze.balanced) {
    EXPECT_GE(b.squeeze.net_force_rel.z(), -1e-9);
  }
  fs::remove_all(dir);
}
