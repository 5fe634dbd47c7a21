// MJCF (MuJoCo XML) for the pickup simulation, generated from the SAME RobotModel the grasp was planned with
// (links, joint origins / axes / limits, primitive collision shapes) plus the URDF's inertials and joint
// damping (urdfdom; RobotModel does not carry them), the object's convex pieces and the table.
//
// What the generated model is (simulation.md's verified settings are the defaults):
//  - The hand only (RobotModel in FreeHand mode): the palm body has a free joint and is held by a weld
//    equality to a mocap body "wrist_target" that follows the commanded wrist path. The arm is not
//    simulated (the FR3 tracks a wrist path far more stiffly than the grasp needs; its trajectory is
//    checked kinematically by trajectory.h). Gravity on the hand is compensated by a constant upward force
//    m g at every hand body's centre of mass (mjData::xfrc_applied, set by simulation.cpp), as FRoGGeR's
//    gravity-compensated arm + hand.
//  - One MuJoCo position actuator per hand joint: tau = kp (ctrl - q), i.e. eq. 15 tau = -K_p (q - q_new)
//    with ctrl = q_new, force limited to the URDF effort (0.7 N m), plus the URDF joint damping.
//  - The object: a free body with one mesh geom per convex piece (vertices inline, MuJoCo collides their
//    convex hulls), mass split over the pieces by volume; inertia from the meshes.
//  - The table: a box whose top is at `table_top_z` (where the object rests).
//  - Contacts: robot-object, robot-table, object-table; no robot self-contacts (the grasp synthesis checked
//    them; the P control keeps the fingers near q_new).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <string>
#include <vector>

#include "datasets/core/json_io.h"
#include "datasets/core/mesh.h"
#include "grasp/robot_model.h"

namespace pong::execute {

struct SimModelOptions {
  double timestep_s = 0.001;
  double friction = 0.7;          // sliding (FRoGGeR)
  double torsional_friction = 0.005, rolling_friction = 0.0001;  // condim 4 uses the torsional one
  int condim = 4;
  double solref_timeconst_s = 0.004, solref_dampratio = 1.0;
  double impratio = 10;
  bool elliptic_cone = true;
  bool multiccd = true;           // several contacts per convex pair (simulation.md: 5 instead of 1)
  double kp_hand = 3.0;           // N m / rad, every hand joint (eq. 15 K_p) unless kp_per_joint is set
  std::vector<double> kp_per_joint;  // optional, one per hand joint (config order)
  double extra_damping = 0.0;     // N m s / rad added to the URDF damping of every hand joint
  double armature = 0.001;        // kg m^2 per hand joint (rotor inertia; keeps the light finger links stable at 1 ms)
  double weld_timeconst_s = 0.01; // wrist weld stiffness (solref time constant)
  Eigen::Vector3d table_size_m{1.0, 2.0, 0.1};
  int nconmax = 500, njmax = 2000;  // MuJoCo 2.2 sizes its arena ~ njmax^2: 8000 costs 0.5 GB per model
  void check() const;  // InputError naming the field
  Json to_json() const;
};

struct SimScene {
  const grasp::RobotModel* hand = nullptr;  // FreeHand mode
  std::filesystem::path urdf;               // the URDF `hand` was loaded from (inertials, damping)
  Eigen::Isometry3d palm_world = Eigen::Isometry3d::Identity();
  Eigen::VectorXd q_hand;                   // initial hand joint values (joint_names() order)
  std::vector<TriangleMesh> pieces;         // object frame
  Eigen::Isometry3d T_world_object = Eigen::Isometry3d::Identity();
  double object_mass_kg = 0.1;
  Eigen::Vector2d table_centre_xy{0, 0};
  double table_top_z = 0;
};

// The MJCF text. Names: bodies = link names, joints = URDF joint names, actuators "act_<joint>", object body
// "object" with geoms "piece_<i>", table geom "table", mocap body "wrist_target". Throws InputError for a
// non-FreeHand model, a q_hand of the wrong size, a mass <= 0 or no pieces; IoError if the URDF is unreadable.
std::string make_mjcf(const SimScene& scene, const SimModelOptions& options);

}  // namespace pong::execute
