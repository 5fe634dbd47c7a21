// MJCF (MuJoCo XML) for the pickup simulation, generated from the SAME RobotModel the grasp was planned with
// (links, joint origins / axes / limits, primitive collision shapes) plus the URDF's inertials and joint
// damping (urdfdom; RobotModel does not carry them), the object's convex pieces and the table.
//
// What the generated model is (simulation.md's verified settings are the defaults), in one of two modes chosen
// by the RobotModel's mode:
//  - hand only (RobotMode::FreeHand): the palm body has a free joint and is held by a weld equality to a
//    mocap body "wrist_target" that follows the commanded wrist path. The arm is not simulated (its
//    trajectory is checked kinematically by trajectory.h).
//  - arm + hand (RobotMode::ArmHand): every link of the same RobotModel from fr3_link0 (fixed at the world
//    origin = the grasp file's world frame) to the fingertips. The 7 arm joints are position actuators
//    tau = kp_arm (ctrl - q) with the joint damping kd_arm (MuJoCo integrates joint damping implicitly, so
//    stiff D terms stay stable at 1 ms) and the rotor armature arm_armature: Franka's joint impedance control
//    (franka_ros joint_impedance_example_controller gains). simulation.cpp turns the commanded wrist path
//    into the joint targets (differential IK per control step). The links in config.table_excluded_links
//    (the arm base) collide with nothing.
//  In both modes gravity on the robot is compensated by a constant upward force m g at every moving robot
//  body's centre of mass (mjData::xfrc_applied, set by simulation.cpp), as FRoGGeR's gravity-compensated
//  arm + hand (Franka's controller compensates gravity too).
//  - One MuJoCo position actuator per hand joint: tau = kp (ctrl - q), i.e. eq. 15 tau = -K_p (q - q_new)
//    with ctrl = q_new, force limited to the URDF effort (0.7 N m), plus the URDF joint damping.
//  - The object: a free body with one mesh geom per convex piece (vertices inline, MuJoCo collides their
//    convex hulls), mass split over the pieces by volume; inertia from the meshes.
//  - The table: a plane (or box) whose top is at `table_top_z` (where the object rests).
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
  double weld_timeconst_s = 0.01; // wrist weld stiffness (solref time constant; hand-only mode)
  // Arm + hand mode: Franka joint impedance per arm joint (franka_ros joint_impedance_example_controller:
  // k_gains 600 600 600 600 250 150 50 N m/rad, d_gains 50 50 50 20 20 20 10 N m s/rad) and the reflected
  // rotor inertia (0.1 kg m^2, MuJoCo Menagerie's panda). Not force limited in MuJoCo (the actuator's share
  // includes the velocity feed-forward that cancels the damping); simulation.cpp records the peak motor
  // torque kp (q_d - q) + kd (qd_d - qd) + feed-forward against the URDF effort (87 / 12 N m).
  std::vector<double> kp_arm{600, 600, 600, 600, 250, 150, 50};
  std::vector<double> kd_arm{50, 50, 50, 20, 20, 20, 10};
  double arm_armature = 0.1;
  Eigen::Vector3d table_size_m{1.0, 2.0, 0.1};
  // The table as a plane geom at the table top instead of a box of table_size_m. Same contact surface
  // wherever the object and hand are above the table's footprint (they are: the object rests at its centre
  // and the wrist moves <= 0.25 m); a box is "large" for MuJoCo's bounding-sphere broadphase (radius ~1.1 m),
  // so every hand geom and every object piece went through a box narrowphase (libccd MPR for the pieces)
  // at every step, while plane contacts are closed-form (plane-box, plane-sphere) or one support query
  // (plane-mesh).
  bool table_plane = true;
  // Object pieces with more hull vertices than this are replaced by a simplified polytope that CONTAINS the
  // piece's hull (bounding_hull below). MuJoCo 2.2's mesh support function hill-climbs the hull's vertex
  // graph, so every libccd support query costs ~ the path length x vertex degree: decomposition pieces of
  // the dataset objects have 500-3600 hull vertices. 0 = never simplify, else >= 24.
  int max_piece_vertices = 128;
  double piece_tolerance_m = 0.0005;  // stop adding facets once no vertex is more than this outside the hull
  int nconmax = 500, njmax = 2000;  // MuJoCo 2.2 sizes its arena ~ njmax^2: 8000 costs 0.5 GB per model
  void check() const;  // InputError naming the field
  Json to_json() const;
  // Reads to_json's keys (and the short aliases listed in mjcf.cpp) over `base`; InputError naming the key
  // for a wrong type or an unknown key. Range checks are check()'s.
  static SimModelOptions from_json(const Json& j, SimModelOptions base);
};

struct SimScene {
  const grasp::RobotModel* hand = nullptr;  // FreeHand: the hand only; ArmHand: FR3 + hand (see above)
  std::filesystem::path urdf;               // the URDF `hand` was loaded from (inertials, damping)
  Eigen::Isometry3d palm_world = Eigen::Isometry3d::Identity();
  Eigen::VectorXd q_hand;                   // initial hand joint values (joint_names() order, hand joints)
  Eigen::VectorXd q_arm;                    // ArmHand: initial arm joint values (joint_names() order, arm joints)
  std::vector<TriangleMesh> pieces;         // object frame
  Eigen::Isometry3d T_world_object = Eigen::Isometry3d::Identity();
  double object_mass_kg = 0.1;
  Eigen::Vector2d table_centre_xy{0, 0};
  double table_top_z = 0;
};

// A convex polytope that contains `piece`'s convex hull, with at most max_vertices vertices (when the hull
// has more): the intersection of a subset of the hull's own facet half-spaces (plus the support planes of 14
// fixed directions, so that it is bounded from the start), grown greedily by the facet plane that cuts off
// the vertex farthest outside the hull, until that vertex is within tolerance_m of the hull's facet planes
// or one more facet would exceed max_vertices. Flat faces of the piece stay exact; the polytope only grows
// outward (never cuts into the piece). `excess_m` receives the final largest facet-plane offset of a
// vertex (a lower bound of its distance to the hull, equal to it on the hull's faces). Deterministic.
// Throws NumericalError for a degenerate (flat) piece.
TriangleMesh bounding_hull(const TriangleMesh& piece, int max_vertices, double tolerance_m, double* excess_m = nullptr);

// The object's centre of mass in the pieces' frame as the MJCF gives it: the object's mass split over the
// pieces by volume, each piece uniform. InputError if the pieces enclose no volume.
Eigen::Vector3d pieces_centre_of_mass(const std::vector<TriangleMesh>& pieces);

// The MJCF text. Names: bodies = link names, joints = URDF joint names, actuators "act_<joint>" (arm joints
// first in ArmHand mode), object body "object" with geoms "piece_<i>", table geom "table", mocap body
// "wrist_target" (hand-only mode). Throws InputError for a q_hand / q_arm of the wrong size, arm gains of the
// wrong count, a mass <= 0 or no pieces; IoError if the URDF is unreadable.
std::string make_mjcf(const SimScene& scene, const SimModelOptions& options);

}  // namespace pong::execute
