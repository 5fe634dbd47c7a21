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

const char* squeeze_mode_name(SqueezeMode m) {
  switch (m) {
    case SqueezeMode::Balanced: return "balanced";
    case SqueezeMode::Holding: return "holding";
    default: return "uniform";
  }
}

SqueezeMode parse_squeeze_mode(const std::string& name) {
  if (name == "uniform") return SqueezeMode::Uniform;
  if (name == "balanced") return SqueezeMode::Balanced;
  if (name == "holding") return SqueezeMode::Holding;
  throw InputError("squeeze mode: '" + name + "' is not uniform, balanced or holding");
}

void SqueezeSpec::check() const {
  if (!(depth_m >= 0) || !std::isfinite(depth_m)) throw InputError("squeeze: depth must be finite and >= 0");
  if (!(min_fraction >= 0 && min_fraction <= 1)) throw InputError("squeeze: min_fraction must be in [0, 1]");
  if (!(max_fraction >= 1) || !std::isfinite(max_fraction)) throw InputError("squeeze: max_fraction must be finite and >= 1");
  if (mode == SqueezeMode::Holding) {
    if (!(kp > 0) || !std::isfinite(kp)) throw InputError("squeeze (holding): kp must be finite and > 0");
    if (!(mu > 0) || !std::isfinite(mu)) throw InputError("squeeze (holding): mu must be finite and > 0");
    if (!(mass_kg > 0) || !std::isfinite(mass_kg)) throw InputError("squeeze (holding): the object's mass must be finite and > 0");
    if (!com_world.allFinite()) throw InputError("squeeze (holding): the object's centre of mass is not set");
    if (!accel_box_m_s2.allFinite() || accel_box_m_s2.minCoeff() < 0)
      throw InputError("squeeze (holding): the design acceleration box must be finite and >= 0");
    if (!(torque_fraction >= 0 && torque_fraction <= 1)) throw InputError("squeeze (holding): torque_fraction must be in [0, 1]");
    if (!(grip_factor > 0) || !std::isfinite(grip_factor)) throw InputError("squeeze (holding): grip_factor must be finite and > 0");
  }
}

std::vector<double> balanced_depths(const std::vector<Eigen::Vector3d>& normals, const std::vector<double>& k,
                                    const SqueezeSpec& spec, bool* balanced) {
  spec.check();
  if (normals.size() != k.size())
    throw InputError("balanced squeeze: " + std::to_string(normals.size()) + " normals for " + std::to_string(k.size()) +
                     " stiffnesses");
  for (size_t i = 0; i < k.size(); ++i) {
    if (!normals[i].allFinite() || !(k[i] > 0) || !std::isfinite(k[i]))
      throw InputError("balanced squeeze: contact " + std::to_string(i) + " has a non-finite normal or stiffness <= 0");
  }
  const double d0 = spec.depth_m, lo = spec.min_fraction * d0, hi = spec.max_fraction * d0;
  // KKT of the least-squares problem: d_i(lambda) = clip(d0 + lambda k_i n_iz, lo, hi); the vertical net force
  // g(lambda) = sum k_i d_i(lambda) n_iz is non-decreasing in lambda.
  auto depths = [&](double lambda) {
    std::vector<double> d(k.size());
    for (size_t i = 0; i < k.size(); ++i) d[i] = std::clamp(d0 + lambda * k[i] * normals[i].z(), lo, hi);
    return d;
  };
  auto vertical = [&](const std::vector<double>& d) {
    double g = 0;
    for (size_t i = 0; i < k.size(); ++i) g += k[i] * d[i] * normals[i].z();
    return g;
  };
  std::vector<double> d = depths(0);
  if (vertical(d) >= 0 || d0 == 0) {
    if (balanced) *balanced = vertical(d) >= 0;
    return d;
  }
  // Every d_i saturates once |lambda k_i n_iz| >= hi - lo for the contacts with n_iz != 0.
  double top = 0;
  for (size_t i = 0; i < k.size(); ++i)
    if (std::abs(normals[i].z()) > 1e-12) top = std::max(top, (hi - lo) / (k[i] * std::abs(normals[i].z())));
  const std::vector<double> limit = depths(top);
  if (vertical(limit) < 0) {
    if (balanced) *balanced = false;
    return limit;
  }
  double a = 0, b = top;
  for (int it = 0; it < 100; ++it) {
    const double m = 0.5 * (a + b);
    (vertical(depths(m)) >= 0 ? b : a) = m;
  }
  if (balanced) *balanced = true;
  return depths(b);
}

