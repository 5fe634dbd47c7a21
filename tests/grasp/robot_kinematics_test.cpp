// Robot model + kinematics: the robot.md check values, our FK / Jacobians against KDL on random q
// (to 1e-12) and against central finite differences, the FreeHand parameterisation, and bad input.
#include <gtest/gtest.h>

#include <kdl/jntarray.hpp>
#include <kdl/treefksolverpos_recursive.hpp>
#include <kdl/treejnttojacsolver.hpp>
#include <kdl_parser/kdl_parser.hpp>
#include <map>
#include <random>

#include "datasets/core/error.h"
#include "grasp/kinematics.h"
#include "grasp/robot_model.h"

namespace pong::grasp {
namespace {

RobotModel arm_hand() { return RobotModel::load(default_urdf(), RobotConfig::from_file(default_robot_config())); }

Eigen::VectorXd random_q(const RobotModel& m, std::mt19937_64& rng) {
  Eigen::VectorXd q(m.dof());
  for (int k = 0; k < m.dof(); ++k) {
    std::uniform_real_distribution<double> u(std::max(m.lower()[k], -3.0), std::min(m.upper()[k], 3.0));
    q[k] = u(rng);
  }
  return q;
}

TEST(RobotModel, JointOrderAndLimits) {
  const RobotModel m = arm_hand();
  ASSERT_EQ(m.dof(), 23);
  for (int k = 0; k < 7; ++k) EXPECT_EQ(m.joint_names()[k], "fr3_joint" + std::to_string(k + 1));
  for (int k = 0; k < 16; ++k) EXPECT_EQ(m.joint_names()[7 + k], "joint_" + std::to_string(k) + ".0");
  EXPECT_DOUBLE_EQ(m.lower()[3], -2.7478);
  EXPECT_DOUBLE_EQ(m.upper()[5], 4.2094);
  EXPECT_DOUBLE_EQ(m.velocity()[0], 2.0);
  EXPECT_DOUBLE_EQ(m.effort()[4], 12);
  EXPECT_DOUBLE_EQ(m.lower()[m.joint_index("joint_12.0")], 0.263);
  EXPECT_DOUBLE_EQ(m.effort()[m.joint_index("joint_3.0")], 0.7);
  EXPECT_EQ(m.num_fingertips(), 4);
  EXPECT_DOUBLE_EQ(m.fingertip_radius(), 0.012);
  EXPECT_GE(m.camera_link(), 0);
  // Margins (FRoGGeR): palm 1 cm, base 1 cm, proximal/medial 5 mm, distal 2 mm, arm 1 cm.
  EXPECT_DOUBLE_EQ(m.links()[m.link_index("palm_link")].margin, 0.01);
  EXPECT_DOUBLE_EQ(m.links()[m.link_index("link_9.0")].margin, 0.005);
  EXPECT_DOUBLE_EQ(m.links()[m.link_index("link_15.0")].margin, 0.002);
  EXPECT_DOUBLE_EQ(m.links()[m.link_index("fr3_link3")].margin, 0.01);
  const auto h = m.hand_joints();
  EXPECT_FALSE(h[6]);
  EXPECT_TRUE(h[7]);
  const RobotModel hand = RobotModel::load(default_hand_urdf(), RobotConfig::from_file(default_robot_config()));
  EXPECT_EQ(hand.dof(), 16);
  const RobotModel free = RobotModel::load(default_urdf(), RobotConfig::defaults(), RobotMode::FreeHand);
  EXPECT_EQ(free.dof(), 22);
  EXPECT_EQ(free.joint_names()[0], "joint_0.0");
  EXPECT_EQ(free.links()[0].name, "palm_link");
}

TEST(RobotModel, SelfPairsExcludeAdjacentAndConfigured) {
  const RobotModel m = arm_hand();
  auto has_pair = [&](const std::string& a, const std::string& b) {
    const int la = m.link_index(a), lb = m.link_index(b);
    for (auto [s, t] : m.self_pairs()) {
      const int x = m.shapes()[s].link, y = m.shapes()[t].link;
      if ((x == la && y == lb) || (x == lb && y == la)) return true;
    }
    return false;
  };
  EXPECT_TRUE(has_pair("link_3.0_tip", "link_7.0_tip"));
  EXPECT_TRUE(has_pair("link_15.0_tip", "palm_link"));
  EXPECT_TRUE(has_pair("link_2.0", "fr3_link5"));
  EXPECT_FALSE(has_pair("link_3.0_tip", "link_3.0"));   // same rigid body
  EXPECT_FALSE(has_pair("link_2.0", "link_3.0"));       // joined by a joint
  EXPECT_FALSE(has_pair("palm_link", "link_12.0"));
  EXPECT_FALSE(has_pair("palm_link", "link_13.0"));     // configured exclusion
  EXPECT_FALSE(has_pair("fr3_link2", "fr3_link5"));     // arm-arm pairs are not checked
}

// robot.md check values: all joints 0 except joint_12.0 = 0.263; tip centres in the palm frame.
TEST(Kinematics, CheckValuesInPalmFrame) {
  for (auto mode : {RobotMode::ArmHand, RobotMode::FreeHand}) {
    const RobotModel m = RobotModel::load(mode == RobotMode::ArmHand ? default_hand_urdf() : default_urdf(),
                                          RobotConfig::defaults(), mode);
    Kinematics kin(m);
    Eigen::VectorXd q = Eigen::VectorXd::Zero(m.dof());
    q[m.joint_index("joint_12.0")] = 0.263;
    kin.update(q);
    const Eigen::Vector3d expected[4] = {{0, 0.05531, 0.13344}, {0, 0, 0.13620}, {0, -0.05531, 0.13344},
                                         {0.02596, 0.16123, -0.08550}};
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector3d x = kin.palm_pose().inverse() * kin.fingertip_centre(i);
      EXPECT_NEAR((x - expected[i]).norm(), 0, 1e-5) << "tip " << i << " " << x.transpose();
    }
  }
}

TEST(Kinematics, MountAndCameraFrames) {
  const RobotModel m = arm_hand();
  Kinematics kin(m);
  Eigen::VectorXd q = m.home();
  kin.update(q);
  const Eigen::Isometry3d conn = kin.link_pose("connector");
  const Eigen::Isometry3d palm_in_conn = conn.inverse() * kin.palm_pose();
  EXPECT_NEAR((palm_in_conn.translation() - Eigen::Vector3d(0.13398, 0, 0.0265)).norm(), 0, 1e-12);
  // rpy (pi, -pi/2, 0): R = Ry(-pi/2) Rx(pi).
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())).toRotationMatrix();
  EXPECT_NEAR((palm_in_conn.linear() - R).norm(), 0, 1e-9);
  const Eigen::Isometry3d cam = conn.inverse() * kin.link_pose(m.camera_link());
  EXPECT_NEAR((cam.translation() - Eigen::Vector3d(-0.05568, 0, 0.021804)).norm(), 0, 1e-12);
  // Flange at the FR3 zero pose: z = 0.333 + 0.316 + 0.384 - 0.107 ... checked against the DH table.
  kin.update(Eigen::VectorXd::Zero(m.dof()));
  const Eigen::Vector3d f = kin.link_pose("fr3_flange").translation();
  EXPECT_NEAR((f - Eigen::Vector3d(0.088, 0, 0.333 + 0.316 + 0.384 - 0.107)).norm(), 0, 1e-12);
}

