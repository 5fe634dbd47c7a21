#include "execute/squeeze.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <string>

#include "datasets/core/error.h"
#include "grasp/kinematics.h"

namespace pong::execute {

FingertipIkResult fingertip_ik(const grasp::RobotModel& model, const Eigen::VectorXd& q0,
                               const std::vector<Eigen::Vector3d>& targets_world, const FingertipIkOptions& options) {
  const int nf = model.num_fingertips();
  if (static_cast<int>(targets_world.size()) != nf)
    throw InputError("fingertip IK: " + std::to_string(targets_world.size()) + " targets for " + std::to_string(nf) +
                     " fingertips");
  if (q0.size() != model.dof() || !q0.allFinite()) throw InputError("fingertip IK: q0 has the wrong size or non-finite entries");
  for (const auto& t : targets_world)
    if (!t.allFinite()) throw InputError("fingertip IK: non-finite target");
  // Only hand joints move: the columns of the stacked fingertip Jacobian that belong to them.
  const std::vector<bool> hand = model.hand_joints();
  std::vector<int> cols;
  for (int i = 0; i < model.dof(); ++i)
    if (hand[i]) cols.push_back(i);
  const int n = static_cast<int>(cols.size());

  grasp::Kinematics kin(model);
  FingertipIkResult res;
  res.q = model.clamp(q0);
  Eigen::MatrixXd J(3 * nf, n);
  Eigen::VectorXd e(3 * nf);
  Eigen::Matrix3Xd Jp;
  // Stacked fingertip errors and Jacobian (hand columns) at q; returns the sum of squared errors.
  auto evaluate = [&](const Eigen::VectorXd& q, bool jacobian) {
    kin.update(q);
    for (int f = 0; f < nf; ++f) {
      const Eigen::Vector3d c = kin.fingertip_centre(f);
      e.segment<3>(3 * f) = targets_world[f] - c;
      if (!jacobian) continue;
      kin.point_jacobian(model.fingertip_links()[f], c, Jp);
      for (int k = 0; k < n; ++k) J.block<3, 1>(3 * f, k) = Jp.col(cols[k]);
    }
    return e.squaredNorm();
  };
  auto worst = [&]() {
    double w = 0;
    for (int f = 0; f < nf; ++f) w = std::max(w, e.segment<3>(3 * f).norm());
    return w;
  };
  double cost = evaluate(res.q, true), lambda = options.damping;
  for (res.iterations = 0; res.iterations < options.max_iterations; ++res.iterations) {
    if (worst() < options.tolerance_m) break;
    // Levenberg-Marquardt: (J^T J + lambda I) dq = J^T e, the step clamped into the joint limits; a step that
    // does not lower the error is refused and lambda raised (clamping can otherwise make it worse).
    Eigen::MatrixXd A = J.transpose() * J;
    A.diagonal().array() += lambda;
    Eigen::VectorXd dq = A.ldlt().solve(J.transpose() * e);
    const double m = dq.cwiseAbs().maxCoeff();
    if (m > options.max_step_rad) dq *= options.max_step_rad / m;
    Eigen::VectorXd trial = res.q;
    for (int k = 0; k < n; ++k) trial[cols[k]] += dq[k];
    trial = model.clamp(trial);
    const Eigen::VectorXd e_keep = e;
    const double c = evaluate(trial, false);
    if (c < cost) {
      res.q = trial;
      cost = evaluate(res.q, true);
      lambda = std::max(lambda / 3.0, 1e-9);
    } else {
      e = e_keep;
      lambda *= 10.0;
      if (lambda > 1e6) break;  // no descent direction inside the limits
    }
  }
  evaluate(res.q, false);
  res.converged = worst() < options.tolerance_m;
  res.residual_m.resize(nf);
  for (int f = 0; f < nf; ++f) res.residual_m[f] = e.segment<3>(3 * f).norm();
  return res;
}

SqueezeTargets squeeze_targets(const grasp::RobotModel& model, const Eigen::VectorXd& q_star,
                               const std::vector<GraspContact>& contacts, const Eigen::Isometry3d& T_world_object,
                               double depth_m, const FingertipIkOptions& options) {
  const int nf = model.num_fingertips();
  if (static_cast<int>(contacts.size()) != nf)
    throw InputError("squeeze: " + std::to_string(contacts.size()) + " contacts for " + std::to_string(nf) + " fingertips");
  if (!(depth_m >= 0) || !std::isfinite(depth_m)) throw InputError("squeeze: depth must be finite and >= 0");
  SqueezeTargets s;
  s.depth_m = depth_m;
  grasp::Kinematics kin(model);
  kin.update(q_star);
  for (int f = 0; f < nf; ++f) {
    // eq. 14: x_new = x - depth grad s / |grad s| = x + depth * nbar (nbar inward, object frame).
    const Eigen::Vector3d shift_object = depth_m * contacts[f].normal_inward;
    const Eigen::Vector3d c = kin.fingertip_centre(f);
    s.tip_centres_world.push_back(c);
    s.tip_targets_world.push_back(c + T_world_object.linear() * shift_object);
    s.contact_targets_object.push_back(contacts[f].point_object + shift_object);
  }
  s.ik = fingertip_ik(model, q_star, s.tip_targets_world, options);
  return s;
}

}  // namespace pong::execute
