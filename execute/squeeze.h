// The squeeze of the paper's execution protocol (Sec. IV-C):
//  - eq. 14, with this project's sign convention (s < 0 inside, so -grad s / |grad s| = the inward unit
//    normal nbar): each fingertip target is moved `depth` (1 cm) into the object,
//        x_new = x - depth * grad s / |grad s| = x + depth * nbar_inward;
//    applied to the fingertip-sphere centre (the contact point moves by the same vector);
//  - q_new by inverse kinematics of all fingertips at once, moving only the hand joints (the palm / arm stay
//    at q*): damped least squares (Levenberg-Marquardt style), joint limits enforced by clamping;
//  - q_new is the set-point of the joint P control of eq. 15, tau = -K_p (q - q_new).
//  - `balanced` (ours, an option; `uniform` is eq. 14): per-finger depths d_i instead of one depth, so that
//    the squeeze does not press the object into the table. Spring model of eq. 15: a fingertip held d_i
//    short of its set-point along the inward normal n_i pushes with about k_i d_i n_i, where
//    k_i = K_p / (n_i^T J_i J_i^T n_i) is the P control's stiffness along n_i (J_i: the tip's hand-joint
//    Jacobian; K_p is common to the joints, so it cancels below). The depths are the ones closest to the
//    uniform d0 (least squares) whose net force has no downward part,
//        min sum_i (d_i - d0)^2   s.t.   sum_i k_i d_i n_iz >= 0,   lo <= d_i <= hi,
//    solved exactly: d_i = clip(d0 + lambda k_i n_iz, lo, hi) with the smallest lambda >= 0 that meets the
//    constraint (bisection; the constraint is monotone in lambda). When even lambda -> infinity does not
//    (every contact's normal points down, e.g. a grasp on the top edges), the depths of that limit are used
//    (the least downward squeeze within the bounds) and `balanced` is false.
//  - `holding` (ours, an option): the fingertip forces are chosen first, as the grip that carries the
//    object's weight with no moment about its centre of mass and the largest friction reserve at eq. 14's
//    total normal force (sum_i K_p k_i d0; holding_forces.h, an LP); each set-point is then displaced by
//    the P control's compliance times its force, dx_i = J_i J_i^T f_i / K_p (J_i: the tip's hand-joint
//    Jacobian), so a blocked fingertip pushes with f_i, tangential part included. `depths_m` records
//    n_i . dx_i. If the LP has no solution the uniform depths are used and `holding.solved` is false.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <string>
#include <vector>

#include "execute/grasp_input.h"
#include "execute/holding_forces.h"
#include "grasp/robot_model.h"

