// Forward kinematics and Jacobians of a RobotModel (own tree code; tests check it against KDL to 1e-12).
//
//   Kinematics kin(model);
//   kin.update(q);                               // every link pose in the world frame
//   Eigen::Vector3d x = kin.fingertip_centre(0); // index fingertip-sphere centre (world)
//   kin.point_jacobian(link, x, J);              // J = d x / d q (3 x dof) for x fixed on `link`
//
// World frame: the URDF root frame in RobotMode::ArmHand; in RobotMode::FreeHand the palm pose is
// (Exp(r) R0, p0 + t) with q = (t, r, hand joints) (see robot_model.h). Jacobian columns of joints that
// are not ancestors of the link are zero. Revolute column: a x (x - o) (a = world joint axis, o = a point
// on it); prismatic: a; free translation: e_k; free rotation: (J_l(r) e_k) x (x - p_palm), with J_l the
// left Jacobian of SO(3), so the Jacobians are exact derivatives of update() in every mode.
//
// Keeps a reference to the model (which must outlive it) and reusable buffers: cheap to call in a loop,
// not thread-safe (use one Kinematics per thread).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "grasp/robot_model.h"

namespace pong::grasp {

class Kinematics {
 public:
  explicit Kinematics(const RobotModel& model);

  // Throws pong::InputError if q has the wrong size or non-finite entries. q outside the limits is
  // evaluated as given (callers clamp when they need to).
  void update(const Eigen::VectorXd& q);
  const Eigen::VectorXd& q() const { return q_; }
  const RobotModel& model() const { return model_; }

  const Eigen::Isometry3d& link_pose(int link) const { return pose_[link]; }
  const Eigen::Isometry3d& link_pose(const std::string& link) const { return pose_[model_.link_index(link)]; }
  Eigen::Isometry3d shape_pose(int shape) const;  // world pose of a collision shape's frame
  Eigen::Vector3d fingertip_centre(int i) const;  // i: 0 index, 1 middle, 2 ring, 3 thumb (config order)
  const Eigen::Isometry3d& palm_pose() const { return pose_[model_.hand_root()]; }

  // d point / d q for a point fixed on `link`, given in world coordinates. J is resized to 3 x dof.
  void point_jacobian(int link, const Eigen::Vector3d& point_world, Eigen::Matrix3Xd& J) const;
  Eigen::Matrix3Xd point_jacobian(int link, const Eigen::Vector3d& point_world) const;
  // Angular velocity of `link` (world frame) per unit q_dot: 3 x dof.
  void angular_jacobian(int link, Eigen::Matrix3Xd& J) const;
  Eigen::Matrix3Xd angular_jacobian(int link) const;
  // Adds s * n^T d point / dq to g (dof long) without forming J: the collision-gradient kernel.
  void add_point_gradient(int link, const Eigen::Vector3d& point_world, const Eigen::Vector3d& n, double s,
                          Eigen::Ref<Eigen::VectorXd> g) const;

 private:
  const RobotModel& model_;
  Eigen::VectorXd q_;
  std::vector<Eigen::Isometry3d> pose_;
  std::vector<Eigen::Vector3d> axis_w_;    // world joint axis of each link's joint
  std::vector<std::vector<int>> chain_;    // per link: ancestor-or-self links with an actuated joint
  Eigen::Matrix3d free_jl_ = Eigen::Matrix3d::Identity();  // J_l(r) (FreeHand)
};

// SO(3) helpers (rotation vectors, radians).
Eigen::Matrix3d so3_exp(const Eigen::Vector3d& r);
Eigen::Vector3d so3_log(const Eigen::Matrix3d& R);
Eigen::Matrix3d so3_left_jacobian(const Eigen::Vector3d& r);  // omega = J_l(r) r_dot for R = Exp(r) R0

// FreeHand: the (t, r) values that put the palm at `palm_world` given the model's nominal palm pose.
Eigen::Matrix<double, 6, 1> free_palm_coordinates(const RobotModel& model, const Eigen::Isometry3d& palm_world);

}  // namespace pong::grasp
