// The pickup simulation: MJCF from the RobotModel, eq. 14 targets, a holding grasp, a no-contact grasp,
// determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "datasets/core/error.h"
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
  // Grip diagnostics against statics: at the end of the hold (object at rest in the hand) the table carries
  // nothing and the hand's net contact force holds the weight; just before the lift the table and the hand
  // share it (table normal + hand z = m g).
  const double mg = tg.mass_kg * 9.81;
  ASSERT_EQ(r.table_normal_force_N.size(), r.t_s.size());
  ASSERT_EQ(r.hand_force_on_object_N.size(), r.t_s.size());
  EXPECT_EQ(r.table_normal_force_N.back(), 0.0);
  EXPECT_NEAR(r.hand_force_on_object_N.back().z(), mg, 0.05 * mg);
  EXPECT_LT(r.hand_force_on_object_N.back().head<2>().norm(), 0.05 * mg);
  size_t il = 0;
  while (il + 1 < r.t_s.size() && r.t_s[il + 1] <= o.squeeze_duration_s - 0.02) ++il;
  EXPECT_NEAR(r.table_normal_force_N[il] + r.hand_force_on_object_N[il].z(), mg, 0.05 * mg);
  ASSERT_EQ(r.tip_normal_force_N[il].size(), 4u);
  for (double f : r.tip_normal_force_N[il]) EXPECT_GT(f, 0.0);  // all four tips press before the lift
  // Eq. 15 at kp = 3 stays under the Allegro's 0.7 N m on this light grasp.
  for (size_t k = 0; k < r.max_hand_torque_Nm.size(); ++k) EXPECT_LE(r.max_hand_torque_Nm[k], r.hand_torque_limit_Nm[k] + 1e-9);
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
  // The generated model too (the 240-vertex sphere piece is simplified to <= 128 vertices: same text).
  ASSERT_GT(l->prepared.scene.pieces[0].num_vertices(), o.model.max_piece_vertices);
  EXPECT_EQ(pickup_mjcf(l->prepared.scene, o), pickup_mjcf(l->prepared.scene, o));
  o.seed = 4;  // another seed, other perturbation phases: another object trajectory
  const PickupResult c = simulate_pickup(l->prepared.scene, o);
  EXPECT_NE(a.to_json()["object_trajectory"].dump(), c.to_json()["object_trajectory"].dump());
}

namespace {
// A dense convex piece: a Fibonacci sphere of n points (radius r) squashed along z, as a hull.
pong::TriangleMesh dense_piece(int n, double r) {
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n, rho = std::sqrt(1 - z * z), phi = i * M_PI * (3 - std::sqrt(5.0));
    pts.emplace_back(r * rho * std::cos(phi), r * rho * std::sin(phi), 0.6 * r * z);
  }
  pts.emplace_back(0.0, 0.0, 0.8 * r);  // a cone tip: a vertex that must stay inside the simplification
  pong::TriangleMesh m;
  m.vertices.resize(static_cast<Eigen::Index>(pts.size()), 3);
  for (size_t i = 0; i < pts.size(); ++i) m.vertices.row(static_cast<Eigen::Index>(i)) = pts[i].transpose();
  m.faces.resize(0, 3);  // bounding_hull takes the hull of the vertices
  return m;
}

// Largest offset of `points` outside the face planes of the closed convex mesh `hull` (<= 0: inside).
double max_outside(const pong::TriangleMesh& hull, const pong::TriangleMesh& points) {
  double worst = -1;
  for (Eigen::Index f = 0; f < hull.num_faces(); ++f) {
    const Eigen::Vector3d a = hull.vertices.row(hull.faces(f, 0)).transpose(), b = hull.vertices.row(hull.faces(f, 1)).transpose(),
                          c = hull.vertices.row(hull.faces(f, 2)).transpose();
    const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
    for (Eigen::Index v = 0; v < points.num_vertices(); ++v) worst = std::max(worst, n.dot(points.vertices.row(v).transpose() - a));
  }
  return worst;
}
}  // namespace

