// The balanced squeeze (execute/squeeze.h): the per-finger depths against hand-computed cases, the
// uniform mode's eq. 14 unchanged, the options' round trip through sim.json settings, bad inputs.
#include <gtest/gtest.h>

#include <random>

#include <Eigen/Cholesky>
#include <cmath>
#include <filesystem>
#include <unistd.h>

#include "datasets/core/error.h"
#include "execute/grasp_input.h"
#include "execute/simulation.h"
#include "execute/squeeze.h"
#include "test_grasps.h"

namespace fs = std::filesystem;
using namespace pong::execute;

namespace {

double vertical(const std::vector<Eigen::Vector3d>& n, const std::vector<double>& k, const std::vector<double>& d) {
  double g = 0;
  for (size_t i = 0; i < n.size(); ++i) g += k[i] * d[i] * n[i].z();
  return g;
}

}  // namespace

TEST(ExecuteBalancedSqueeze, AlreadyUpwardNetPushKeepsEq14) {
  // Two side contacts and one from below: the uniform squeeze pushes up already.
  const std::vector<Eigen::Vector3d> n = {{1, 0, 0}, {-1, 0, 0}, Eigen::Vector3d(0, 0.6, 0.8)};
  bool balanced = false;
  const std::vector<double> d = balanced_depths(n, {1, 1, 1}, SqueezeSpec{}, &balanced);
  EXPECT_TRUE(balanced);
  for (double x : d) EXPECT_DOUBLE_EQ(x, 0.01);
}

TEST(ExecuteBalancedSqueeze, DownwardContactIsSqueezedLessUntilTheNetPushIsLevel) {
  // Contact 0 presses down at 45 deg, contact 1 lifts at 30 deg, contact 2 is level; equal stiffness.
  const double s = std::sqrt(0.5);
  const std::vector<Eigen::Vector3d> n = {{s, 0, -s}, Eigen::Vector3d(-std::cos(M_PI / 6), 0, 0.5), {0, 1, 0}};
  const std::vector<double> k = {1, 1, 1};
  bool balanced = false;
  const std::vector<double> d = balanced_depths(n, k, SqueezeSpec{}, &balanced);
  EXPECT_TRUE(balanced);
  EXPECT_NEAR(vertical(n, k, d), 0, 1e-12);
  // KKT by hand (no bound active): d = d0 + lambda n_z with sum n_z d = 0 ->
  // lambda = -d0 (n_z0 + n_z1) / (n_z0^2 + n_z1^2) = -0.01 (0.5 - 0.7071) / 0.75.
  const double lambda = -0.01 * (0.5 - s) / 0.75;
  EXPECT_NEAR(d[0], 0.01 - lambda * s, 1e-9);
  EXPECT_NEAR(d[1], 0.01 + lambda * 0.5, 1e-9);
  EXPECT_DOUBLE_EQ(d[2], 0.01);  // a level contact keeps eq. 14
}

TEST(ExecuteBalancedSqueeze, StiffnessWeightsTheBalanceAndBoundsHold) {
  // Opposite normals, the downward finger 4x stiffer: it is squeezed less than the other, in the bounds.
  const double s = std::sqrt(0.5);
  const std::vector<Eigen::Vector3d> n = {{s, 0, -s}, {-s, 0, s}};
  const std::vector<double> k = {4, 1};
  SqueezeSpec spec;
  bool balanced = false;
  const std::vector<double> d = balanced_depths(n, k, spec, &balanced);
  EXPECT_TRUE(balanced);
  EXPECT_GE(vertical(n, k, d), -1e-12);
  for (double x : d) {
    EXPECT_GE(x, spec.min_fraction * spec.depth_m - 1e-15);
    EXPECT_LE(x, spec.max_fraction * spec.depth_m + 1e-15);
  }
  EXPECT_LT(d[0], d[1]);
}

TEST(ExecuteBalancedSqueeze, TopEdgeGraspCannotBeBalancedAndSaysSo) {
  // Every inward normal points down (a grasp on the top edges): the least downward squeeze is used.
  const std::vector<Eigen::Vector3d> n = {Eigen::Vector3d(0.8, 0, -0.6), Eigen::Vector3d(-0.8, 0, -0.6)};
  SqueezeSpec spec;
  bool balanced = true;
  const std::vector<double> d = balanced_depths(n, {1, 1}, spec, &balanced);
  EXPECT_FALSE(balanced);
  for (double x : d) EXPECT_NEAR(x, spec.min_fraction * spec.depth_m, 1e-15);
}

