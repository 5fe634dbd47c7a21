// Initial guesses (grasp/initial_guess.h): the approach directions of a low box under the two
// low_approach settings, determinism for a seed, the support-aware fingertip targets, and bad option
// values (options and the stage config).
#include "grasp/initial_guess.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "datasets/core/error.h"
#include "grasp/synthesis_stage.h"
#include "surface/mesh_sdf_surface.h"
#include "tests/capture/test_meshes.h"

namespace pong::grasp {
namespace {

// A 12 x 8 x 6 cm box on the table (lower than top_down_height_m), 0.5 m in front of the arm.
struct LowBox {
  TriangleMesh mesh = capture::testing::box(Eigen::Vector3d(-0.06, -0.04, 0), Eigen::Vector3d(0.06, 0.04, 0.06));
  surface::MeshSdfSurface surface{mesh, [] {
                                    surface::MeshSdfOptions o;
                                    o.spacing_m = 0.003;
                                    return o;
                                  }()};
  Eigen::Isometry3d T = Eigen::Isometry3d(Eigen::Translation3d(0.5, 0.0, 0.0));
  RobotModel robot = RobotModel::load(default_urdf(), RobotConfig::from_file(default_robot_config()), RobotMode::ArmHand);
};

const LowBox& low_box() {
  static const LowBox b;
  return b;
}

// The palm's approach axis (palm +x, toward the object) of the guesses of seeds 1..n.
std::vector<Eigen::Vector3d> approaches(const InitialGuessOptions& o, int n) {
  const LowBox& b = low_box();
  Kinematics kin(b.robot);
  std::vector<Eigen::Vector3d> a;
  for (int seed = 1; seed <= n; ++seed) {
    Rng rng(static_cast<uint64_t>(seed));
    const InitialGuess g = sample_initial_guess(b.robot, kin, b.surface, object_box(b.mesh), b.T, o, rng);
    if (g.ok) a.push_back(g.palm_world.linear().col(0));
  }
  return a;
}

TEST(InitialGuess, LowObjectsAreApproachedTopDownByDefault) {
  const std::vector<Eigen::Vector3d> a = approaches(InitialGuessOptions{}, 8);
  ASSERT_GE(a.size(), 4u);
  for (const auto& x : a) EXPECT_LE(std::acos(-x.z()), 30 * M_PI / 180 + 1e-9) << x.transpose();
}

TEST(InitialGuess, SidesSamplesTiltedSideApproachesFromAboveTheTable) {
  InitialGuessOptions o;
  o.low_approach = LowApproach::Sides;
  const std::vector<Eigen::Vector3d> a = approaches(o, 12);
  ASSERT_GE(a.size(), 6u);
  int sides = 0;
  for (const auto& x : a) {
    EXPECT_LT(x.z(), 0) << "an approach from below the table: " << x.transpose();
    // 30 deg below horizontal, von Mises noise (kappa 20: ~13 deg rms) around it.
    if (std::abs(x.z()) < std::cos(35 * M_PI / 180)) ++sides;
  }
  EXPECT_GE(sides, 3) << "of " << a.size() << " guesses";
}

TEST(InitialGuess, SidesIsDeterministicForASeed) {
  InitialGuessOptions o;
  o.low_approach = LowApproach::Sides;
  const LowBox& b = low_box();
  Kinematics kin(b.robot);
  Rng r1(5), r2(5);
  const InitialGuess g1 = sample_initial_guess(b.robot, kin, b.surface, object_box(b.mesh), b.T, o, r1);
  const InitialGuess g2 = sample_initial_guess(b.robot, kin, b.surface, object_box(b.mesh), b.T, o, r2);
  ASSERT_EQ(g1.ok, g2.ok);
  if (g1.ok) {
    EXPECT_EQ(g1.q, g2.q);
  }
  EXPECT_EQ(g1.tries, g2.tries);
}

// The inward normals' world z at a guess's contacts (the fingertip sphere's closest surface points).
std::vector<double> contact_normal_z(const InitialGuess& g, const LowBox& b, Kinematics& kin) {
  kin.update(g.q);
  std::vector<double> nz;
  for (int i = 0; i < b.robot.num_fingertips(); ++i) {
    const Eigen::Vector3d c = b.T.inverse() * kin.fingertip_centre(i);
    const Eigen::Vector3d p = b.surface.project(c, 1e-9, 50);
    nz.push_back(-(b.T.linear() * b.surface.gradient(p).normalized()).z());
  }
  return nz;
}

// Top-down starts of the low box put fingertips on its top face (n_z = -1, where the support row has
// a zero gradient); with the support constraint's z_min set, every target is walked down onto a side
// face (n_z ~ 0) before the IK, so the accepted guesses start with every contact within the constraint.
TEST(InitialGuess, SupportTargetsStartEveryContactWithinTheConstraint) {
  const LowBox& b = low_box();
  Kinematics kin(b.robot);
  InitialGuessOptions plain;
  InitialGuessOptions aware;
  aware.support_min_normal_z = -0.23;  // margin 0.45 at mu 0.7
  const double tol = 0.05;             // the IK may leave a tip up to ik_accept_m (1 cm) off its target
  int plain_steep = 0, aware_ok = 0, aware_guesses = 0;
  for (int seed = 1; seed <= 6; ++seed) {
    Rng r1(static_cast<uint64_t>(seed)), r2(static_cast<uint64_t>(seed));
    const InitialGuess g1 = sample_initial_guess(b.robot, kin, b.surface, object_box(b.mesh), b.T, plain, r1);
    const InitialGuess g2 = sample_initial_guess(b.robot, kin, b.surface, object_box(b.mesh), b.T, aware, r2);
    if (g1.ok) {
      const std::vector<double> nz = contact_normal_z(g1, b, kin);
      if (*std::min_element(nz.begin(), nz.end()) < aware.support_min_normal_z) ++plain_steep;
    }
    if (!g2.ok) continue;
    ++aware_guesses;
    const std::vector<double> nz = contact_normal_z(g2, b, kin);
    const double worst = *std::min_element(nz.begin(), nz.end());
    std::fprintf(stderr, "seed %d: worst contact n_z %.3f (plain %s)\n", seed, worst, g1.ok ? "ok" : "none");
    if (worst >= aware.support_min_normal_z - tol) ++aware_ok;
  }
  EXPECT_GE(plain_steep, 3) << "the plain projection's starts are not on the top face: nothing is tested";
  EXPECT_GE(aware_guesses, 4);
  EXPECT_EQ(aware_ok, aware_guesses);
}

TEST(InitialGuess, SupportTargetWalksOverTheTopEdgeOntoTheSide) {
  const LowBox& b = low_box();
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ(), centre(0, 0, 0.03);
  Eigen::Vector3d p, n;
  // Above the top face, towards +x: lands on the +x side face, below the top edge.
  ASSERT_TRUE(support_target(b.surface, Eigen::Vector3d(0.03, 0.0, 0.08), up, centre, -0.13, 0.004, 0.3, p, n));
  EXPECT_NEAR(p.x(), 0.06, 2e-3) << p.transpose();
  EXPECT_LT(p.z(), 0.06 - 2e-3) << p.transpose();
  EXPECT_GT(n.x(), 0.95) << n.transpose();
  // Already beside the +y face: the plain projection.
  ASSERT_TRUE(support_target(b.surface, Eigen::Vector3d(0.0, 0.07, 0.03), up, centre, -0.13, 0.004, 0.3, p, n));
  EXPECT_NEAR(p.y(), 0.04, 2e-3);
  EXPECT_NEAR(p.z(), 0.03, 2e-3);
  // No qualifying point within a too short walk.
  EXPECT_FALSE(support_target(b.surface, Eigen::Vector3d(0.0, 0.0, 0.08), up, centre, -0.13, 0.004, 0.008, p, n));
}

TEST(InitialGuess, BadApproachOptionsAreNamed) {
  EXPECT_THROW(parse_low_approach("sideways"), InputError);
  EXPECT_EQ(parse_low_approach(low_approach_name(LowApproach::Sides)), LowApproach::Sides);
  InitialGuessOptions o;
  o.side_tilt_deg = 90;
  try {
    o.check();
    FAIL() << "side_tilt_deg 90 accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("side_tilt_deg"), std::string::npos) << e.what();
  }
  check_grasp_config(Json{{"initial_guess", {{"low_approach", "sides"}, {"side_tilt_deg", 45}}}});
  auto refused = [](const Json& cfg, const std::string& field) {
    try {
      check_grasp_config(cfg);
      ADD_FAILURE() << cfg.dump() << " accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  refused(Json{{"initial_guess", {{"low_approach", "diagonal"}}}}, "low_approach");
  refused(Json{{"initial_guess", {{"tilt", 10}}}}, "tilt");
  refused(Json{{"initial_guess", {{"side_tilt_deg", -5}}}}, "side_tilt_deg");
  refused(Json{{"initial_guess", 3}}, "initial_guess");
  InitialGuessOptions bad;
  bad.support_slack = 1.5;
  EXPECT_THROW(bad.check(), InputError);
  bad = InitialGuessOptions{};
  bad.support_min_normal_z = std::nan("");
  EXPECT_THROW(bad.check(), InputError);
}

}  // namespace
}  // namespace pong::grasp