TEST(ExecuteMjcf, BoundingHullContainsThePieceWithFewerVertices) {
  const pong::TriangleMesh piece = dense_piece(2000, 0.03);
  for (int cap : {24, 64, 128}) {
    double excess = -1;
    const pong::TriangleMesh s = bounding_hull(piece, cap, 0.0005, &excess);
    EXPECT_LE(s.num_vertices(), cap);
    EXPECT_GE(s.num_vertices(), 8);
    EXPECT_LE(max_outside(s, piece), 1e-9) << "cap " << cap;  // every piece vertex inside the simplification
    EXPECT_GE(excess, 0);
    // The reported excess, recomputed independently: the simplification's vertices against the hull's planes.
    const pong::TriangleMesh hull = bounding_hull(piece, 0, 0);
    EXPECT_NEAR(max_outside(hull, s), excess, 1e-9) << "cap " << cap;
  }
  // More vertices allowed: a tighter fit.
  double e64 = 0, e128 = 0;
  bounding_hull(piece, 64, 0.0, &e64);
  bounding_hull(piece, 128, 0.0, &e128);
  EXPECT_LT(e128, e64);
  EXPECT_LT(e128, 0.002);  // under 2 mm on a 3 cm piece
  // Under the cap: the piece's own hull, unchanged.
  const pong::TriangleMesh small = dense_piece(60, 0.03);
  const pong::TriangleMesh small_hull = bounding_hull(small, 0, 0), kept = bounding_hull(small, 128, 0.0005);
  ASSERT_LE(small_hull.num_vertices(), 61);
  EXPECT_TRUE(kept.vertices == small_hull.vertices);
  // Deterministic.
  const pong::TriangleMesh a = bounding_hull(piece, 64, 0.0005), b = bounding_hull(piece, 64, 0.0005);
  EXPECT_TRUE(a.vertices == b.vertices);
}

TEST(ExecuteMjcf, BoundingHullRejectsFlatPiecesAndBadCaps) {
  pong::TriangleMesh flat;
  flat.vertices.resize(40, 3);
  for (int i = 0; i < 40; ++i) flat.vertices.row(i) << std::cos(i * 0.3) * 0.01 * i, std::sin(i * 0.3) * 0.01, 0.0;
  flat.faces.resize(0, 3);
  EXPECT_THROW(bounding_hull(flat, 24, 0.0005), pong::NumericalError);
  SimModelOptions o;
  o.max_piece_vertices = 12;  // below the 24 of the starting polytope
  EXPECT_THROW(o.check(), pong::InputError);
  o.max_piece_vertices = 0;  // off
  EXPECT_NO_THROW(o.check());
  o.piece_tolerance_m = -1;
  EXPECT_THROW(o.check(), pong::InputError);
}

// ---- arm + hand mode ---------------------------------------------------------------------------------------

namespace {
std::unique_ptr<Loaded> load_arm(const test_support::TestGrasp& tg, SimRobot robot = SimRobot::Auto) {
  auto l = std::make_unique<Loaded>();
  l->file = read_grasps_file(tg.grasps_json);
  l->prepared = prepare_grasp(l->file, grasp_by_rank(l->file, 0), load_convex_pieces(tg.hulls), tg.mass_kg, 0.01, l->hand, robot);
  return l;
}
}  // namespace

TEST(ExecuteMjcf, ArmModeHasTheFixedArmAndItsActuatorsFirst) {
  const auto tg = test_support::make_arm_sphere_grasp(temp_dir("arm_mjcf"));
  const auto l = load_arm(tg);
  ASSERT_EQ(l->hand->mode(), pong::grasp::RobotMode::ArmHand);
  const auto info = inspect_mjcf(pickup_mjcf(l->prepared.scene, PickupOptions{}));
  const auto& names = l->hand->joint_names();  // fr3_joint1..7, then the 16 hand joints
  ASSERT_EQ(info.joints.size(), names.size() + 1);  // + the object's free joint; no free palm
  EXPECT_EQ(info.joints[0], "object_free");
  for (size_t k = 0; k < names.size(); ++k) {
    EXPECT_EQ(info.joints[k + 1], names[k]);
    EXPECT_EQ(info.actuators[k], "act_" + names[k]);
  }
  EXPECT_EQ(info.actuators[0], "act_fr3_joint1");
  EXPECT_EQ(info.nq, 7 + static_cast<int>(names.size()));
  EXPECT_EQ(l->prepared.scene.q_arm_star.size(), 7);
  EXPECT_EQ(l->prepared.scene.q_hand_star.size(), 16);
  // The same grasp as a hand-only simulation when asked.
  const auto h = load_arm(tg, SimRobot::Hand);
  EXPECT_EQ(h->hand->mode(), pong::grasp::RobotMode::FreeHand);
  EXPECT_TRUE(h->prepared.scene.q_hand_new.isApprox(l->prepared.scene.q_hand_new, 1e-12));
}