TEST(ExecuteBalancedSqueeze, BadInputsAreRefused) {
  const std::vector<Eigen::Vector3d> n = {{1, 0, 0}, {-1, 0, 0}};
  EXPECT_THROW(balanced_depths(n, {1}, SqueezeSpec{}), pong::InputError);
  EXPECT_THROW(balanced_depths(n, {1, 0}, SqueezeSpec{}), pong::InputError);
  EXPECT_THROW(balanced_depths({Eigen::Vector3d(NAN, 0, 0), {-1, 0, 0}}, {1, 1}, SqueezeSpec{}), pong::InputError);
  SqueezeSpec bad;
  bad.min_fraction = 1.5;
  EXPECT_THROW(balanced_depths(n, {1, 1}, bad), pong::InputError);
  EXPECT_THROW(parse_squeeze_mode("gentle"), pong::InputError);
  EXPECT_THROW(PickupOptions::from_json(pong::Json{{"squeeze_mode", "gentle"}}), pong::InputError);
  EXPECT_THROW(PickupOptions::from_json(pong::Json{{"squeeze_mode", 1}}), pong::InputError);
  PickupOptions o;
  o.squeeze_max_fraction = 0.5;
  EXPECT_THROW(o.check(), pong::InputError);
}

TEST(ExecuteBalancedSqueeze, ModeRoundTripsThroughTheSettings) {
  PickupOptions o;
  o.squeeze_mode = SqueezeMode::Balanced;
  o.squeeze_min_fraction = 0.1;
  const PickupOptions back = PickupOptions::from_json(o.to_json());
  EXPECT_EQ(back.squeeze_mode, SqueezeMode::Balanced);
  EXPECT_DOUBLE_EQ(back.squeeze_min_fraction, 0.1);
  EXPECT_EQ(o.to_json()["squeeze_mode"], "balanced");
}