// Our tree code against KDL on random q (KDL joints mapped by name).
TEST(Kinematics, MatchesKdl) {
  const RobotModel m = arm_hand();
  KDL::Tree tree;
  ASSERT_TRUE(kdl_parser::treeFromFile(default_urdf().string(), tree));
  ASSERT_EQ(static_cast<int>(tree.getNrOfJoints()), m.num_joints());
  std::map<std::string, int> kdl_index;  // joint name -> KDL q_nr
  for (const auto& [name, el] : tree.getSegments()) {
    const auto& seg = GetTreeElementSegment(el);
    if (seg.getJoint().getType() != KDL::Joint::None) kdl_index[seg.getJoint().getName()] = GetTreeElementQNr(el);
  }
  KDL::TreeFkSolverPos_recursive fk(tree);
  KDL::TreeJntToJacSolver jac(tree);
  Kinematics kin(m);
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = random_q(m, rng);
    kin.update(q);
    KDL::JntArray kq(tree.getNrOfJoints());
    for (int k = 0; k < m.num_joints(); ++k) kq(kdl_index.at(m.joint_names()[k])) = q[k];
    for (const auto& link : m.links()) {
      if (link.parent < 0) continue;
      KDL::Frame F;
      ASSERT_GE(fk.JntToCart(kq, F, link.name), 0);
      const Eigen::Isometry3d& T = kin.link_pose(link.name);
      for (int r = 0; r < 3; ++r) {
        EXPECT_NEAR(T.translation()[r], F.p(r), 1e-12) << link.name;
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(T.linear()(r, c), F.M(r, c), 1e-12) << link.name;
      }
      // KDL's Jacobian is for the link origin, reference point at the origin, world axes.
      KDL::Jacobian J(tree.getNrOfJoints());
      ASSERT_GE(jac.JntToJac(kq, J, link.name), 0);
      const Eigen::Matrix3Xd Jp = kin.point_jacobian(kin.model().link_index(link.name), T.translation());
      const Eigen::Matrix3Xd Jw = kin.angular_jacobian(kin.model().link_index(link.name));
      for (int k = 0; k < m.num_joints(); ++k) {
        const int c = kdl_index.at(m.joint_names()[k]);
        for (int r = 0; r < 3; ++r) {
          EXPECT_NEAR(Jp(r, k), J(r, c), 1e-12) << link.name << " " << m.joint_names()[k];
          EXPECT_NEAR(Jw(r, k), J(3 + r, c), 1e-12) << link.name << " " << m.joint_names()[k];
        }
      }
    }
  }
}

