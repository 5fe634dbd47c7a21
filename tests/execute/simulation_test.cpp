// The pickup simulation: MJCF from the RobotModel, eq. 14 targets, a holding grasp, a no-contact grasp,
// determinism.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "execute/grasp_input.h"
#include "execute/simulation.h"
#include "test_grasps.h"

namespace fs = std::filesystem;
using namespace pong::execute;

namespace {

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("pong_execute_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

struct Loaded {
  GraspsFile file;
  std::unique_ptr<pong::grasp::RobotModel> hand;
  PreparedGrasp prepared;
};

std::unique_ptr<Loaded> load(const test_support::TestGrasp& tg, double depth = 0.01) {
  auto l = std::make_unique<Loaded>();
  l->file = read_grasps_file(tg.grasps_json);
  l->prepared = prepare_grasp(l->file, grasp_by_rank(l->file, 0), load_convex_pieces(tg.hulls), tg.mass_kg, depth, l->hand);
  return l;
}

}  // namespace

TEST(ExecuteMjcf, JointsAndActuatorsFollowTheRobotModel) {
  const auto tg = test_support::make_sphere_grasp(temp_dir("mjcf"));
  const auto l = load(tg);
  const auto info = inspect_mjcf(pickup_mjcf(l->prepared.scene, PickupOptions{}));
  const auto& names = l->hand->joint_names();
  ASSERT_EQ(info.joints.size(), names.size() + 2);  // + the object's and the palm's free joints
  EXPECT_EQ(info.joints[0], "object_free");
  EXPECT_EQ(info.joints[1], "palm_free");
  for (size_t k = 0; k < names.size(); ++k) {
    EXPECT_EQ(info.joints[k + 2], names[k]);
    EXPECT_EQ(info.actuators[k], "act_" + names[k]);
  }
  EXPECT_EQ(info.nq, 7 + 7 + static_cast<int>(names.size()));
  EXPECT_NEAR(info.object_mass_kg, tg.mass_kg, 1e-9);
  // Every RobotModel shape is a geom: + the table and one object piece.
  EXPECT_EQ(info.ngeom, static_cast<int>(l->hand->shapes().size()) + 2);
}

TEST(ExecuteSqueeze, Eq14TargetsLandInsideTheObject) {
  const auto tg = test_support::make_sphere_grasp(temp_dir("eq14"));
  const auto l = load(tg);
  const SqueezeTargets& s = l->prepared.squeeze;
  const Eigen::Vector3d centre(0, 0, tg.radius_m);  // object frame
  for (int f = 0; f < 4; ++f) {
    const double d = (s.contact_targets_object[f] - centre).norm() - tg.radius_m;
    EXPECT_NEAR(d, -0.01, 2e-3) << "finger " << f;  // 1 cm inside (the hull's facets are within 0.2 mm)
    EXPECT_NEAR((s.tip_targets_world[f] - s.tip_centres_world[f]).norm(), 0.01, 1e-12);
    // The IK moves every fingertip toward its target.
    EXPECT_LT(s.ik.residual_m[f], 0.01) << "finger " << f;
  }
}

TEST(ExecuteSimulation, SphereGraspHoldsWithoutPerturbation) {
  const auto tg = test_support::make_sphere_grasp(temp_dir("hold"));
  const auto l = load(tg);
  PickupOptions o;
  const PickupResult r = simulate_pickup(l->prepared.scene, o);
  std::printf("hold: %s %s (contacts at lift %d, sim %.2f s in %.2f s wall)\n", r.success ? "success" : r.reason.c_str(),
              r.detail.c_str(), r.hand_object_contacts_at_lift, r.simulated_s, r.wall_s);
  EXPECT_TRUE(r.success) << r.reason << ": " << r.detail;
  EXPECT_GT(r.hand_object_contacts_at_lift, 0);
  EXPECT_NEAR(r.simulated_s, o.total_duration_s(), 1e-6);
  // The object went up with the hand.
  ASSERT_FALSE(r.position_m.empty());
  EXPECT_GT(r.position_m.back().z() - r.position_m.front().z(), 0.8 * o.lift_height_m);
}

TEST(ExecuteSimulation, GraspWithoutContactFailsByPosition) {
  const auto tg = test_support::make_sphere_grasp(temp_dir("nocontact"), 0.035, 0.1, Eigen::Vector3d(0.15, 0, 0));
  const auto l = load(tg);
  const PickupResult r = simulate_pickup(l->prepared.scene, PickupOptions{});
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.reason, "object_position");
  EXPECT_EQ(r.hand_object_contacts_at_lift, 0);
  // The lift is a cosine profile: the commanded wrist is 7.5 cm up well before the end of the lift.
  EXPECT_GT(r.failure_time_s, PickupOptions{}.squeeze_duration_s);
  EXPECT_LT(r.failure_time_s, PickupOptions{}.squeeze_duration_s + PickupOptions{}.lift_duration_s);
}

TEST(ExecuteSimulation, SameGraspAndSeedGiveTheSameResult) {
  const auto tg = test_support::make_sphere_grasp(temp_dir("determinism"));
  const auto l = load(tg);
  PickupOptions o;
  o.perturb = true;
  o.seed = 3;
  o.hold_duration_s = 0.5;
  const PickupResult a = simulate_pickup(l->prepared.scene, o), b = simulate_pickup(l->prepared.scene, o);
  EXPECT_EQ(a.to_json().dump(), b.to_json().dump());
  o.seed = 4;  // another seed, other perturbation phases: another object trajectory
  const PickupResult c = simulate_pickup(l->prepared.scene, o);
  EXPECT_NE(a.to_json()["object_trajectory"].dump(), c.to_json()["object_trajectory"].dump());
}