TEST(ExecuteBalancedSqueeze, SphereGraspTargetsFollowTheDepths) {
  // The test grasp from above a sphere: fingertips on the upper half, so the uniform push is downward and
  // the balanced one is level (or the least downward within the bounds); each target moves d_i along n_i.
  const fs::path dir = fs::temp_directory_path() / ("pong_squeeze_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const auto tg = test_support::make_sphere_grasp(dir);
  const GraspsFile f = read_grasps_file(tg.grasps_json);
  std::unique_ptr<pong::grasp::RobotModel> h0, h1;
  SqueezeSpec spec;
  const PreparedGrasp u = prepare_grasp(f, f.grasps[0], load_convex_pieces(tg.hulls), tg.mass_kg, spec, h0);
  spec.mode = SqueezeMode::Balanced;
  const PreparedGrasp b = prepare_grasp(f, f.grasps[0], load_convex_pieces(tg.hulls), tg.mass_kg, spec, h1);
  ASSERT_EQ(b.squeeze.depths_m.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    EXPECT_DOUBLE_EQ(u.squeeze.depths_m[i], 0.01);
    EXPECT_GT(u.squeeze.stiffness_rel[i], 0);
    EXPECT_NEAR((b.squeeze.tip_targets_world[i] - b.squeeze.tip_centres_world[i]).norm(), b.squeeze.depths_m[i], 1e-12);
  }
  EXPECT_GE(b.squeeze.net_force_rel.z(), std::min(0.0, u.squeeze.net_force_rel.z()) - 1e-12);
  if (b.squeeze.balanced) {
    EXPECT_GE(b.squeeze.net_force_rel.z(), -1e-9);
  }
  fs::remove_all(dir);
}

// ---- the holding squeeze (execute/holding_forces.h) -------------------------------------------------------

namespace {

// The largest |f_t| / (mu f_n) over the contacts, and the net force and moment about c.
struct Statics {
  double friction_use = 0;
  Eigen::Vector3d force = Eigen::Vector3d::Zero(), moment = Eigen::Vector3d::Zero();
};
Statics statics(const HoldingForces& h, const std::vector<Eigen::Vector3d>& p, const std::vector<Eigen::Vector3d>& n,
                const Eigen::Vector3d& c, double mu) {
  Statics s;
  for (size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector3d f = h.forces_world[i];
    const double fn = f.dot(n[i]);
    s.friction_use = std::max(s.friction_use, (f - fn * n[i]).norm() / (mu * fn));
    s.force += f;
    s.moment += (p[i] - c).cross(f);
  }
  return s;
}

}  // namespace

TEST(ExecuteHoldingSqueeze, SidePinchCarriesTheWeightOnFriction) {
  // Two opposed contacts on the side faces of a 6 cm box, level with its centre: each carries half the
  // weight by friction, with half the grip as its normal force; the reserve is mu' A / 2 - m g / 2, up to
  // the pyramid's facet orientation (cos(pi / m) of the tangential force).
  const std::vector<Eigen::Vector3d> p = {{0.03, 0, 0}, {-0.03, 0, 0}}, n = {{-1, 0, 0}, {1, 0, 0}};
  HoldingForcesSpec spec;
  spec.mass_kg = 0.5;
  spec.mu = 0.7;
  spec.total_normal_N = 20;
  const HoldingForces h = holding_forces(p, n, Eigen::Vector3d::Zero(), spec);
  ASSERT_TRUE(h.solved);
  EXPECT_TRUE(h.holds);
  const double w = spec.mass_kg * spec.gravity_m_s2, mu_in = spec.mu * std::cos(M_PI / spec.facets);
  EXPECT_NEAR(h.normal_N[0], 10, 1e-7);
  EXPECT_NEAR(h.normal_N[1], 10, 1e-7);
  EXPECT_NEAR(h.forces_world[0].z(), w / 2, 1e-7);
  EXPECT_LE(h.margin_N, mu_in * 10 - std::cos(M_PI / spec.facets) * w / 2 + 1e-7);
  EXPECT_GE(h.margin_N, mu_in * 10 - w / 2 - 1e-7);
  const Statics s = statics(h, p, n, Eigen::Vector3d::Zero(), spec.mu);
  EXPECT_NEAR((s.force - Eigen::Vector3d(0, 0, w)).norm(), 0, 1e-7);
  EXPECT_NEAR(s.moment.norm(), 0, 1e-8);
  EXPECT_LT(s.friction_use, 1);
}

TEST(ExecuteHoldingSqueeze, FourContactsBalanceTheMomentOfAnOffCentreWeight) {
  // Thumb on one side face, three fingers on the other, centre of mass 2 cm off the contacts' centroid
  // along the fingers' row: the normal forces must be shared unevenly to cancel the weight's moment, which
  // the uniform squeeze (equal normal forces) does not do.
  const std::vector<Eigen::Vector3d> p = {{0.03, 0.04, 0.01}, {0.03, 0, 0.01}, {0.03, -0.04, 0.01}, {-0.03, 0, 0.0}};
  const std::vector<Eigen::Vector3d> n = {{-1, 0, 0}, {-1, 0, 0}, {-1, 0, 0}, {1, 0, 0}};
  const Eigen::Vector3d com(0, 0.02, -0.01);
  HoldingForcesSpec spec;
  spec.mass_kg = 0.45;
  spec.total_normal_N = 24;
  const HoldingForces h = holding_forces(p, n, com, spec);
  ASSERT_TRUE(h.solved);
  EXPECT_TRUE(h.holds);
  const Statics s = statics(h, p, n, com, spec.mu);
  EXPECT_NEAR((s.force - Eigen::Vector3d(0, 0, spec.mass_kg * spec.gravity_m_s2)).norm(), 0, 1e-7);
  EXPECT_NEAR(s.moment.norm(), 0, 1e-8);
  EXPECT_LT(s.friction_use, 1);
  double sum = 0;
  for (double a : h.normal_N) sum += a;
  EXPECT_NEAR(sum, 24, 1e-7);
  // The box pushes back on the finger side as hard as the thumb pushes: 12 N each side.
  EXPECT_NEAR(h.normal_N[3], 12, 1e-6);
}

TEST(ExecuteHoldingSqueeze, TooWeakAGripIsReportedAsNotHolding) {
  // mu A = 0.7 x 4 N < m g = 4.9 N: the LP still solves (the reserve is negative) and says it does not hold.
  const std::vector<Eigen::Vector3d> p = {{0.03, 0, 0}, {-0.03, 0, 0}}, n = {{-1, 0, 0}, {1, 0, 0}};
  HoldingForcesSpec spec;
  spec.mass_kg = 0.5;
  spec.total_normal_N = 4;
  const HoldingForces h = holding_forces(p, n, Eigen::Vector3d::Zero(), spec);
  ASSERT_TRUE(h.solved);
  EXPECT_FALSE(h.holds);
  EXPECT_LT(h.margin_N, 0);
}

TEST(ExecuteHoldingSqueeze, BadInputsAreRefused) {
  const std::vector<Eigen::Vector3d> p = {{0.03, 0, 0}, {-0.03, 0, 0}}, n = {{-1, 0, 0}, {1, 0, 0}};
  HoldingForcesSpec spec;
  spec.mass_kg = 0.5;
  spec.total_normal_N = 10;
  EXPECT_THROW(holding_forces({p[0]}, n, Eigen::Vector3d::Zero(), spec), pong::InputError);
  EXPECT_THROW(holding_forces(p, {n[0], Eigen::Vector3d(NAN, 0, 0)}, Eigen::Vector3d::Zero(), spec), pong::InputError);
  EXPECT_THROW(holding_forces(p, n, Eigen::Vector3d(NAN, 0, 0), spec), pong::InputError);
  HoldingForcesSpec bad = spec;
  bad.mass_kg = 0;
  EXPECT_THROW(holding_forces(p, n, Eigen::Vector3d::Zero(), bad), pong::InputError);
  bad = spec;
  bad.total_normal_N = -1;
  EXPECT_THROW(holding_forces(p, n, Eigen::Vector3d::Zero(), bad), pong::InputError);
  bad = spec;
  bad.facets = 2;
  EXPECT_THROW(holding_forces(p, n, Eigen::Vector3d::Zero(), bad), pong::InputError);
  SqueezeSpec s;
  s.mode = SqueezeMode::Holding;  // no mass / centre of mass
  EXPECT_THROW(s.check(), pong::InputError);
  EXPECT_EQ(parse_squeeze_mode("holding"), SqueezeMode::Holding);
}

TEST(ExecuteHoldingSqueeze, CompliantLoadResponseIsARigidDisplacementInEquilibrium) {
  // Four contacts of unequal, anisotropic stiffness around an off-centre centre of mass: the force changes
  // must carry m a with no moment about c, and come from one rigid twist of the object (df_i = K_i B_i delta).
  const std::vector<Eigen::Vector3d> p = {{0.03, 0.04, 0.01}, {0.03, 0, 0.02}, {0.03, -0.04, 0.01}, {-0.03, 0, 0.0}};
  const Eigen::Vector3d c(0.005, 0.01, -0.02), a(7.4, -4.7, 2.7);
  std::vector<Eigen::Matrix3d> k;
  for (int i = 0; i < 4; ++i) {
    Eigen::Matrix3d m = Eigen::Matrix3d::Identity() * (300 + 50 * i);
    m(0, 1) = m(1, 0) = 40.0 * (i - 1);
    m(2, 2) += 100;
    k.push_back(m);
  }
  const double mass = 0.45;
  const std::vector<Eigen::Vector3d> df = compliant_load_response(p, c, k, mass, a);
  ASSERT_EQ(df.size(), 4u);
  Eigen::Vector3d force = Eigen::Vector3d::Zero(), moment = Eigen::Vector3d::Zero();
  for (int i = 0; i < 4; ++i) {
    force += df[i];
    moment += (p[i] - c).cross(df[i]);
  }
  EXPECT_NEAR((force - mass * a).norm(), 0, 1e-9);
  EXPECT_NEAR(moment.norm(), 0, 1e-9);
  // One twist (u, w): contact i moved by u_i = K_i^-1 df_i = u + w x (p_i - c). Recover (u, w) from two
  // contacts' displacements and check the other two.
  std::vector<Eigen::Vector3d> u;
  for (int i = 0; i < 4; ++i) u.push_back(k[i].ldlt().solve(df[i]));
  Eigen::Matrix<double, 12, 6> A;
  Eigen::Matrix<double, 12, 1> b;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d r = p[i] - c;
    Eigen::Matrix3d rx;
    rx << 0, -r.z(), r.y(), r.z(), 0, -r.x(), -r.y(), r.x(), 0;
    A.block<3, 3>(3 * i, 0).setIdentity();
    A.block<3, 3>(3 * i, 3) = -rx;
    b.segment<3>(3 * i) = u[i];
  }
  const Eigen::Matrix<double, 6, 1> twist = A.colPivHouseholderQr().solve(b);
  EXPECT_LT((A * twist - b).norm(), 1e-9 * b.norm());
}

