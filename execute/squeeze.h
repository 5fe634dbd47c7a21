// The squeeze of the paper's execution protocol (Sec. IV-C):
//  - eq. 14, with this project's sign convention (s < 0 inside, so -grad s / |grad s| = the inward unit
//    normal nbar): each fingertip target is moved `depth` (1 cm) into the object,
//        x_new = x - depth * grad s / |grad s| = x + depth * nbar_inward;
//    applied to the fingertip-sphere centre (the contact point moves by the same vector);
//  - q_new by inverse kinematics of all fingertips at once, moving only the hand joints (the palm / arm stay
//    at q*): damped least squares (Levenberg-Marquardt style), joint limits enforced by clamping;
//  - q_new is the set-point of the joint P control of eq. 15, tau = -K_p (q - q_new).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "execute/grasp_input.h"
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

struct SqueezeTargets {
  double depth_m = 0.01;
  std::vector<Eigen::Vector3d> tip_centres_world;   // at q*
  std::vector<Eigen::Vector3d> tip_targets_world;   // eq. 14 applied to the centres
  std::vector<Eigen::Vector3d> contact_targets_object;  // eq. 14 applied to the contact points (object frame)
  FingertipIkResult ik;                              // ik.q = q_new
};

// eq. 14 + IK for a grasp: `contacts` in the object frame (inward normals), T_world_object places them.
SqueezeTargets squeeze_targets(const grasp::RobotModel& model, const Eigen::VectorXd& q_star,
                               const std::vector<GraspContact>& contacts, const Eigen::Isometry3d& T_world_object,
                               double depth_m = 0.01, const FingertipIkOptions& options = {});

}  // namespace pong::execute
