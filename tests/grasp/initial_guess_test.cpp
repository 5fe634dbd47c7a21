// Initial guesses (grasp/initial_guess.h): the approach directions of a low box under the two
// low_approach settings, determinism for a seed, and bad option values (options and the stage config).
#include "grasp/initial_guess.h"

#include <gtest/gtest.h>

#include <cmath>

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
}

}  // namespace
}  // namespace pong::grasp