SqueezeTargets squeeze_targets(const grasp::RobotModel& model, const Eigen::VectorXd& q_star,
                               const std::vector<GraspContact>& contacts, const Eigen::Isometry3d& T_world_object,
                               double depth_m, const FingertipIkOptions& options) {
  SqueezeSpec spec;
  spec.depth_m = depth_m;
  return squeeze_targets(model, q_star, contacts, T_world_object, spec, options);
}

SqueezeTargets squeeze_targets(const grasp::RobotModel& model, const Eigen::VectorXd& q_star,
                               const std::vector<GraspContact>& contacts, const Eigen::Isometry3d& T_world_object,
                               const SqueezeSpec& spec, const FingertipIkOptions& options) {
  const int nf = model.num_fingertips();
  if (static_cast<int>(contacts.size()) != nf)
    throw InputError("squeeze: " + std::to_string(contacts.size()) + " contacts for " + std::to_string(nf) + " fingertips");
  spec.check();
  SqueezeTargets s;
  s.depth_m = spec.depth_m;
  s.mode = spec.mode;
  grasp::Kinematics kin(model);
  kin.update(q_star);
  // The P control's stiffness along each inward normal (relative: / K_p), from the hand-joint columns.
  const std::vector<bool> hand = model.hand_joints();
  std::vector<Eigen::Vector3d> normals_world, points_world;
  std::vector<Eigen::Matrix3Xd> hand_jacobians;  // per fingertip, the hand joints' columns (for torque limits)
  std::vector<int> hand_dofs;
  for (int j = 0; j < model.dof(); ++j)
    if (hand[j]) hand_dofs.push_back(j);
  Eigen::Matrix3Xd Jp;
  for (int f = 0; f < nf; ++f) {
    const Eigen::Vector3d n = T_world_object.linear() * contacts[f].normal_inward.normalized();
    normals_world.push_back(n);
    points_world.push_back(T_world_object * contacts[f].point_object);
    s.normals_world.push_back(n);
    kin.point_jacobian(model.fingertip_links()[f], kin.fingertip_centre(f), Jp);
    Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
    double c = 0;
    for (int j = 0; j < model.dof(); ++j)
      if (hand[j]) {
        C += Jp.col(j) * Jp.col(j).transpose();
        c += std::pow(n.dot(Jp.col(j)), 2);
      }
    s.compliance_rel.push_back(C);
    Eigen::Matrix3Xd Jh(3, hand_dofs.size());
    for (size_t k = 0; k < hand_dofs.size(); ++k) Jh.col(k) = Jp.col(hand_dofs[k]);
    hand_jacobians.push_back(Jh);
    s.stiffness_rel.push_back(c > 1e-12 ? 1.0 / c : 1e12);
  }
  // Per finger, the displacement of the set-point from the fingertip centre (object and world frames).
  std::vector<Eigen::Vector3d> shift_object(nf), shift_world(nf);
  if (spec.mode == SqueezeMode::Holding) {
    HoldingForcesSpec hs;
    hs.mass_kg = spec.mass_kg;
    hs.gravity_m_s2 = kGravity_m_s2;
    hs.mu = spec.mu;
    hs.accel_box_m_s2 = spec.accel_box_m_s2;
    std::vector<Eigen::Matrix3d> stiffness;  // K_i / K_p = (J_i J_i^T)^-1, regularised at a finger singularity
    for (int f = 0; f < nf; ++f) {
      hs.total_normal_N += spec.grip_factor * spec.kp * s.stiffness_rel[f] * spec.depth_m;  // eq. 14's grip
      const Eigen::Matrix3d& c = s.compliance_rel[f];
      if (!spec.accel_box_m_s2.isZero())  // only the shake-robust LP reads them
        stiffness.push_back((c + 1e-9 * std::max(c.trace(), 1e-12) * Eigen::Matrix3d::Identity()).inverse());
    }
    if (spec.torque_fraction > 0)
      for (int j : hand_dofs) {
        const double e = model.effort()[j];
        hs.torque_limit_Nm.push_back(std::isfinite(e) && e > 0 ? spec.torque_fraction * e : 1e6);
      }
    if (hs.total_normal_N > 0)
      s.holding = holding_forces(points_world, normals_world, spec.com_world, hs, stiffness, hand_jacobians);
  }
  if (spec.mode == SqueezeMode::Holding && s.holding.solved) {
    for (int f = 0; f < nf; ++f) {
      shift_world[f] = s.compliance_rel[f] * s.holding.forces_world[f] / spec.kp;
      shift_object[f] = T_world_object.linear().transpose() * shift_world[f];
      s.depths_m.push_back(normals_world[f].dot(shift_world[f]));
      s.net_force_rel += s.holding.forces_world[f] / spec.kp;
    }
  } else {
    if (spec.mode == SqueezeMode::Balanced)
      s.depths_m = balanced_depths(normals_world, s.stiffness_rel, spec, &s.balanced);
    else
      s.depths_m.assign(nf, spec.depth_m);
    for (int f = 0; f < nf; ++f) {
      // eq. 14: x_new = x - depth grad s / |grad s| = x + depth * nbar (nbar inward); per finger when balanced.
      shift_object[f] = s.depths_m[f] * contacts[f].normal_inward;
      shift_world[f] = T_world_object.linear() * shift_object[f];
      s.net_force_rel += s.stiffness_rel[f] * s.depths_m[f] * normals_world[f];
    }
  }
  for (int f = 0; f < nf; ++f) {
    const Eigen::Vector3d c = kin.fingertip_centre(f);
    s.tip_centres_world.push_back(c);
    s.tip_targets_world.push_back(c + shift_world[f]);
    s.contact_targets_object.push_back(contacts[f].point_object + shift_object[f]);
  }
  if (spec.mode != SqueezeMode::Balanced) s.balanced = s.net_force_rel.z() >= 0;
  s.ik = fingertip_ik(model, q_star, s.tip_targets_world, options);
  return s;
}

