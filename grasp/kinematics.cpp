// Kinematics: one pass over the links in topological order; Jacobian columns from the world joint axes.
#include "grasp/kinematics.h"

#include <cmath>

#include "datasets/core/error.h"

namespace pong::grasp {

namespace {
Eigen::Matrix3d hat(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}
}  // namespace

Eigen::Matrix3d so3_exp(const Eigen::Vector3d& r) {
  const double th = r.norm();
  if (th < 1e-12) return Eigen::Matrix3d::Identity() + hat(r);
  return Eigen::AngleAxisd(th, r / th).toRotationMatrix();
}

Eigen::Vector3d so3_log(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

Eigen::Matrix3d so3_left_jacobian(const Eigen::Vector3d& r) {
  const double th2 = r.squaredNorm(), th = std::sqrt(th2);
  const Eigen::Matrix3d K = hat(r);
  double a, b;  // (1 - cos th) / th^2, (th - sin th) / th^3
  if (th < 1e-4) {  // Taylor series, error < 1e-17 at th = 1e-4
    a = 0.5 - th2 / 24.0;
    b = 1.0 / 6.0 - th2 / 120.0;
  } else {
    a = (1 - std::cos(th)) / th2;
    b = (th - std::sin(th)) / (th2 * th);
  }
  return Eigen::Matrix3d::Identity() + a * K + b * K * K;
}

Eigen::Matrix<double, 6, 1> free_palm_coordinates(const RobotModel& model, const Eigen::Isometry3d& palm_world) {
  const Eigen::Isometry3d& n = model.nominal_palm_pose();
  Eigen::Matrix<double, 6, 1> v;
  v.head<3>() = palm_world.translation() - n.translation();
  v.tail<3>() = so3_log(palm_world.linear() * n.linear().transpose());
  return v;
}

Kinematics::Kinematics(const RobotModel& model) : model_(model) {
  const auto& links = model.links();
  const size_t n = links.size();
  pose_.assign(n, Eigen::Isometry3d::Identity());
  axis_w_.assign(n, Eigen::Vector3d::UnitZ());
  chain_.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const int p = links[i].parent;
    if (p >= 0) chain_[i] = chain_[p];
    if (links[i].joint >= 0) chain_[i].push_back(static_cast<int>(i));
  }
  update(model.home());
}

void Kinematics::update(const Eigen::VectorXd& q) {
  if (q.size() != model_.dof())
    throw InputError(model_.name() + ": q has " + std::to_string(q.size()) + " values, expected " +
                     std::to_string(model_.dof()));
  if (!q.allFinite()) throw InputError(model_.name() + ": q has non-finite values");
  q_ = q;
  const auto& links = model_.links();
  for (size_t i = 0; i < links.size(); ++i) {
    const RobotLink& l = links[i];
    Eigen::Isometry3d& T = pose_[i];
    if (l.parent < 0) {
      if (model_.mode() == RobotMode::FreeHand) {
        const Eigen::Vector3d r = q.segment<3>(3);
        const Eigen::Isometry3d& nom = model_.nominal_palm_pose();
        T.linear() = so3_exp(r) * nom.linear();
        T.translation() = nom.translation() + q.head<3>();
        free_jl_ = so3_left_jacobian(r);
      } else {
        T.setIdentity();
      }
      continue;
    }
    const Eigen::Isometry3d& P = pose_[l.parent];
    // Joint frame = parent * origin; the motion about / along the joint axis follows.
    T.linear().noalias() = P.linear() * l.origin.linear();
    T.translation() = P.translation() + P.linear() * l.origin.translation();
    if (l.joint >= 0) {
      axis_w_[i] = T.linear() * l.axis;
      const double v = q[l.joint];
      if (l.joint_type == JointType::Revolute) {
        T.linear() = T.linear() * Eigen::AngleAxisd(v, l.axis).toRotationMatrix();
      } else {
        T.translation() += v * axis_w_[i];
      }
    }
  }
}

Eigen::Isometry3d Kinematics::shape_pose(int shape) const {
  const CollisionShape& s = model_.shapes()[shape];
  return pose_[s.link] * s.local;
}

Eigen::Vector3d Kinematics::fingertip_centre(int i) const {
  const int s = model_.fingertip_shapes().at(i);
  const CollisionShape& sh = model_.shapes()[s];
  return pose_[sh.link] * sh.local.translation();
}

void Kinematics::point_jacobian(int link, const Eigen::Vector3d& x, Eigen::Matrix3Xd& J) const {
  J.setZero(3, model_.dof());
  const auto& links = model_.links();
  for (int j : chain_[link]) {
    const int c = links[j].joint;
    if (links[j].joint_type == JointType::Revolute)
      J.col(c) = axis_w_[j].cross(x - pose_[j].translation());
    else
      J.col(c) = axis_w_[j];
  }
  if (model_.mode() == RobotMode::FreeHand) {
    J.leftCols<3>().setIdentity();
    const Eigen::Vector3d d = x - pose_[0].translation();
    for (int k = 0; k < 3; ++k) J.col(3 + k) = free_jl_.col(k).cross(d);
  }
}

Eigen::Matrix3Xd Kinematics::point_jacobian(int link, const Eigen::Vector3d& x) const {
  Eigen::Matrix3Xd J;
  point_jacobian(link, x, J);
  return J;
}

void Kinematics::angular_jacobian(int link, Eigen::Matrix3Xd& J) const {
  J.setZero(3, model_.dof());
  const auto& links = model_.links();
  for (int j : chain_[link])
    if (links[j].joint_type == JointType::Revolute) J.col(links[j].joint) = axis_w_[j];
  if (model_.mode() == RobotMode::FreeHand) J.middleCols<3>(3) = free_jl_;
}

Eigen::Matrix3Xd Kinematics::angular_jacobian(int link) const {
  Eigen::Matrix3Xd J;
  angular_jacobian(link, J);
  return J;
}

void Kinematics::add_point_gradient(int link, const Eigen::Vector3d& x, const Eigen::Vector3d& n, double s,
                                    Eigen::Ref<Eigen::VectorXd> g) const {
  const auto& links = model_.links();
  for (int j : chain_[link]) {
    const int c = links[j].joint;
    // n . (a x (x - o)) = (x - o) . (n x a)
    if (links[j].joint_type == JointType::Revolute)
      g[c] += s * n.dot(axis_w_[j].cross(x - pose_[j].translation()));
    else
      g[c] += s * n.dot(axis_w_[j]);
  }
  if (model_.mode() == RobotMode::FreeHand) {
    g.head<3>() += s * n;
    const Eigen::Vector3d d = x - pose_[0].translation();
    // n . ((J_l e_k) x d) = (d x n) . J_l e_k
    g.segment<3>(3) += s * (free_jl_.transpose() * d.cross(n));
  }
}

}  // namespace pong::grasp
