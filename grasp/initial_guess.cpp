#include "grasp/initial_guess.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <numbers>

#include "datasets/core/error.h"
#include "grasp/ik.h"

namespace pong::grasp {

namespace {

constexpr double kPi = std::numbers::pi;

Eigen::Vector3d any_perpendicular(const Eigen::Vector3d& a) {
  const Eigen::Vector3d ref = std::abs(a.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  return a.cross(ref).normalized();
}

// A unit vector from the von Mises-Fisher distribution on S^2 around `mean` (concentration kappa):
// cos(theta) = 1 + log(u + (1 - u) exp(-2 kappa)) / kappa, azimuth uniform.
Eigen::Vector3d von_mises_fisher(const Eigen::Vector3d& mean, double kappa, Rng& rng) {
  if (kappa <= 0) return mean;
  const double u = rng.uniform();
  const double c = std::clamp(1.0 + std::log(u + (1 - u) * std::exp(-2 * kappa)) / kappa, -1.0, 1.0);
  const double s = std::sqrt(std::max(0.0, 1 - c * c)), phi = rng.uniform(0, 2 * kPi);
  const Eigen::Vector3d e1 = any_perpendicular(mean), e2 = mean.cross(e1);
  return (c * mean + s * (std::cos(phi) * e1 + std::sin(phi) * e2)).normalized();
}

Eigen::Vector3d rotation_error(const Eigen::Matrix3d& target, const Eigen::Matrix3d& current) {
  return so3_log(target * current.transpose());
}

}  // namespace

const char* low_approach_name(LowApproach a) { return a == LowApproach::Sides ? "sides" : "top_down"; }

LowApproach parse_low_approach(const std::string& name) {
  if (name == "top_down") return LowApproach::TopDown;
  if (name == "sides") return LowApproach::Sides;
  throw InputError("initial_guess.low_approach: '" + name + "' is not top_down or sides");
}

void InitialGuessOptions::check() const {
  if (!(standoff_m >= 0 && standoff_m < 0.5)) throw InputError("initial_guess.standoff_m: must be in [0, 0.5) m");
  if (!(std::abs(finger_offset_m) < 0.3)) throw InputError("initial_guess.finger_offset_m: must be in (-0.3, 0.3) m");
  if (!(top_down_height_m >= 0)) throw InputError("initial_guess.top_down_height_m: must be >= 0");
  if (!(top_down_cone_deg >= 0 && top_down_cone_deg <= 90)) throw InputError("initial_guess.top_down_cone_deg: must be in [0, 90]");
  if (!(side_tilt_deg >= 0 && side_tilt_deg < 90)) throw InputError("initial_guess.side_tilt_deg: must be in [0, 90)");
  if (!(kappa >= 0)) throw InputError("initial_guess.kappa: must be >= 0");
  if (!(ik_accept_m > 0)) throw InputError("initial_guess.ik_accept_m: must be > 0");
  if (max_tries < 1) throw InputError("initial_guess.max_tries: must be >= 1");
  if (std::isnan(support_min_normal_z) || support_min_normal_z > 1)
    throw InputError("initial_guess.support_min_normal_z: must be <= 1 (or -infinity: off)");
  if (!(support_slack >= 0 && support_slack < 1)) throw InputError("initial_guess.support_slack: must be in [0, 1)");
  if (!(support_step_m > 0 && support_step_m < 0.05)) throw InputError("initial_guess.support_step_m: must be in (0, 0.05) m");
}

bool support_target(const surface::ImplicitSurface& surface, const Eigen::Vector3d& c, const Eigen::Vector3d& up,
                    const Eigen::Vector3d& axis_point, double min_up, double step_m, double max_path_m,
                    Eigen::Vector3d& point, Eigen::Vector3d& outward_normal) {
  // n_inward . up of the projection of x; false when the projection fails.
  auto up_of = [&](const Eigen::Vector3d& x, Eigen::Vector3d& p, Eigen::Vector3d& n) {
    try {
      p = surface.project(x, 1e-7, 50);
      n = surface.gradient(p).normalized();
    } catch (const Error&) {
      return false;
    }
    return n.allFinite();
  };
  Eigen::Vector3d p, n;
  if (!up_of(c, p, n)) return false;
  if (-n.dot(up) >= min_up) {
    point = p;
    outward_normal = n;
    return true;
  }
  Eigen::Vector3d h = c - axis_point;
  h -= h.dot(up) * up;
  h = h.norm() > 1e-9 ? Eigen::Vector3d(h.normalized()) : any_perpendicular(up);
  const Eigen::Vector3d d = (h - up).normalized();
  bool previous = false;
  for (double t = step_m; t <= max_path_m; t += step_m) {
    if (!up_of(c + t * d, p, n)) return false;
    const bool ok = -n.dot(up) >= min_up;
    if (ok && previous) {
      point = p;
      outward_normal = n;
      return true;
    }
    previous = ok;
  }
  return false;
}

ObjectBox object_box(const TriangleMesh& mesh) {
  const Eigen::Index nv = mesh.num_vertices();
  if (nv == 0) throw InputError("object box: the mesh has no vertices");
  // Footprint principal axes (z stays vertical: the object rests on the table).
  const Eigen::Vector2d mean = mesh.vertices.leftCols<2>().colwise().mean().transpose();
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (Eigen::Index k = 0; k < nv; ++k) {
    const Eigen::Vector2d d = mesh.vertices.row(k).head<2>().transpose() - mean;
    cov += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov);
  Eigen::Vector2d ex = es.eigenvectors().col(1);  // largest spread first
  if (ex.x() < 0 || (ex.x() == 0 && ex.y() < 0)) ex = -ex;  // deterministic sign
  ObjectBox box;
  box.axes.col(0) << ex.x(), ex.y(), 0;
  box.axes.col(2) = Eigen::Vector3d::UnitZ();
  box.axes.col(1) = box.axes.col(2).cross(box.axes.col(0));
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (Eigen::Index k = 0; k < nv; ++k) {
    const Eigen::Vector3d p = box.axes.transpose() * mesh.vertices.row(k).transpose();
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  box.centre = box.axes * (0.5 * (lo + hi));
  box.half = 0.5 * (hi - lo);
  return box;
}

bool solve_palm_ik(const RobotModel& robot, Kinematics& kin, const Eigen::Isometry3d& palm_world, Eigen::VectorXd& q,
                   int max_iterations) {
  if (robot.mode() == RobotMode::FreeHand) {
    q.head<6>() = free_palm_coordinates(robot, palm_world);
    q = robot.clamp(q);
    kin.update(q);
    return (kin.palm_pose().translation() - palm_world.translation()).norm() < 1e-6;
  }
  const std::vector<bool> hand = robot.hand_joints();
  std::vector<int> arm;
  for (int k = 0; k < robot.dof(); ++k)
    if (!hand[k]) arm.push_back(k);
  const int palm = robot.hand_root();
  Eigen::Matrix3Xd Jp, Jw;
  Eigen::MatrixXd J(6, arm.size());
  double lambda = 1e-2;
  for (int it = 0; it < max_iterations; ++it) {
    kin.update(q);
    const Eigen::Isometry3d& T = kin.palm_pose();
    Eigen::Matrix<double, 6, 1> err;
    err.head<3>() = palm_world.translation() - T.translation();
    err.tail<3>() = rotation_error(palm_world.rotation(), T.rotation());
    if (err.head<3>().norm() < 1e-3 && err.tail<3>().norm() < 1e-2) return true;
    kin.point_jacobian(palm, T.translation(), Jp);
    kin.angular_jacobian(palm, Jw);
    for (size_t c = 0; c < arm.size(); ++c) {
      J.block<3, 1>(0, c) = Jp.col(arm[c]);
      J.block<3, 1>(3, c) = Jw.col(arm[c]);
    }
    // Damped least squares; the step is clamped to 0.3 rad per joint.
    const Eigen::MatrixXd A = J * J.transpose() + lambda * lambda * Eigen::MatrixXd::Identity(6, 6);
    Eigen::VectorXd dq = J.transpose() * A.ldlt().solve(err);
    const double m = dq.cwiseAbs().maxCoeff();
    if (m > 0.3) dq *= 0.3 / m;
    for (size_t c = 0; c < arm.size(); ++c) q[arm[c]] += dq[c];
    q = robot.clamp(q);
  }
  kin.update(q);
  return false;
}

InitialGuess sample_initial_guess(const RobotModel& robot, Kinematics& kin, const surface::ImplicitSurface& surface,
                                  const ObjectBox& box, const Eigen::Isometry3d& T_world_object,
                                  const InitialGuessOptions& o, Rng& rng) {
  o.check();
  InitialGuess out;
  const Eigen::Matrix3d R_wo = T_world_object.rotation();
  const Eigen::Vector3d centre_w = T_world_object * box.centre;
  const Eigen::Matrix3d axes_w = R_wo * box.axes;
  const double height = 2 * box.half.z();
  const double r = robot.fingertip_radius();
  const Eigen::Isometry3d T_ow = T_world_object.inverse();
  // Support-aware targets (support_target): the world's up in the object frame; the walk may cross the
  // whole box (its diagonal plus the standoff).
  const bool support = o.support_targets && std::isfinite(o.support_min_normal_z);
  const Eigen::Vector3d up_object = R_wo.transpose() * Eigen::Vector3d::UnitZ();
  const double support_path_m = 2 * box.half.norm() + o.standoff_m;
  // The normal a target needs: z_min + slack, but never above max(z_min, 0): a vertical side face
  // (n_z = 0) must qualify when the constraint admits it (margin <= mu), else the walk would go on to
  // the bottom edge by the table. 1e-3 below: the side faces' n_z of a sampled SDF is 0 to ~1e-4.
  const double support_up = std::min(o.support_min_normal_z + o.support_slack, std::max(o.support_min_normal_z, 0.0)) - 1e-3;

  for (out.tries = 1; out.tries <= o.max_tries; ++out.tries) {
    // Approach direction (palm normal, toward the object).
    Eigen::Vector3d a;
    const bool low = height < o.top_down_height_m;
    const bool top_down_only = low && o.low_approach == LowApproach::TopDown;
    if (top_down_only) {
      a = -Eigen::Vector3d::UnitZ();
    } else {
      // Faces: +-x, +-y (sides) and the top; weight = area of the face the palm looks at.
      const double wx = box.half.y() * box.half.z(), wy = box.half.x() * box.half.z(), wt = box.half.x() * box.half.y();
      const double pick = rng.uniform() * (2 * wx + 2 * wy + wt);
      if (pick < 2 * wx) a = (pick < wx ? 1.0 : -1.0) * axes_w.col(0);
      else if (pick < 2 * wx + 2 * wy) a = (pick - 2 * wx < wy ? 1.0 : -1.0) * axes_w.col(1);
      else a = -Eigen::Vector3d::UnitZ();
      // A low object's side approach comes from above the table: tilted down by side_tilt_deg.
      if (low && a.z() > -0.5) {
        const double t = o.side_tilt_deg * kPi / 180;
        a = (std::cos(t) * a - std::sin(t) * Eigen::Vector3d::UnitZ()).normalized();
      }
    }
    Eigen::Vector3d a_noisy = von_mises_fisher(a, o.kappa, rng);
    if (top_down_only &&
        std::acos(std::clamp(-a_noisy.z(), -1.0, 1.0)) > o.top_down_cone_deg * kPi / 180)
      a_noisy = a;
    a = a_noisy;
    // Fingers (palm +z): a random roll about a.
    const Eigen::Vector3d e1 = any_perpendicular(a), e2 = a.cross(e1);
    const double roll = rng.uniform(0, 2 * kPi);
    const Eigen::Vector3d z = std::cos(roll) * e1 + std::sin(roll) * e2;
    // Side approaches keep the fingers from pointing down into the table.
    Eigen::Isometry3d palm = Eigen::Isometry3d::Identity();
    Eigen::Matrix3d Rp;
    Rp.col(0) = a;
    Rp.col(2) = z;
    Rp.col(1) = z.cross(a);
    palm.linear() = Rp;
    const double reach = std::abs(a.dot(axes_w.col(0))) * box.half.x() + std::abs(a.dot(axes_w.col(1))) * box.half.y() +
                         std::abs(a.dot(axes_w.col(2))) * box.half.z();
    palm.translation() = centre_w - (reach + o.standoff_m) * a - o.finger_offset_m * z;

    Eigen::VectorXd q = robot.clamp(robot.preshape());
    if (!solve_palm_ik(robot, kin, palm, q)) {
      out.reason = "the arm cannot reach the sampled palm pose";
      continue;
    }
    // Fingertip targets on the surface.
    kin.update(q);
    Eigen::Matrix3Xd targets(3, robot.num_fingertips());
    bool projected = true, supported = true;
    for (int i = 0; i < robot.num_fingertips() && projected && supported; ++i) {
      const Eigen::Vector3d c = T_ow * kin.fingertip_centre(i);
      Eigen::Vector3d p, n;
      if (support) {
        supported = support_target(surface, c, up_object, box.centre, support_up,
                                   o.support_step_m, support_path_m, p, n);
      } else {
        try {
          p = surface.project(c, 1e-7, 50);
          n = surface.gradient(p).normalized();
        } catch (const Error&) {
          projected = false;
        }
      }
      targets.col(i) = T_world_object * (p + r * n);
    }
    if (!projected) {
      out.reason = "a preshape fingertip could not be projected onto the surface";
      continue;
    }
    if (!supported) {
      out.reason = "no surface point near a preshape fingertip satisfies the support constraint";
      continue;
    }
    IkOptions ik;
    ik.tolerance = 1e-4;
    const IkResult res = solve_fingertip_ik(kin, targets, q, ik);
    out.ik_residual_m = res.max_residual;
    if (res.max_residual > o.ik_accept_m) {
      out.reason = "fingertip IK residual " + std::to_string(res.max_residual) + " m above " + std::to_string(o.ik_accept_m);
      continue;
    }
    out.ok = true;
    out.q = res.q;
    out.palm_world = palm;
    out.reason.clear();
    return out;
  }
  out.tries = o.max_tries;
  out.reason = "no initial guess in " + std::to_string(o.max_tries) + " tries: " + out.reason;
  return out;
}

}  // namespace pong::grasp
