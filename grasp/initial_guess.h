// Initial guesses for grasp synthesis: FRoGGeR's bounding-box heuristic (pong-math.md), then inverse
// kinematics of the fingertips onto the surface.
//
//   1. The object's upright oriented bounding box (object_box): the object rests on the table (z up),
//      so the box keeps z vertical and takes x, y from the principal axes of the footprint.
//   2. An approach direction a (the palm normal, palm +x, pointing at the object): objects lower than
//      `top_down_height_m` are grasped top-down (a = -z; FRoGGeR's heuristic with a table,
//      `low_approach` "top_down"); taller ones from one of the box's four sides or the top, with
//      probability proportional to the area of the box face the palm looks at (FRoGGeR samples the box
//      axes by side length). `low_approach` "sides" (ours) samples low objects like tall ones, the side
//      approaches tilted `side_tilt_deg` below horizontal (the palm above the table): top-down grasps of
//      low boxes land on the top edges, whose inward normals point down, and the PONG paper's hardware
//      overhead grasps failed where side grasps succeeded (Sec. IV-D). Random in-plane roll of the
//      fingers (palm +z) about a, von Mises noise (concentration `kappa`) on a, the noisy a kept within
//      `top_down_cone_deg` of vertical for top-down grasps.
//   3. The palm placed so the box centre sits `standoff_m` (5 cm, FRoGGeR) beyond the box face along a
//      and `finger_offset_m` along the fingers (between thumb and fingers), hand at the preshape.
//   4. Fingertip targets: each preshape fingertip centre projected onto the surface and pushed out by
//      the fingertip radius; IK (grasp/ik.h) from the preshape, the arm first brought to the palm pose
//      by pose IK (RobotMode::ArmHand). Accepted when every tip is within `ik_accept_m` of its target
//      and the configuration is above the table; otherwise resampled, up to `max_tries` times.
// Deterministic for a given Rng state.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

#include "datasets/core/mesh.h"
#include "datasets/core/random.h"
#include "grasp/kinematics.h"
#include "grasp/robot_model.h"
#include "surface/implicit_surface.h"

namespace pong::grasp {

// Upright oriented bounding box in the object frame: centre, axes (columns; axis 2 = +z), half extents.
struct ObjectBox {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
  Eigen::Vector3d half = Eigen::Vector3d::Zero();
};
// Throws InputError for an empty mesh.
ObjectBox object_box(const TriangleMesh& mesh);

// How objects lower than top_down_height_m are approached (step 2 above).
enum class LowApproach { TopDown, Sides };
const char* low_approach_name(LowApproach a);           // "top_down", "sides"
LowApproach parse_low_approach(const std::string& name);  // InputError naming the value

struct InitialGuessOptions {
  double standoff_m = 0.05;
  double finger_offset_m = 0.06;
  double top_down_height_m = 0.10;
  double top_down_cone_deg = 30;
  LowApproach low_approach = LowApproach::TopDown;
  double side_tilt_deg = 30;  // "sides" for low objects: the side approaches' angle below horizontal
  double kappa = 20;          // von Mises concentration of the approach noise (FRoGGeR)
  double ik_accept_m = 0.01;  // fingertip IK residual accepted as a start (SLSQP closes the rest)
  int max_tries = 40;
  void check() const;
};

struct InitialGuess {
  bool ok = false;
  Eigen::VectorXd q;
  Eigen::Isometry3d palm_world = Eigen::Isometry3d::Identity();
  int tries = 0;
  double ik_residual_m = 0;
  std::string reason;  // why no guess was found
};

// T_world_object places the object (and its box) in the world. The surface is in the object frame.
InitialGuess sample_initial_guess(const RobotModel& robot, Kinematics& kin, const surface::ImplicitSurface& surface,
                                  const ObjectBox& box, const Eigen::Isometry3d& T_world_object,
                                  const InitialGuessOptions& options, Rng& rng);

// Arm IK for a palm pose (RobotMode::ArmHand): damped least squares on the 6-D pose error over the arm
// joints, hand joints fixed at q0's values. Returns the configuration and whether position and angle
// errors are below 1 mm and 0.01 rad. FreeHand: sets the palm coordinates exactly.
bool solve_palm_ik(const RobotModel& robot, Kinematics& kin, const Eigen::Isometry3d& palm_world,
                   Eigen::VectorXd& q, int max_iterations = 200);

}  // namespace pong::grasp