TEST(ExecuteHoldingSqueeze, ShakeRobustGripKeepsEveryLoadCaseInsideTheCones) {
  // The side pinch of a 0.5 kg box, shaken by up to (7.4, 4.7, 2.7) m/s^2: at each of the box's 8 vertices
  // the planned forces plus the compliant response must stay inside the pyramids with the reported reserve,
  // which is smaller than the static one; by hand, the worst vertex takes m a_x / 2 off one contact's normal
  // force and adds m (g + a_z) / 2, m a_y / 2 to its tangential load.
  const std::vector<Eigen::Vector3d> p = {{0.03, 0, 0}, {-0.03, 0, 0}}, n = {{-1, 0, 0}, {1, 0, 0}};
  const std::vector<Eigen::Matrix3d> k(2, Eigen::Matrix3d::Identity() * 400);
  HoldingForcesSpec spec;
  spec.mass_kg = 0.5;
  spec.total_normal_N = 30;
  const HoldingForces still = holding_forces(p, n, Eigen::Vector3d::Zero(), spec);
  spec.accel_box_m_s2 = Eigen::Vector3d(7.4, 4.7, 2.7);
  const HoldingForces h = holding_forces(p, n, Eigen::Vector3d::Zero(), spec, k);
  ASSERT_TRUE(h.solved && still.solved);
  EXPECT_TRUE(h.holds);
  EXPECT_LT(h.margin_N, still.margin_N - 1);
  EXPECT_GE(h.static_margin_N, h.margin_N);
  const double mu_in = spec.mu * std::cos(M_PI / spec.facets), m = spec.mass_kg;
  const double tangential = std::hypot(m * (spec.gravity_m_s2 + 2.7) / 2, m * 4.7 / 2);
  const double worst_normal = 15 - m * 7.4 / 2;
  EXPECT_LE(h.margin_N, mu_in * worst_normal - std::cos(M_PI / spec.facets) * tangential + 1e-6);
  EXPECT_GE(h.margin_N, mu_in * worst_normal - tangential - 1e-6);
  double min_slack = 1e9;
  for (int v = 0; v < 8; ++v) {
    const Eigen::Vector3d a((v & 1 ? 1 : -1) * 7.4, (v & 2 ? 1 : -1) * 4.7, (v & 4 ? 1 : -1) * 2.7);
    const std::vector<Eigen::Vector3d> df = compliant_load_response(p, Eigen::Vector3d::Zero(), k, m, a);
    for (int i = 0; i < 2; ++i) {
      const Eigen::Vector3d f = h.forces_world[i] + df[i];
      const double fn = f.dot(n[i]);
      // The cone's slack mu fn - |f_t| bounds the pyramid's from above.
      min_slack = std::min(min_slack, spec.mu * fn - (f - fn * n[i]).norm());
      // The pyramid's facets see at least cos(pi / m) of the tangential force.
      EXPECT_GE(mu_in * fn - std::cos(M_PI / spec.facets) * (f - fn * n[i]).norm(), h.margin_N - 1e-6)
          << "vertex " << v << " contact " << i;
    }
  }
  EXPECT_GT(min_slack, 0);
}

