// Fingertip IK by damped least squares with projected joint limits.
#include "grasp/ik.h"

#include <Eigen/Cholesky>
#include <cmath>

#include "datasets/core/error.h"

namespace pong::grasp {

namespace {

// Stacked weighted residual e (3n) = w_i (target_i - tip_i).
double residual(const Kinematics& kin, const Eigen::Matrix3Xd& targets, const std::vector<double>& w,
                Eigen::VectorXd& e) {
  const int n = static_cast<int>(targets.cols());
  e.resize(3 * n);
  for (int i = 0; i < n; ++i) e.segment<3>(3 * i) = w[i] * (targets.col(i) - kin.fingertip_centre(i));
  return e.squaredNorm();
}

}  // namespace

IkResult solve_fingertip_ik(Kinematics& kin, const Eigen::Matrix3Xd& targets, const Eigen::VectorXd& q0,
                            const IkOptions& o) {
  const RobotModel& m = kin.model();
  const int n = m.num_fingertips(), dof = m.dof();
  if (targets.cols() != n)
    throw InputError("fingertip IK: " + std::to_string(targets.cols()) + " targets for " + std::to_string(n) + " fingertips");
  if (!targets.allFinite()) throw InputError("fingertip IK: non-finite target");
  if (q0.size() != dof || !q0.allFinite()) throw InputError("fingertip IK: q0 has the wrong size or non-finite values");
  if (!o.active.empty() && static_cast<int>(o.active.size()) != dof) throw InputError("fingertip IK: active mask size != dof");
  std::vector<double> w(n, 1.0);
  if (!o.weights.empty()) {
    if (static_cast<int>(o.weights.size()) != n) throw InputError("fingertip IK: weights size != number of fingertips");
    for (int i = 0; i < n; ++i) {
      if (!(o.weights[i] > 0) || !std::isfinite(o.weights[i])) throw InputError("fingertip IK: weights must be finite and > 0");
      w[i] = o.weights[i];
    }
  }
  // Free joints.
  std::vector<bool> free(dof, true);
  const auto hand = m.hand_joints();
  for (int k = 0; k < dof; ++k) {
    if (!o.active.empty() && !o.active[k]) free[k] = false;
    if (o.fix_arm && m.mode() == RobotMode::ArmHand && !hand[k]) free[k] = false;
    if (o.fix_palm && k < m.free_dof()) free[k] = false;
  }
  IkResult r;
  Eigen::VectorXd q = m.clamp(q0), e, e_try, dq(dof), g(dof);
  Eigen::MatrixXd J(3 * n, dof);
  Eigen::Matrix3Xd Jt;
  kin.update(q);
  double err = residual(kin, targets, w, e);
  double lambda = o.damping;
  int stall = 0;
  auto tip_residuals = [&]() {
    r.residuals.assign(n, 0);
    r.max_residual = 0;
    for (int i = 0; i < n; ++i) {
      r.residuals[i] = (targets.col(i) - kin.fingertip_centre(i)).norm();
      r.max_residual = std::max(r.max_residual, r.residuals[i]);
    }
  };
  r.reason = "max iterations";
  for (r.iterations = 0; r.iterations < o.max_iterations; ++r.iterations) {
    tip_residuals();
    if (r.max_residual <= o.tolerance) {
      r.converged = true;
      r.reason = "converged";
      break;
    }
    for (int i = 0; i < n; ++i) {
      const int s = m.fingertip_shapes()[i];
      kin.point_jacobian(m.shapes()[s].link, kin.fingertip_centre(i), Jt);
      J.middleRows<3>(3 * i) = w[i] * Jt;
    }
    // Active set: freeze fixed joints and joints at a bound pushed outward by the gradient J^T e.
    g.noalias() = J.transpose() * e;
    for (int k = 0; k < dof; ++k) {
      const bool at_lower = q[k] <= m.lower()[k] + 1e-12 && g[k] < 0;
      const bool at_upper = q[k] >= m.upper()[k] - 1e-12 && g[k] > 0;
      if (!free[k] || at_lower || at_upper) J.col(k).setZero();
    }
    bool improved = false;
    for (int attempt = 0; attempt < 8 && !improved; ++attempt) {
      // dq = J^T (J J^T + lambda^2 I)^-1 e (3n x 3n system: small).
      Eigen::MatrixXd A = J * J.transpose();
      A.diagonal().array() += lambda * lambda;
      dq.noalias() = J.transpose() * A.ldlt().solve(e);
      const double big = dq.cwiseAbs().maxCoeff();
      if (big > o.max_step) dq *= o.max_step / big;
      const Eigen::VectorXd q_try = m.clamp(q + dq);
      kin.update(q_try);
      const double err_try = residual(kin, targets, w, e_try);
      if (err_try < err) {
        improved = true;
        stall = (err - err_try) < 1e-12 * std::max(err, 1e-30) + 1e-24 ? stall + 1 : 0;
        q = q_try;
        err = err_try;
        e.swap(e_try);
        lambda = std::max(lambda * 0.5, 1e-9);
      } else {
        lambda *= 4;
      }
    }
    if (!improved) {
      kin.update(q);
      stall = 1000;
    }
    if (stall >= 20) {
      r.reason = "stalled (local minimum or unreachable)";
      ++r.iterations;
      break;
    }
  }
  kin.update(q);
  tip_residuals();
  if (r.max_residual <= o.tolerance) {
    r.converged = true;
    r.reason = "converged";
  }
  r.q = q;
  return r;
}

}  // namespace pong::grasp