TEST(ExecuteSimulation, ArmSphereGraspHoldsAndTheWristTracksThePath) {
  const auto tg = test_support::make_arm_sphere_grasp(temp_dir("arm_hold"));
  const auto l = load_arm(tg);
  PickupOptions o;
  o.perturb = true;
  o.seed = 5;
  o.hold_duration_s = 0.5;
  const PickupResult r = simulate_pickup(l->prepared.scene, o);
  std::printf("arm hold: %s %s (wrist max %.2f mm / %.3f deg, rms %.2f mm; %.1fx real time wall)\n",
              r.success ? "success" : r.reason.c_str(), r.detail.c_str(), 1e3 * r.max_wrist_position_error_m,
              r.max_wrist_angle_error_deg, 1e3 * r.rms_wrist_position_error_m, r.simulated_s / r.wall_s);
  EXPECT_EQ(r.robot, "arm_hand");
  EXPECT_TRUE(r.success) << r.reason << ": " << r.detail;
  EXPECT_NEAR(r.simulated_s, o.total_duration_s(), 1e-6);
  ASSERT_FALSE(r.position_m.empty());
  EXPECT_GT(r.position_m.back().z() - r.position_m.front().z(), 0.8 * o.lift_height_m);
  // The arm's joint servos follow the shaken wrist path (peak 7.4 m/s^2) within a centimetre and a degree
  // (measured 4.5 mm / 0.5 deg; the force-limited impedance without the feed-forward lagged 5 cm / 11 deg).
  EXPECT_LT(r.max_wrist_position_error_m, 0.01);
  EXPECT_LT(r.max_wrist_angle_error_deg, 1.0);
  EXPECT_GT(r.max_wrist_position_error_m, 0.0);
  // Grip diagnostics: the fingertips press on the object while it is carried.
  ASSERT_EQ(r.tip_normal_force_N.size(), r.t_s.size());
  double carried = 0;
  for (double f : r.tip_normal_force_N.back()) carried += f;
  EXPECT_GT(carried, 0.5);
  // Same grasp + seed: the same result (and the same recorded wrist errors).
  EXPECT_EQ(r.to_json().dump(), simulate_pickup(l->prepared.scene, o).to_json().dump());
}

TEST(ExecuteSimulation, ArmModeBadInputs) {
  // A free_hand grasp has no arm configuration.
  const auto free = test_support::make_sphere_grasp(temp_dir("arm_bad"));
  EXPECT_THROW(load_arm(free, SimRobot::ArmHand), pong::InputError);
  EXPECT_THROW(parse_sim_robot("arm"), pong::InputError);
  EXPECT_THROW(PickupOptions::from_json(pong::Json{{"robot", 3}}), pong::InputError);
  EXPECT_EQ(PickupOptions::from_json(pong::Json{{"robot", "hand"}}).robot, SimRobot::Hand);
  // Arm gains: one per arm joint, positive; damping >= 0.
  const auto tg = test_support::make_arm_sphere_grasp(temp_dir("arm_bad_gains"));
  const auto l = load_arm(tg);
  PickupOptions o;
  o.model.kp_arm = {600, 600, 600};
  o.model.kd_arm = {50, 50, 50};
  EXPECT_THROW(pickup_mjcf(l->prepared.scene, o), pong::InputError);
  EXPECT_THROW(PickupOptions::from_json(pong::Json{{"model", {{"kp_arm", {600, 600, 600, 600, 250, 150, -1}}}}}), pong::InputError);
  EXPECT_THROW(PickupOptions::from_json(pong::Json{{"model", {{"kd_arm", "stiff"}}}}), pong::InputError);
  PickupScene s = l->prepared.scene;
  s.q_arm_star.resize(3);
  EXPECT_THROW(simulate_pickup(s, PickupOptions{}), pong::InputError);
}