TEST(ExecuteHoldingSqueeze, RobustGripWithTorqueLimitsMeetsEveryConstraintOnRandomGrasps) {
  // Random four-contact grasps around a box (seeded): whenever the LP solves, the planned forces carry the
  // weight with no moment, respect the torque limits, and every load case (the 8 box vertices and a = 0)
  // keeps each contact inside its pyramid with the reported reserve.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  int solved = 0;
  for (int trial = 0; trial < 40; ++trial) {
    std::vector<Eigen::Vector3d> p, n;
    std::vector<Eigen::Matrix3d> k;
    std::vector<Eigen::Matrix3Xd> jac(4, Eigen::Matrix3Xd::Zero(3, 16));
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector3d dir = Eigen::Vector3d(u(rng), u(rng), 0.5 * u(rng)).normalized();
      p.push_back(0.04 * dir);
      n.push_back((-dir + 0.3 * Eigen::Vector3d(u(rng), u(rng), u(rng))).normalized());
      Eigen::Matrix3d a = Eigen::Matrix3d::Random() * 0.05;
      jac[i].block<3, 3>(0, 4 * i) = a + 0.04 * Eigen::Matrix3d::Identity();
      const Eigen::Matrix3Xd ji = jac[i];
      k.push_back((ji * ji.transpose()).inverse());
    }
    HoldingForcesSpec spec;
    spec.mass_kg = 0.3;
    spec.total_normal_N = 40;
    spec.accel_box_m_s2 = Eigen::Vector3d(7.4, 4.7, 3.7);
    spec.torque_limit_Nm.assign(16, 0.56);
    const HoldingForces h = holding_forces(p, n, Eigen::Vector3d::Zero(), spec, k, jac);
    if (!h.solved) continue;
    ++solved;
    const Statics st = statics(h, p, n, Eigen::Vector3d::Zero(), spec.mu);
    EXPECT_NEAR((st.force - Eigen::Vector3d(0, 0, spec.mass_kg * spec.gravity_m_s2)).norm(), 0, 1e-6) << trial;
    EXPECT_NEAR(st.moment.norm(), 0, 1e-7) << trial;
    EXPECT_LE(h.planned_normal_N, spec.total_normal_N + 1e-6);
    for (double t : h.joint_torque_Nm) EXPECT_LE(std::abs(t), 0.56 + 1e-6) << trial;
    const double mu_in = spec.mu * std::cos(M_PI / spec.facets), cf = std::cos(M_PI / spec.facets);
    for (int v = 0; v < 9; ++v) {
      const Eigen::Vector3d a = v == 8 ? Eigen::Vector3d::Zero()
                                       : Eigen::Vector3d((v & 1 ? 1 : -1) * 7.4, (v & 2 ? 1 : -1) * 4.7, (v & 4 ? 1 : -1) * 3.7);
      const std::vector<Eigen::Vector3d> df = compliant_load_response(p, Eigen::Vector3d::Zero(), k, spec.mass_kg, a);
      for (int i = 0; i < 4; ++i) {
        const Eigen::Vector3d f = h.forces_world[i] + df[i];
        const double fn = f.dot(n[i]);
        EXPECT_GE(mu_in * fn - cf * (f - fn * n[i]).norm(), h.margin_N - 1e-6) << trial << " vertex " << v << " contact " << i;
      }
    }
    EXPECT_GE(h.static_margin_N, h.margin_N - 1e-9);
  }
  EXPECT_GT(solved, 30);
}

