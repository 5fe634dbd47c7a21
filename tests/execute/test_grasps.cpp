#include "test_grasps.h"

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "datasets/core/json_io.h"
#include "datasets/mesh_io.h"
#include "execute/squeeze.h"
#include "grasp/kinematics.h"
#include "grasp/robot_model.h"
#include "surface/convex_decomposition.h"

namespace pong::execute::test_support {

TestGrasp make_sphere_grasp(const std::filesystem::path& dir, double R, double mass_kg, const Eigen::Vector3d& offset) {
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
  const surface::ConvexPiece piece = surface::convex_hull(pts);
  TestGrasp tg;
  tg.hulls = dir / "hulls";
  fs::create_directories(tg.hulls);
  datasets::write_obj(piece.mesh, tg.hulls / "hull_00.obj");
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

}  // namespace pong::execute::test_support
