// The pick trajectory for FR3 + Allegro (RobotMode::ArmHand, 23 joints in RobotModel order):
//   home -> pre-grasp (fingers open, palm backed off along the approach) -> approach -> close -> squeeze -> lift.
//
//  - home: RobotModel::home() (config home pose). "Open" hand: the config preshape.
//  - pre-grasp: the palm at the grasp pose moved back `backoff_m` along the approach direction a (unit, from the
//    palm origin to the object's pieces' centroid), reached by arm IK (6-D damped least squares on the palm pose,
//    arm joints only, started at q*).
//  - home -> pre-grasp: OMPL 1.5 RRTConnect in the 7 arm joints (hand held open; the hand first opens at home),
//    validity = grasp/collision.h distances (robot vs object pieces, table, itself) > 0 with the per-link margins;
//    the path is shortcut-simplified by OMPL and re-checked densely.
//  - approach: joint-space line from the pre-grasp to the grasp arm configuration, hand open. The approach
//    direction (to the centroid, else the palm's x axis) and the open hand (the preshape; else q* with the
//    tips backed 2 or 4 cm out along their contact normals, extrapolating q* - q_new; else halfway from q* to
//    the preshape) are the first candidates whose approach and close motions pass the phase rules below;
//    the hand takes that shape at the pre-grasp, after the transit.
//  - close: the hand from open to q*; squeeze: q* -> q_new (eq. 14 + IK, squeeze.h); arm still.
//  - lift: joint-space line from q_new's arm to the arm IK of the palm `lift_m` higher (hand at q_new); the
//    largest deviation of the palm from the vertical line is reported.
// Time parameterisation (own, documented): every segment is a joint-space straight line traversed with a
// rest-to-rest trapezoidal profile s(t), all joints synchronised, as fast as the scaled limits allow
// (|qdot_j| <= velocity_scale * v_j, |qddot_j| <= a_j): time-optimal per segment, stopping at each waypoint
// (no blending). v_j from the URDF (robot.md); a_j: FR3 accelerations from Franka's published limits
// (15, 7.5, 10, 12.5, 15, 20, 20 rad/s^2; robot.md lists none) and hand_acceleration for the Allegro.
// Check (independent of the planner, check_trajectory): every sample within the joint limits, velocity and
// acceleration within the limits (1e-9 relative slack), and collision rules per phase:
//   transit (home -> pre-grasp): all distances > 0 with margins;
//   approach: no penetration (raw signed distance >= -tolerance) of any body with the object and the table;
//   close / squeeze / lift: fingers may touch the object; arm bodies and the palm must not penetrate it,
//   no body the table, and no self-penetration, except finger-finger pairs during squeeze and lift: the
//   squeeze set-points q_new lie 1 cm inside the object and are never reached (the object stops the tips).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "datasets/core/json_io.h"
#include "datasets/core/mesh.h"
#include "grasp/robot_model.h"

namespace pong::execute {

enum class TrajectoryPhase { Home, Transit, Approach, Close, Squeeze, Lift };
const char* phase_name(TrajectoryPhase p);

struct TrajectoryOptions {
  double backoff_m = 0.10;
  double lift_m = 0.20;
  double velocity_scale = 0.4;  // of the URDF velocity limits (the PONG authors used 0.4)
  std::vector<double> arm_acceleration{15, 7.5, 10, 12.5, 15, 20, 20};  // rad/s^2
  double hand_acceleration = 20;  // rad/s^2 (assumption: the Allegro driver publishes none)
  double rate_hz = 100;           // samples of the exported trajectory
  double planning_time_s = 5;     // RRTConnect budget
  double check_resolution_rad = 0.01;  // validity checks along motions (max joint step)
  double penetration_tolerance_m = 1e-4;
  uint64_t seed = 1;              // OMPL's global seed (set once per process, on first use)
  void check() const;
  Json to_json() const;
};

struct TrajectorySample {
  double t = 0;
  Eigen::VectorXd q, qd, qdd;
  TrajectoryPhase phase = TrajectoryPhase::Home;
};

struct PickTrajectory {
  std::vector<std::string> joint_names;  // RobotModel order
  std::vector<Eigen::VectorXd> waypoints;
  std::vector<TrajectoryPhase> waypoint_phase;  // phase of the segment ending at each waypoint
  std::vector<TrajectorySample> samples;        // at rate_hz, plus the end point
  double duration_s = 0;
  double planning_s = 0;
  double lift_line_deviation_m = 0;
  int planner_waypoints = 0;
  // The approach taken (see above): "centroid" or "palm_x", the open hand (the fraction of the way from
  // q* to the preshape, or minus the backing-out distance in cm), and whether its approach and close motions passed the phase rules when planned.
  std::string approach_direction;
  double approach_open_fraction = 1.0;
  bool approach_checked = false;
};

struct TrajectoryCheck {
  bool ok = true;
  std::vector<std::string> violations;  // first few, one line each
  double min_transit_distance_m = 0, min_table_distance_m = 0, max_velocity_ratio = 0, max_acceleration_ratio = 0;
  Json to_json() const;
};

// Plans the pick for an ArmHand model. q_star / q_new are 23-long (q_new = q* with the squeeze hand joints).
// pieces in the object frame, placed by T_world_object; the table is FRoGGeR's (collision.h default).
// Throws InputError for a FreeHand model or bad sizes, NumericalError when the arm IK or RRTConnect fails
// ("trajectory: no collision-free path from home to the pre-grasp in 5 s").
PickTrajectory plan_pick(const grasp::RobotModel& model, const Eigen::VectorXd& q_star, const Eigen::VectorXd& q_new,
                         const std::vector<TriangleMesh>& pieces, const Eigen::Isometry3d& T_world_object,
                         const TrajectoryOptions& options = {});

// The independent check described above.
TrajectoryCheck check_trajectory(const grasp::RobotModel& model, const PickTrajectory& traj,
                                 const std::vector<TriangleMesh>& pieces, const Eigen::Isometry3d& T_world_object,
                                 const TrajectoryOptions& options = {});

// Arm IK for a palm pose (world): 6-D Levenberg-Marquardt on the arm joints from q0 (hand joints kept), clamped
// to the limits. Throws NumericalError when the pose is not reached to 0.1 mm / 1 mrad.
Eigen::VectorXd arm_ik_to_palm(const grasp::RobotModel& model, const Eigen::VectorXd& q0, const Eigen::Isometry3d& palm_world);

// Samples a waypoint path with the rest-to-rest trapezoidal profiles (used by plan_pick; exposed for tests).
void parameterise(const grasp::RobotModel& model, PickTrajectory& traj, const TrajectoryOptions& options);

}  // namespace pong::execute