// Central finite differences of FK for points fixed on links (ArmHand and FreeHand).
void check_jacobians_fd(const RobotModel& m, uint64_t seed) {
  Kinematics kin(m), kin2(m);
  std::mt19937_64 rng(seed);
  const double h = 1e-6;
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::VectorXd q = random_q(m, rng);
    if (m.mode() == RobotMode::FreeHand) q.segment<3>(3) *= 0.8;  // rotation vectors up to ~2.5 rad
    kin.update(q);
    for (int link = 0; link < static_cast<int>(m.links().size()); ++link) {
      const Eigen::Vector3d local(0.01, -0.02, 0.03);
      const Eigen::Vector3d x = kin.link_pose(link) * local;
      const Eigen::Matrix3Xd J = kin.point_jacobian(link, x);
      const Eigen::Matrix3Xd Jw = kin.angular_jacobian(link);
      Eigen::VectorXd g = Eigen::VectorXd::Zero(m.dof());
      const Eigen::Vector3d n(0.3, -0.5, 0.8);
      kin.add_point_gradient(link, x, n, 2.0, g);
      EXPECT_LT((g - 2.0 * J.transpose() * n).norm(), 1e-12);
      for (int k = 0; k < m.dof(); ++k) {
        Eigen::VectorXd qp = q, qm = q;
        qp[k] += h;
        qm[k] -= h;
        kin2.update(qp);
        const Eigen::Vector3d xp = kin2.link_pose(link) * local;
        const Eigen::Matrix3d Rp = kin2.link_pose(link).linear();
        kin2.update(qm);
        const Eigen::Vector3d xm = kin2.link_pose(link) * local;
        const Eigen::Matrix3d Rm = kin2.link_pose(link).linear();
        EXPECT_LT((J.col(k) - (xp - xm) / (2 * h)).norm(), 1e-8) << m.links()[link].name << " q" << k;
        // omega^ = R_dot R^T
        const Eigen::Matrix3d W = (Rp - Rm) / (2 * h) * kin.link_pose(link).linear().transpose();
        const Eigen::Vector3d w(W(2, 1), W(0, 2), W(1, 0));
        EXPECT_LT((Jw.col(k) - w).norm(), 1e-8) << m.links()[link].name << " q" << k;
      }
    }
  }
}

TEST(Kinematics, JacobiansMatchFiniteDifferences) { check_jacobians_fd(arm_hand(), 11); }

TEST(Kinematics, FreeHandJacobiansMatchFiniteDifferences) {
  RobotModel m = RobotModel::load(default_hand_urdf(), RobotConfig::defaults(), RobotMode::FreeHand);
  Eigen::Isometry3d nom = Eigen::Isometry3d::Identity();
  nom.linear() = so3_exp(Eigen::Vector3d(0.3, -1.2, 0.4));
  nom.translation() = Eigen::Vector3d(0.4, 0.1, 0.2);
  m.set_nominal_palm_pose(nom);
  check_jacobians_fd(m, 13);
}

TEST(Kinematics, FreePalmCoordinatesRoundTrip) {
  RobotModel m = RobotModel::load(default_hand_urdf(), RobotConfig::defaults(), RobotMode::FreeHand);
  Eigen::Isometry3d nom = Eigen::Isometry3d::Identity();
  nom.linear() = so3_exp(Eigen::Vector3d(0.1, 0.2, -0.3));
  m.set_nominal_palm_pose(nom);
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  target.linear() = so3_exp(Eigen::Vector3d(-0.5, 0.7, 1.1));
  target.translation() = Eigen::Vector3d(0.3, -0.2, 0.5);
  Eigen::VectorXd q = m.home();
  q.head<6>() = free_palm_coordinates(m, target);
  Kinematics kin(m);
  kin.update(q);
  EXPECT_LT((kin.palm_pose().matrix() - target.matrix()).norm(), 1e-12);
  EXPECT_LT((so3_left_jacobian(Eigen::Vector3d(1e-6, 0, 0)) - Eigen::Matrix3d::Identity()).norm(), 1e-6);
}

TEST(Kinematics, BadQ) {
  const RobotModel m = arm_hand();
  Kinematics kin(m);
  EXPECT_THROW(kin.update(Eigen::VectorXd::Zero(5)), InputError);
  Eigen::VectorXd q = m.home();
  q[3] = std::nan("");
  EXPECT_THROW(kin.update(q), InputError);
  EXPECT_THROW(kin.link_pose("no_such_link"), InputError);
}

}  // namespace
}  // namespace pong::grasp
