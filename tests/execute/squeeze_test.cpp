// The balanced squeeze (execute/squeeze.h): the per-finger depths against hand-computed cases, the
// uniform mode's eq. 14 unchanged, the options' round trip through sim.json settings, bad inputs.
#include <gtest/gtest.h>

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