namespace pong::execute {

struct FingertipIkOptions {
  int max_iterations = 200;
  double tolerance_m = 1e-5;   // stop when every fingertip is this close to its target
  double damping = 1e-4;       // lambda^2 of the damped least-squares step (m^2 per rad^2)
  double max_step_rad = 0.2;   // per joint per iteration
};

struct FingertipIkResult {
  Eigen::VectorXd q;
  std::vector<double> residual_m;  // per fingertip, |target - centre| at q
  int iterations = 0;
  bool converged = false;
};

// Moves the hand joints of q0 so that the fingertip-sphere centres (config order) reach `targets_world`
// (one per fingertip; world frame of the model's mode). Throws InputError for a wrong target count or
// non-finite q0 / targets.
FingertipIkResult fingertip_ik(const grasp::RobotModel& model, const Eigen::VectorXd& q0,
                               const std::vector<Eigen::Vector3d>& targets_world, const FingertipIkOptions& options = {});

enum class SqueezeMode { Uniform, Balanced, Holding };
const char* squeeze_mode_name(SqueezeMode m);            // "uniform", "balanced", "holding"
SqueezeMode parse_squeeze_mode(const std::string& name);  // InputError naming the value

struct SqueezeSpec {
  double depth_m = 0.01;            // d0 (eq. 14)
  SqueezeMode mode = SqueezeMode::Uniform;
  double min_fraction = 0.25;       // balanced: lo = min_fraction d0
  double max_fraction = 2.0;        // balanced: hi = max_fraction d0
  // holding: the P control's gain (N m / rad, eq. 15's K_p), the contacts' friction, the object's mass and
  // centre of mass (world; the simulation's: the pieces' volume-weighted centroid).
  double kp = 3.0;
  double mu = 0.7;
  double mass_kg = 0;
  Eigen::Vector3d com_world = Eigen::Vector3d::Constant(std::nan(""));
  // holding: the hand accelerations the grip is planned to withstand too (half-widths of a box, world axes,
  // m/s^2; holding_forces.h's shake-robust LP, with the fingertips' stiffnesses K_p (J_i J_i^T)^-1). Zero: static.
  Eigen::Vector3d accel_box_m_s2 = Eigen::Vector3d::Zero();
  // holding: the planned forces may use at most this fraction of each hand joint's URDF effort (the rest is
  // the P control's room for transients, e.g. 0.8); 0: no torque limit (the default: the grip fixed at A).
  double torque_fraction = 0.0;
  // holding: the grip A is this factor x eq. 14's total normal force sum_i K_p k_i d0 (with torque limits, a cap).
  double grip_factor = 1.0;
  void check() const;               // InputError naming the field
};

// The balanced depths above for inward unit normals n (world frame, z up) and stiffnesses k (> 0, any common
// scale); `balanced` receives whether the net force has no downward part. InputError for mismatched sizes,
// non-finite or non-positive stiffnesses, or a bad spec.
std::vector<double> balanced_depths(const std::vector<Eigen::Vector3d>& normals_world, const std::vector<double>& stiffness,
                                    const SqueezeSpec& spec, bool* balanced = nullptr);

struct SqueezeTargets {
  double depth_m = 0.01;
  SqueezeMode mode = SqueezeMode::Uniform;
  std::vector<double> depths_m;                     // per fingertip (all depth_m when uniform)
  std::vector<double> stiffness_rel;                // n^T J J^T n inverted (x K_p = N/m along the normal)
  std::vector<Eigen::Matrix3d> compliance_rel;      // J J^T over the hand joints (/ K_p = the tip's m/N), world
  std::vector<Eigen::Vector3d> normals_world;       // inward unit contact normals (world)
  Eigen::Vector3d net_force_rel = Eigen::Vector3d::Zero();  // sum_i k_i d_i n_i (world), the spring model's net push
  bool balanced = true;                             // net_force_rel.z() >= 0 (balanced mode: reached; else its value)
  HoldingForces holding;                            // holding mode: the LP's forces (world, N) and friction reserve
  std::vector<Eigen::Vector3d> tip_centres_world;   // at q*
  std::vector<Eigen::Vector3d> tip_targets_world;   // eq. 14 applied to the centres
  std::vector<Eigen::Vector3d> contact_targets_object;  // eq. 14 applied to the contact points (object frame)
  FingertipIkResult ik;                              // ik.q = q_new
};

// eq. 14 + IK for a grasp: `contacts` in the object frame (inward normals), T_world_object places them.
SqueezeTargets squeeze_targets(const grasp::RobotModel& model, const Eigen::VectorXd& q_star,
                               const std::vector<GraspContact>& contacts, const Eigen::Isometry3d& T_world_object,
                               double depth_m = 0.01, const FingertipIkOptions& options = {});
// The same with per-finger depths (SqueezeSpec::mode).
SqueezeTargets squeeze_targets(const grasp::RobotModel& model, const Eigen::VectorXd& q_star,
                               const std::vector<GraspContact>& contacts, const Eigen::Isometry3d& T_world_object,
                               const SqueezeSpec& spec, const FingertipIkOptions& options = {});

constexpr double kGravity_m_s2 = 9.81;  // the simulation's gravity (mjcf.cpp), for the weight to carry

// The squeeze's vertical capacity (issue 7's diagnosis of the heavy boxes): with normal forces N_i on
// contacts with inward normals n_i and friction mu, the most upward force the grip can exert is
// sum_i N_i (n_iz + mu sqrt(1 - n_iz^2)) (each friction cone's highest ray; a contact whose normal is more
// than atan(1/mu) below horizontal contributes a downward term), divided by the force the lift needs,
// m (g + a_peak). >= 1 is necessary to lift; measured on 74 arm simulations, >= 3 held 21 of 31 grasps,
// < 1 held 2 of 22. InputError for mismatched sizes or non-positive mass / g + a_peak.
double vertical_capacity(const std::vector<Eigen::Vector3d>& normals_world, const std::vector<double>& normal_force_N,
                         double mu, double mass_kg, double a_peak_m_s2);
// The static estimate from the spring model: N_i = K_p k_i d_i (the fingertip stopped d_i short of its
// set-point along n_i).
double static_vertical_capacity(const SqueezeTargets& s, double kp, double mu, double mass_kg, double a_peak_m_s2);

}  // namespace pong::execute