TEST(ExecuteHoldingSqueeze, JointTorqueLimitsCapTheGrip) {
  // Each contact driven by one joint whose column pushes along the inward normal with a 5 cm lever:
  // tau_i = 0.05 a_i <= 0.25 N m caps each normal force at 5 N, so the 30 N grip becomes 10 N.
  const std::vector<Eigen::Vector3d> p = {{0.03, 0, 0}, {-0.03, 0, 0}}, n = {{-1, 0, 0}, {1, 0, 0}};
  std::vector<Eigen::Matrix3Xd> jac(2, Eigen::Matrix3Xd::Zero(3, 2));
  jac[0].col(0) = 0.05 * n[0];
  jac[1].col(1) = 0.05 * n[1];
  HoldingForcesSpec spec;
  spec.mass_kg = 0.2;
  spec.total_normal_N = 30;
  spec.torque_limit_Nm = {0.25, 0.25};
  const HoldingForces h = holding_forces(p, n, Eigen::Vector3d::Zero(), spec, {}, jac);
  ASSERT_TRUE(h.solved);
  EXPECT_TRUE(h.holds);
  EXPECT_NEAR(h.planned_normal_N, 10, 1e-6);
  ASSERT_EQ(h.joint_torque_Nm.size(), 2u);
  for (double t : h.joint_torque_Nm) EXPECT_LE(std::abs(t), 0.25 + 1e-9);
  const double w = spec.mass_kg * spec.gravity_m_s2, mu_in = spec.mu * std::cos(M_PI / spec.facets);
  EXPECT_GE(h.margin_N, mu_in * 5 - w / 2 - 1e-7);
  EXPECT_LE(h.margin_N, mu_in * 5 - std::cos(M_PI / spec.facets) * w / 2 + 1e-7);
  // Bad inputs: limits without Jacobians, a wrong column count, a negative box, a box without stiffnesses.
  EXPECT_THROW(holding_forces(p, n, Eigen::Vector3d::Zero(), spec), pong::InputError);
  HoldingForcesSpec bad = spec;
  bad.torque_limit_Nm = {0.25};
  EXPECT_THROW(holding_forces(p, n, Eigen::Vector3d::Zero(), bad, {}, jac), pong::InputError);
  bad = spec;
  bad.torque_limit_Nm = {0.25, 0};
  EXPECT_THROW(holding_forces(p, n, Eigen::Vector3d::Zero(), bad, {}, jac), pong::InputError);
  bad = spec;
  bad.torque_limit_Nm.clear();
  bad.accel_box_m_s2 = Eigen::Vector3d(-1, 0, 0);
  EXPECT_THROW(holding_forces(p, n, Eigen::Vector3d::Zero(), bad), pong::InputError);
  bad.accel_box_m_s2 = Eigen::Vector3d(1, 0, 0);
  EXPECT_THROW(holding_forces(p, n, Eigen::Vector3d::Zero(), bad), pong::InputError);
}

