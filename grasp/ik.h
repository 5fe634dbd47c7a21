// Fingertip inverse kinematics: damped least squares (Levenberg-Marquardt with adaptive damping) on the
// fingertip-sphere centres, joint limits enforced by projection (clamping) with an active set (joints
// at a bound that the step pushes outward are frozen for that step). Never throws on unreachable
// targets: returns converged = false with the per-tip residuals.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "grasp/kinematics.h"

namespace pong::grasp {

struct IkOptions {
  int max_iterations = 300;
  double tolerance = 1e-6;     // m: converged when every tip is this close to its target
  double damping = 1e-3;       // initial lambda (m); adapted per iteration
  double max_step = 0.3;       // rad (or m) per joint per iteration
  bool fix_arm = false;        // ArmHand: arm joints stay at q0
  bool fix_palm = false;       // FreeHand: the 6 palm coordinates stay at q0
  std::vector<bool> active;    // optional, dof long: false = joint stays at q0 (ANDed with the above)
  std::vector<double> weights; // optional, one per fingertip (> 0): weights of the tip residuals
};

struct IkResult {
  Eigen::VectorXd q;               // within [lower, upper]
  std::vector<double> residuals;   // m, |target_i - tip_i| per fingertip at q
  double max_residual = 0;
  int iterations = 0;
  bool converged = false;
  std::string reason;              // "converged", "max iterations", "stalled (local minimum or unreachable)"
};

// targets: 3 x num_fingertips (world frame, model fingertip order). q0: initial configuration (clamped
// into the limits first). Uses `kin` as workspace (its state is left at the returned q).
// Throws InputError only for malformed arguments (sizes, non-finite values).
IkResult solve_fingertip_ik(Kinematics& kin, const Eigen::Matrix3Xd& targets, const Eigen::VectorXd& q0,
                            const IkOptions& options = {});

}  // namespace pong::grasp
