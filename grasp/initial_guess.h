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
//      With the support constraint (synthesis_problem.h SupportOptions; synthesize() sets
//      `support_min_normal_z`), a target whose world-frame inward normal has n_z below z_min + slack
//      (a tip projected onto a top face or a steep top edge) is moved down the surface first
//      (support_target below), so that SLSQP starts where the constraint already holds: on a flat top
//      face n_z = -1 has a zero gradient, and from there SLSQP had no direction towards the side faces
//      (the constrained solves' failures of issue 7's profile, README "Session 7").
// Deterministic for a given Rng state.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <limits>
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
  // Support-aware targets (step 4). Not a config field: synthesize() copies z_min of an enabled
  // support constraint here (-infinity: off). Targets need n_z >= min(z_min + slack, max(z_min, 0))
  // (a side face, n_z = 0, qualifies whenever the constraint admits it).
  double support_min_normal_z = -std::numeric_limits<double>::infinity();
  bool support_targets = true;      // false: the plain projection even then (bench --no-support-guess)
  double support_slack = 0.1;       // dimensionless (n_z): keeps the start off the constraint's boundary
  double support_step_m = 0.004;    // step of the walk down the surface
  void check() const;
};

// A surface point near the fingertip centre c (object frame) whose inward normal n (= -grad s / |grad s|)
// has up . n >= min_up, `up` the world's +z in the object frame. The projection of c when it qualifies;
// otherwise the query point moves from c diagonally down and away from the vertical axis through `axis_point`
// (the box centre), c + t (h - up) / sqrt(2), h the horizontal unit direction from the axis to c, in
// steps of `step_m` up to `max_path_m`, projected onto the surface at each step; the second of two
// consecutive qualifying projections is returned (the first may sit on a rounded edge, where n turns
// fast). On a box the walk goes over the nearest top edge onto the side face. Returns false when no
// point qualifies along the path (or a projection fails).
bool support_target(const surface::ImplicitSurface& surface, const Eigen::Vector3d& c, const Eigen::Vector3d& up,
                    const Eigen::Vector3d& axis_point, double min_up, double step_m, double max_path_m,
                    Eigen::Vector3d& point, Eigen::Vector3d& outward_normal);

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