TEST(ExecuteHoldingSqueeze, SphereGraspSetPointsProduceThePlannedForces) {
  // The P control's spring model: a fingertip blocked at its centre pushes with K_p (J J^T)^-1 (target -
  // centre). The set-points of the holding squeeze must give back the LP's forces; the recorded depths are
  // their normal parts.
  const fs::path dir = fs::temp_directory_path() / ("pong_holding_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const auto tg = test_support::make_sphere_grasp(dir);
  const GraspsFile f = read_grasps_file(tg.grasps_json);
  std::unique_ptr<pong::grasp::RobotModel> h0;
  PickupOptions o;
  o.squeeze_mode = SqueezeMode::Holding;
  const PreparedGrasp g = prepare_grasp(f, f.grasps[0], load_convex_pieces(tg.hulls), tg.mass_kg, o.squeeze_spec(), h0);
  const SqueezeTargets& s = g.squeeze;
  ASSERT_TRUE(s.holding.solved);
  ASSERT_EQ(s.holding.forces_world.size(), 4u);
  ASSERT_EQ(s.compliance_rel.size(), 4u);
  Eigen::Vector3d net = Eigen::Vector3d::Zero();
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d dx = s.tip_targets_world[i] - s.tip_centres_world[i];
    EXPECT_NEAR(s.depths_m[i], s.normals_world[i].dot(dx), 1e-12);
    // The compliance is the one whose normal part the recorded stiffness inverts ...
    EXPECT_NEAR(s.normals_world[i].dot(s.compliance_rel[i] * s.normals_world[i]) * s.stiffness_rel[i], 1, 1e-9);
    // ... and the set-point's push is the planned force, tangential part included.
    const Eigen::Vector3d push = o.model.kp_hand * s.compliance_rel[i].ldlt().solve(dx);
    EXPECT_NEAR((push - s.holding.forces_world[i]).norm(), 0, 1e-6 * (1 + s.holding.forces_world[i].norm()));
    net += s.holding.forces_world[i];
  }
  EXPECT_NEAR((net / o.model.kp_hand - s.net_force_rel).norm(), 0, 1e-12);
  EXPECT_NEAR(net.z(), tg.mass_kg * kGravity_m_s2, 1e-6);
  fs::remove_all(dir);
}