// The contact trace (record_trace, README Execute "Session 8"): off by default; when on, consistent with the
// grip fields it refines and with the sphere's geometry.
TEST(ExecuteSimulation, ContactTraceMatchesTheGripAndTheSphere) {
  const auto tg = test_support::make_sphere_grasp(temp_dir("trace"));
  const auto l = load(tg);
  PickupOptions o;
  o.hold_duration_s = 0.3;
  const PickupResult plain = simulate_pickup(l->prepared.scene, o);
  EXPECT_TRUE(plain.trace.empty());
  EXPECT_TRUE(plain.to_json()["trace"].is_null());
  o.record_trace = true;
  EXPECT_TRUE(o.to_json()["record_trace"].get<bool>());
  EXPECT_TRUE(PickupOptions::from_json(pong::Json{{"record_trace", true}}).record_trace);
  EXPECT_THROW(PickupOptions::from_json(pong::Json{{"record_trace", 1}}), pong::InputError);
  const PickupResult r = simulate_pickup(l->prepared.scene, o);
  // The trace does not change the simulation.
  EXPECT_EQ(r.to_json()["object_trajectory"].dump(), plain.to_json()["object_trajectory"].dump());
  const auto& tr = r.trace;
  ASSERT_EQ(tr.object_in_palm_m.size(), r.t_s.size());
  ASSERT_EQ(tr.tip_force_world_N.size(), r.t_s.size());
  const Eigen::Vector3d centre_object = l->prepared.scene.T_world_object.inverse() * tg.centre_world;
  int checked = 0;
  double min_dot = 1;
  for (size_t i = 0; i < r.t_s.size(); ++i) {
    ASSERT_EQ(tr.tip_force_world_N[i].size(), 4u);
    ASSERT_EQ(tr.hand_joint_error_rad[i].size(), r.hand_joint_names.size());
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int k = 0; k < 4; ++k) {
      sum += tr.tip_force_world_N[i][k];
      if (tr.tip_piece[i][k] < 0) {
        EXPECT_EQ(r.tip_normal_force_N[i][k], 0.0);
        EXPECT_FALSE(tr.tip_contact_object_m[i][k].allFinite());
        EXPECT_EQ(tr.tip_penetration_m[i][k], 0.0);
        continue;
      }
      ASSERT_GT(r.tip_normal_force_N[i][k], 0.0);
      EXPECT_EQ(tr.tip_piece[i][k], 0);  // one piece
      // The contact lies on the sphere (within the soft-contact penetration and the hull's facets) and its
      // normal points into it, towards the centre: within the angle of a facet of the simulated polytope
      // (the 240-vertex sphere hull cut to <= 128 vertices: facets span up to ~30 deg, so a facet normal is
      // up to ~15 deg from the radial direction at a point of it; measured 15.5 deg).
      const Eigen::Vector3d p = tr.tip_contact_object_m[i][k], n = tr.tip_normal_object[i][k];
      EXPECT_NEAR((p - centre_object).norm(), tg.radius_m, 2.5e-3);
      EXPECT_NEAR(n.norm(), 1.0, 1e-9);
      EXPECT_GT(n.dot((centre_object - p).normalized()), std::cos(20.0 * M_PI / 180.0));
      // Not the outward normal (a sign error would give ~ -1).
      min_dot = std::min(min_dot, n.dot((centre_object - p).normalized()));
      // The tip's force on the object has the recorded normal force along that normal (its largest contact).
      EXPECT_GE(tr.tip_force_world_N[i][k].norm(), 0.99 * r.tip_normal_force_N[i][k] - 1e-9);
      EXPECT_GT(tr.tip_penetration_m[i][k], -1e-4);  // touching (MuJoCo's contacts start at dist <= 0)
      EXPECT_LT(tr.tip_penetration_m[i][k], 2e-3);   // soft contact: sub-mm under a few N
      EXPECT_GE(tr.tip_friction_use[i][k], 0.0);
      EXPECT_LE(tr.tip_friction_use[i][k], 1.0 + 1e-6);  // inside the friction cone
      ++checked;
    }
    // No other hand contact on the sphere: the tips' forces are the hand's net force.
    if (r.other_normal_force_N[i] == 0.0) {
      EXPECT_LT((sum - r.hand_force_on_object_N[i]).norm(), 1e-6);
    }
    // The tip frames agree with the slip field after the lift.
    if (r.t_s[i] > o.squeeze_duration_s + 0.011) {
      const size_t il = static_cast<size_t>(std::lround(o.squeeze_duration_s * o.record_rate_hz));
      for (int k = 0; k < 4; ++k)
        EXPECT_NEAR((tr.tip_in_object_m[i][k] - tr.tip_in_object_m[il][k]).norm(), r.tip_slip_m[i][k], 2e-4);
    }
  }
  EXPECT_GT(checked, 100);
  std::printf("trace: %d tip contacts, largest normal deviation from radial %.1f deg\n", checked,
              std::acos(std::min(1.0, min_dot)) * 180.0 / M_PI);
  // At the end of the hold the object is carried: its pose in the palm moved by less than 1 cm.
  EXPECT_LT((tr.object_in_palm_m.back() - tr.object_in_palm_m.front()).norm(), 0.01);
  EXPECT_LT(tr.wrist_angle_error_deg.back(), 5.0);
}
