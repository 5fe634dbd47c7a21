#include "test_grasps.h"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "datasets/core/json_io.h"
#include "datasets/mesh_io.h"
#include "execute/squeeze.h"
#include "execute/trajectory.h"
#include "grasp/kinematics.h"
#include "grasp/robot_model.h"
#include "surface/convex_decomposition.h"

namespace pong::execute::test_support {

TestGrasp make_sphere_grasp(const std::filesystem::path& dir, double R, double mass_kg, const Eigen::Vector3d& offset,
                            int num_pieces) {
  namespace fs = std::filesystem;
  using grasp::RobotModel;
  const fs::path urdf = grasp::default_urdf(), config = grasp::default_robot_config();
  const RobotModel hand = RobotModel::load(urdf, grasp::RobotConfig::from_file(config), grasp::RobotMode::FreeHand);
  grasp::Kinematics kin(hand);
  const double r = hand.fingertip_radius();
  const int nf = hand.num_fingertips();

  // Palm at the identity: put the sphere in front of the palm (+x, the side the fingers flex to) where the
  // preshape's fingertips surround it, then close the fingertips onto it by IK (re-projected targets).
  Eigen::VectorXd q = hand.preshape();
  kin.update(q);
  // The object centre halfway between the fingers' mean tip and the (opposing) thumb tip.
  Eigen::Vector3d fingers = Eigen::Vector3d::Zero();
  for (int f = 0; f + 1 < nf; ++f) fingers += kin.fingertip_centre(f) / (nf - 1);
  const Eigen::Vector3d C = 0.5 * (fingers + kin.fingertip_centre(nf - 1));
  for (int outer = 0; outer < 30; ++outer) {
    kin.update(q);
    std::vector<Eigen::Vector3d> targets;
    for (int f = 0; f < nf; ++f) targets.push_back(C + (R + r) * (kin.fingertip_centre(f) - C).normalized());
    q = fingertip_ik(hand, q, targets).q;
  }
  kin.update(q);

  // World: the sphere rests on the table (z = 0) at the origin; the hand above it (palm-to-sphere direction
  // pointing down).
  const Eigen::Vector3d u = C.normalized();
  const Eigen::Matrix3d Rwp = Eigen::Quaterniond::FromTwoVectors(u, -Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d centre(0, 0, R);
  Eigen::Isometry3d palm = Eigen::Isometry3d::Identity();
  palm.linear() = Rwp;
  palm.translation() = centre - Rwp * C;
  Eigen::VectorXd qw = q;
  qw.head<6>() = grasp::free_palm_coordinates(hand, palm);
  kin.update(qw);

  // The object: a sphere hull in the object frame (origin at its lowest point, z up).
  std::vector<Eigen::Vector3d> pts;
  const int n = 240;
  for (int i = 0; i < n; ++i) {  // Fibonacci sphere
    const double z = 1.0 - 2.0 * (i + 0.5) / n, rho = std::sqrt(1 - z * z), phi = i * std::numbers::pi * (3 - std::sqrt(5.0));
    pts.push_back(Eigen::Vector3d(R * rho * std::cos(phi), R * rho * std::sin(phi), R + R * z));
  }
  TestGrasp tg;
  tg.hulls = dir / "hulls";
  fs::remove_all(tg.hulls);
  fs::create_directories(tg.hulls);
  if (num_pieces == 1) {
    datasets::write_obj(surface::convex_hull(pts).mesh, tg.hulls / "hull_00.obj");
  } else if (num_pieces == 16) {
    // Sector k of 8 around the vertical axis, upper or lower half: its sphere points plus the axis points.
    const double tw = 2 * std::numbers::pi / 8;
    for (int piece = 0; piece < 16; ++piece) {
      const int k = piece % 8;
      const bool upper = piece >= 8;
      std::vector<Eigen::Vector3d> sp{Eigen::Vector3d(0, 0, R), Eigen::Vector3d(0, 0, upper ? 2 * R : 0)};
      for (int s = 0; s <= 6; ++s)
        for (int e = 0; e <= 6; ++e) {
          const double az = tw * (k + s / 6.0), el = (upper ? 1 : -1) * (std::numbers::pi / 2) * e / 6.0;
          sp.push_back(Eigen::Vector3d(R * std::cos(el) * std::cos(az), R * std::cos(el) * std::sin(az), R + R * std::sin(el)));
        }
      char name[32];
      std::snprintf(name, sizeof name, "hull_%02d.obj", piece);
      datasets::write_obj(surface::convex_hull(sp).mesh, tg.hulls / name);
    }
  } else {
    throw std::invalid_argument("make_sphere_grasp: pieces must be 1 or 16");
  }
  tg.radius_m = R;
  tg.mass_kg = mass_kg;
  tg.centre_world = centre + offset;

  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.block<3, 1>(0, 3) = offset;
  Json contacts = Json::array(), tips = Json::array();
  const char* names[] = {"index", "middle", "ring", "thumb"};
  for (int f = 0; f < nf; ++f) {
    const Eigen::Vector3d c = kin.fingertip_centre(f), dirn = (c - centre).normalized();
    const Eigen::Vector3d p = Eigen::Vector3d(0, 0, R) + R * dirn;  // object frame
    contacts.push_back({{"finger", names[f]}, {"point_m", {p.x(), p.y(), p.z()}}, {"normal", {-dirn.x(), -dirn.y(), -dirn.z()}}});
    tips.push_back({c.x(), c.y(), c.z()});
  }
  Json names_j = hand.joint_names();
  Json g = {{"format", "pong.grasps"},
            {"version", 1},
            {"robot", {{"urdf", urdf.string()}, {"config", config.string()}, {"mode", "free_hand"}, {"joint_names", names_j}}},
            {"object", {{"source", "test sphere"}, {"T_world_object", to_json(Eigen::MatrixXd(T))}, {"hulls", "hulls"}}},
            {"objective", "pong"},
            {"grasps", {{{"rank", 0}, {"feasible", true}, {"q", to_json_vector(qw)}, {"L_fc", 0.1}, {"contacts", contacts},
                         {"fingertip_centres_world_m", tips}, {"seed", 7}}}}};
  tg.grasps_json = dir / "grasps.json";
  write_json_atomic(tg.grasps_json, g);
  return tg;
}

TestGrasp make_arm_sphere_grasp(const std::filesystem::path& dir, double x, double R, double mass_kg) {
  namespace fs = std::filesystem;
  // The FreeHand grasp gives the palm pose relative to the sphere and the hand joints.
  const TestGrasp free = make_sphere_grasp(dir / "free_hand", R, mass_kg);
  const JsonReader fj = JsonReader::from_file(free.grasps_json);
  const Eigen::VectorXd qf = fj.at("grasps").items()[0].at("q").vector();
  const fs::path urdf = grasp::default_urdf(), config = grasp::default_robot_config();
  const auto cfg = grasp::RobotConfig::from_file(config);
  const grasp::RobotModel hand = grasp::RobotModel::load(urdf, cfg, grasp::RobotMode::FreeHand);
  const grasp::RobotModel arm = grasp::RobotModel::load(urdf, cfg, grasp::RobotMode::ArmHand);
  grasp::Kinematics hk(hand);
  hk.update(qf);
  const Eigen::Isometry3d palm_free = hk.palm_pose();  // sphere centre at (0, 0, R)
  const Eigen::Vector3d centre(x, 0, R);
  Eigen::VectorXd q = arm.home();
  for (int k = 0; k < hand.num_joints(); ++k) q[arm.joint_index(hand.joint_names()[k])] = qf[6 + k];
  bool found = false;
  for (int yaw = 0; yaw < 12 && !found; ++yaw) {
    const Eigen::Matrix3d Rz = Eigen::AngleAxisd(yaw * std::numbers::pi / 6, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    Eigen::Isometry3d palm = Eigen::Isometry3d::Identity();
    palm.linear() = Rz * palm_free.linear();
    palm.translation() = centre + Rz * (palm_free.translation() - Eigen::Vector3d(0, 0, R));
    try {
      q = arm_ik_to_palm(arm, q, palm);
      found = true;
    } catch (const std::exception&) {
    }
  }
  if (!found) throw std::runtime_error("make_arm_sphere_grasp: the arm reaches no rotation of the hand pose");
  grasp::Kinematics kin(arm);
  kin.update(q);
  TestGrasp tg = free;
  tg.centre_world = centre;
  fs::create_directories(dir / "hulls");
  fs::copy_file(free.hulls / "hull_00.obj", dir / "hulls" / "hull_00.obj", fs::copy_options::overwrite_existing);
  tg.hulls = dir / "hulls";
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T(0, 3) = x;
  Json contacts = Json::array(), tips = Json::array();
  const char* names[] = {"index", "middle", "ring", "thumb"};
  for (int f = 0; f < arm.num_fingertips(); ++f) {
    const Eigen::Vector3d c = kin.fingertip_centre(f), d = (c - centre).normalized();
    const Eigen::Vector3d p = Eigen::Vector3d(0, 0, R) + R * d;
    contacts.push_back({{"finger", names[f]}, {"point_m", {p.x(), p.y(), p.z()}}, {"normal", {-d.x(), -d.y(), -d.z()}}});
    tips.push_back({c.x(), c.y(), c.z()});
  }
  Json g = {{"format", "pong.grasps"},
            {"version", 1},
            {"robot", {{"urdf", urdf.string()}, {"config", config.string()}, {"mode", "arm_hand"}, {"joint_names", arm.joint_names()}}},
            {"object", {{"source", "test sphere"}, {"T_world_object", to_json(Eigen::MatrixXd(T))}, {"hulls", "hulls"}}},
            {"objective", "pong"},
            {"grasps", {{{"rank", 0}, {"feasible", true}, {"q", to_json_vector(q)}, {"L_fc", 0.1}, {"contacts", contacts},
                         {"fingertip_centres_world_m", tips}, {"seed", 7}}}}};
  tg.grasps_json = dir / "grasps.json";
  write_json_atomic(tg.grasps_json, g);
  return tg;
}

}  // namespace pong::execute::test_support
