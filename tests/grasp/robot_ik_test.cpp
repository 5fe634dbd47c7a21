// Fingertip IK: targets from FK of random in-limits q are recovered to < 1e-5 m (hand, FreeHand with the
// palm fixed, arm + hand from a nearby start, arm fixed); unreachable targets give converged = false
// with the residuals, never an exception; bad arguments throw.
#include <gtest/gtest.h>

#include <random>

#include "datasets/core/error.h"
#include "grasp/ik.h"

namespace pong::grasp {
namespace {

Eigen::VectorXd random_q(const RobotModel& m, std::mt19937_64& rng) {
  Eigen::VectorXd q(m.dof());
  for (int k = 0; k < m.dof(); ++k) {
    std::uniform_real_distribution<double> u(std::max(m.lower()[k], -2.5), std::min(m.upper()[k], 2.5));
    q[k] = u(rng);
  }
  return q;
}

Eigen::Matrix3Xd tips(Kinematics& kin, const Eigen::VectorXd& q) {
  kin.update(q);
  Eigen::Matrix3Xd t(3, kin.model().num_fingertips());
  for (int i = 0; i < t.cols(); ++i) t.col(i) = kin.fingertip_centre(i);
  return t;
}

TEST(RobotIk, HandRecoversRandomTargets) {
  const RobotModel m = RobotModel::load(default_hand_urdf());
  Kinematics kin(m);
  std::mt19937_64 rng(21);
  int converged = 0;
  const int trials = 30;
  for (int t = 0; t < trials; ++t) {
    const Eigen::Matrix3Xd target = tips(kin, random_q(m, rng));
    const IkResult r = solve_fingertip_ik(kin, target, m.home());
    if (r.converged) {
      ++converged;
      EXPECT_LT(r.max_residual, 1e-5);
      EXPECT_TRUE(((r.q - m.lower()).array() >= 0).all() && ((m.upper() - r.q).array() >= 0).all());
    }
  }
  // Each finger has 4 joints for 3 coordinates; from the home pose DLS may end in a joint-limit local
  // minimum for a few targets, but the large majority must converge.
  EXPECT_GE(converged, trials * 9 / 10) << converged << " / " << trials;
}

TEST(RobotIk, FreeHandWithPalmFixed) {
  RobotModel m = RobotModel::load(default_hand_urdf(), RobotConfig::defaults(), RobotMode::FreeHand);
  Kinematics kin(m);
  std::mt19937_64 rng(22);
  for (int t = 0; t < 10; ++t) {
    Eigen::VectorXd q = random_q(m, rng);
    const Eigen::Matrix3Xd target = tips(kin, q);
    Eigen::VectorXd q0 = m.home();
    q0.head<6>() = q.head<6>();
    IkOptions o;
    o.fix_palm = true;
    const IkResult r = solve_fingertip_ik(kin, target, q0, o);
    EXPECT_LT(r.max_residual, 1e-5) << r.reason;
    EXPECT_EQ((r.q.head<6>() - q.head<6>()).norm(), 0);
  }
}

TEST(RobotIk, ArmHandFromNearbyStart) {
  const RobotModel m = RobotModel::load(default_urdf());
  Kinematics kin(m);
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> noise(-0.2, 0.2);
  for (int t = 0; t < 10; ++t) {
    const Eigen::VectorXd q = random_q(m, rng);
    const Eigen::Matrix3Xd target = tips(kin, q);
    Eigen::VectorXd q0 = q;
    for (int k = 0; k < m.dof(); ++k) q0[k] += noise(rng);
    const IkResult r = solve_fingertip_ik(kin, target, q0);
    EXPECT_TRUE(r.converged) << r.reason << " " << r.max_residual;
    EXPECT_LT(r.max_residual, 1e-5);
  }
}

TEST(RobotIk, ArmFixed) {
  const RobotModel m = RobotModel::load(default_urdf());
  Kinematics kin(m);
  std::mt19937_64 rng(24);
  Eigen::VectorXd q = m.home();
  const Eigen::VectorXd qh = random_q(m, rng);
  q.tail(16) = qh.tail(16);
  const IkOptions o{.fix_arm = true};
  const IkResult r = solve_fingertip_ik(kin, tips(kin, q), m.home(), o);
  EXPECT_EQ((r.q.head(7) - m.home().head(7)).norm(), 0);
  EXPECT_LT(r.max_residual, 1e-5) << r.reason;
}

TEST(RobotIk, UnreachableTargetsReportResidual) {
  const RobotModel m = RobotModel::load(default_hand_urdf());
  Kinematics kin(m);
  Eigen::Matrix3Xd target = tips(kin, m.home());
  target.col(1) += Eigen::Vector3d(0, 0, 0.5);  // the middle tip 50 cm away
  IkResult r;
  ASSERT_NO_THROW(r = solve_fingertip_ik(kin, target, m.home()));
  EXPECT_FALSE(r.converged);
  EXPECT_GT(r.residuals[1], 0.3);
  EXPECT_LT(r.residuals[0], 1e-5);  // the other fingers still reach theirs
  EXPECT_FALSE(r.reason.empty());
}

TEST(RobotIk, BadArguments) {
  const RobotModel m = RobotModel::load(default_hand_urdf());
  Kinematics kin(m);
  EXPECT_THROW(solve_fingertip_ik(kin, Eigen::Matrix3Xd::Zero(3, 3), m.home()), InputError);
  Eigen::Matrix3Xd t = Eigen::Matrix3Xd::Zero(3, 4);
  t(0, 2) = std::nan("");
  EXPECT_THROW(solve_fingertip_ik(kin, t, m.home()), InputError);
  EXPECT_THROW(solve_fingertip_ik(kin, Eigen::Matrix3Xd::Zero(3, 4), Eigen::VectorXd::Zero(3)), InputError);
}

}  // namespace
}  // namespace pong::grasp