double vertical_capacity(const std::vector<Eigen::Vector3d>& normals, const std::vector<double>& force, double mu,
                         double mass_kg, double a_peak) {
  if (normals.size() != force.size())
    throw InputError("vertical capacity: " + std::to_string(normals.size()) + " normals for " + std::to_string(force.size()) +
                     " forces");
  const double need = mass_kg * (kGravity_m_s2 + a_peak);
  if (!(mass_kg > 0) || !(need > 0) || !std::isfinite(need)) throw InputError("vertical capacity: m (g + a_peak) must be > 0");
  if (!(mu >= 0)) throw InputError("vertical capacity: mu must be >= 0");
  double up = 0;
  for (size_t i = 0; i < normals.size(); ++i) {
    const double z = std::clamp(normals[i].normalized().z(), -1.0, 1.0);
    up += std::max(0.0, force[i]) * (z + mu * std::sqrt(1 - z * z));
  }
  return up / need;
}

double static_vertical_capacity(const SqueezeTargets& s, double kp, double mu, double mass_kg, double a_peak) {
  std::vector<double> force(s.depths_m.size());
  for (size_t i = 0; i < force.size(); ++i) force[i] = kp * s.stiffness_rel.at(i) * s.depths_m[i];
  return vertical_capacity(s.normals_world, force, mu, mass_kg, a_peak);
}

}  // namespace pong::execute
