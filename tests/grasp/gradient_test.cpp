// Analytic gradients against central finite differences, degenerate-optimum detection, and the
// invariance of l* and L_fc to the torque reference point and scale.
#include <gtest/gtest.h>

#include <cstdio>
#include <functional>
#include <random>

#include "datasets/core/error.h"
#include "grasp/ferrari_canny.h"
#include "grasp/gaussian_polygon.h"
#include "grasp/min_weight.h"
#include "grasp/pong_bound.h"
#include "grasp/vlp.h"
#include "grasp_test_util.h"

namespace pong::grasp {
namespace {

using testing::case_a;
using testing::case_b;
using testing::case_c;
using testing::random_fc_grasp;

constexpr double kStep = 1e-6;
constexpr double kRelTol = 1e-5;

// Central difference of f with respect to one scalar.
double central(const std::function<double()>& f, double& v, double h = kStep) {
  const double v0 = v;
  v = v0 + h;
  const double fp = f();
  v = v0 - h;
  const double fm = f();
  v = v0;
  return (fp - fm) / (2 * h);
}

// Relative error of an analytic block against its finite-difference block.
double block_rel_err(const Eigen::VectorXd& a, const Eigen::VectorXd& fd, double floor) {
  return (a - fd).norm() / std::max(fd.norm(), floor);
}

struct Worst {
  double rel = 0.0;
  const char* what = "";
  void add(double e, const char* w) {
    if (e > rel) {
      rel = e;
      what = w;
    }
  }
};

// Compares every partial derivative of a metric (x, n, t1, t2 and optionally sigma) with central
// differences; returns the largest block relative error.
Worst check_gradient(ContactSet c, Eigen::Matrix2Xd s, const ContactGradient& g,
                     const std::function<double(const ContactSet&, const Eigen::Matrix2Xd&)>& metric, bool sigma) {
  Worst w;
  auto f = [&] { return metric(c, s); };
  // Blocks below 1e-4 of the whole gradient are compared against that floor (central differences carry
  // ~1e-10 of rounding noise, which no relative test can resolve on a block that is ~0).
  const double floor = std::max(1e-4, 1e-4 * (g.x.norm() + g.n.norm() + g.t1.norm() + g.t2.norm() +
                                               (sigma ? g.sigma.norm() : 0.0)));
  for (int i = 0; i < c.size(); ++i) {
    struct Block {
      Eigen::Matrix3Xd* m;
      const Eigen::Matrix3Xd* a;
      const char* name;
    } blocks[] = {{&c.points, &g.x, "dx"}, {&c.normals, &g.n, "dn"}, {&c.t1, &g.t1, "dt1"}, {&c.t2, &g.t2, "dt2"}};
    for (auto& b : blocks) {
      Eigen::Vector3d fd;
      for (int r = 0; r < 3; ++r) fd[r] = central(f, (*b.m)(r, i));
      const double e = block_rel_err(b.a->col(i), fd, floor);
      EXPECT_LE(e, kRelTol) << b.name << " finger " << i << ": analytic " << b.a->col(i).transpose() << " fd "
                            << fd.transpose();
      w.add(e, b.name);
    }
    if (sigma) {
      Eigen::Vector2d fd;
      for (int r = 0; r < 2; ++r) fd[r] = central(f, s(r, i));
      const double e = block_rel_err(g.sigma.col(i), fd, floor);
      EXPECT_LE(e, kRelTol) << "dsigma finger " << i << ": analytic " << g.sigma.col(i).transpose() << " fd "
                            << fd.transpose();
      w.add(e, "dsigma");
    }
  }
  return w;
}

// Finite differences move |n| and the frame off unit length by ~1e-6: accept that in these tests.
PyramidOptions fd_pyramid(double mu, int ns) {
  PyramidOptions p;
  p.mu = mu;
  p.n_s = ns;
  p.unit_tolerance = 1e-4;
  return p;
}

// The smallest relative gap between the two smallest distinct-ray thetas over all (i, k): a kink of
// eq. 26 this close would be crossed by the finite-difference step.
double min_tie_gap(const PongEvaluator& ev) {
  double gap = 1e300;
  for (const auto& e : ev.vlps().entries) gap = std::min(gap, (e.runner_up - e.theta) / e.theta);
  return gap;
}

TEST(Gradient, PongBoundMatchesFiniteDifferencesOnRandomGrasps) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  Worst worst;
  int checked = 0, degenerate = 0, tried = 0;
  while (checked < 120) {
    ++tried;
    const int ns = (tried % 3 == 0) ? 3 : ((tried % 3 == 1) ? 4 : 6);
    const PyramidOptions p = fd_pyramid(0.4 + 0.6 * U(rng), ns);
    const int nf = 3 + static_cast<int>(rng() % 2);
    const ContactSet c = random_fc_grasp(rng, nf, p, 0.1);
    Eigen::Matrix2Xd s(2, nf);
    for (int i = 0; i < nf; ++i) s.col(i) = Eigen::Vector2d(0.05 + 0.3 * U(rng), 0.05 + 0.3 * U(rng));
    PongOptions o;
    o.K = (tried % 2) ? 8 : 12;
    PongEvaluator ev(o, p);
    const PongResult r = ev.evaluate(c, s, true);
    ASSERT_EQ(r.status, PongStatus::Ok) << r.reason;
    if (!r.gradient_valid) {
      ++degenerate;
      continue;
    }
    if (min_tie_gap(ev) < 1e-4 || r.L < 1e-6) continue;
    PongEvaluator fd_ev(o, p);
    const Worst w = check_gradient(
        c, s, r.gradient, [&](const ContactSet& cc, const Eigen::Matrix2Xd& ss) { return fd_ev.evaluate(cc, ss, false).L; },
        true);
    worst.add(w.rel, w.what);
    ++checked;
    if (::testing::Test::HasFailure()) break;
  }
  std::printf("[ gradient L_fc ] %d random grasps checked (%d of %d flagged degenerate), max block rel err %.2e (%s)\n",
              checked, degenerate, tried, worst.rel, worst.what);
  EXPECT_LT(degenerate, tried / 4) << "too many random grasps reported degenerate";
}

TEST(Gradient, PongBoundCaseCAgainstFiniteDifferences) {
  // Case C has exactly coplanar wrenches (axis-aligned normals): some VLP duals are not unique (reported),
  // yet the derivative from the basis found agrees with central differences in every parameter.
  const PyramidOptions p = fd_pyramid(0.7, 4);
  PongOptions o;
  o.nodes = 32;
  const Eigen::Matrix2Xd s = Eigen::Matrix2Xd::Constant(2, 4, 0.3);
  const PongResult r = pong_bound(case_c(), s, p, o, true);
  ASSERT_TRUE(r.has_gradient);
  PongEvaluator fd_ev(o, p);
  const Worst w = check_gradient(
      case_c(), s, r.gradient, [&](const ContactSet& cc, const Eigen::Matrix2Xd& ss) { return fd_ev.evaluate(cc, ss, false).L; },
      true);
  std::printf("[ gradient L_fc case C ] max block rel err %.2e (%s)\n", w.rel, w.what);
}

TEST(Gradient, MinWeightMatchesFiniteDifferencesOnRandomGrasps) {
  std::mt19937_64 rng(22);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  Worst worst;
  int checked = 0, degenerate = 0, tried = 0;
  while (checked < 200) {
    ++tried;
    const PyramidOptions p = fd_pyramid(0.3 + 0.7 * U(rng), 3 + static_cast<int>(rng() % 4));
    const int nf = 3 + static_cast<int>(rng() % 3);  // two contacts are always rank deficient
    const ContactSet c = testing::random_grasp(rng, nf);
    const MinWeightResult m = min_weight(c, p, {}, true);
    SCOPED_TRACE("l* " + std::to_string(m.l_star) + " n_f " + std::to_string(nf) + " n_s " + std::to_string(p.n_s));
    if (!m.has_gradient) {
      ++degenerate;
      continue;
    }
    const Worst w = check_gradient(
        c, Eigen::Matrix2Xd::Ones(2, nf), m.gradient,
        [&](const ContactSet& cc, const Eigen::Matrix2Xd&) { return min_weight(cc, p).l_star; }, false);
    worst.add(w.rel, w.what);
    ++checked;
    if (::testing::Test::HasFailure()) break;
  }
  std::printf("[ gradient l* ] %d random grasps checked (%d of %d without gradient), max block rel err %.2e (%s)\n",
              checked, degenerate, tried, worst.rel, worst.what);
  EXPECT_LT(degenerate, tried / 4);
}

TEST(Gradient, GaussianPolygonMatchesFiniteDifferences) {
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  double worst = 0.0;
  for (int t = 0; t < 300; ++t) {
    const int M = 3 + static_cast<int>(rng() % 14);
    Eigen::Matrix2Xd Y(2, M);
    for (int k = 0; k < M; ++k) {
      const double a = 2 * M_PI * k / M;
      Y.col(k) = (0.05 + U(rng)) * Eigen::Vector2d(std::cos(a), std::sin(a));
    }
    // sigmas from 0.005 (panels and closed-form pieces active) to 2.
    double s1 = std::exp(std::log(0.005) + U(rng) * std::log(400.0)), s2 = std::exp(std::log(0.005) + U(rng) * std::log(400.0));
    const int nodes = (t % 2) ? 16 : 32;
    PolygonGradient g;
    gaussian_polygon_probability(Y, s1, s2, nodes, &g);
    auto f = [&] { return gaussian_polygon_probability(Y, s1, s2, nodes); };
    // Steps scaled to the smallest sigma (the integrand's length scale); components below 1e-3 of the
    // gradient, or below 1e-4 absolute (central differences of P ~ 1 with steps ~1e-6 carry ~1e-10 of
    // rounding), are compared against that floor.
    const double scale = g.vertices.norm() + std::abs(g.sigma1) + std::abs(g.sigma2);
    const double floor = std::max(1e-3 * scale, 1e-4);
    const double h = 1e-3 * std::min(s1, s2);
    for (int k = 0; k < M; ++k)
      for (int r = 0; r < 2; ++r) {
        const double fd = central(f, Y(r, k), h);
        const double e = std::abs(g.vertices(r, k) - fd) / std::max(std::abs(fd), floor);
        worst = std::max(worst, e);
        ASSERT_LE(e, kRelTol) << "vertex " << k << " coord " << r << " s " << s1 << "," << s2;
      }
    for (auto [v, a] : {std::pair{&s1, g.sigma1}, {&s2, g.sigma2}}) {
      const double fd = central(f, *v, 1e-4 * *v);
      const double e = std::abs(a - fd) / std::max(std::abs(fd), floor);
      worst = std::max(worst, e);
      ASSERT_LE(e, kRelTol) << "sigma, s " << s1 << "," << s2;
    }
  }
  std::printf("[ gradient polygon ] 300 polygons, max rel err %.2e\n", worst);
}

TEST(Degeneracy, SymmetricGraspsAreReportedNotDifferentiated) {
  const PyramidOptions p;
  // Case A (regular tetrahedron on a sphere) and Case B (cube face centres): symmetric optima.
  for (const ContactSet& c : {case_a(), case_b()}) {
    const MinWeightResult m = min_weight(c, p, {}, true);
    EXPECT_TRUE(m.force_closure);
    EXPECT_TRUE(m.degenerate);
    EXPECT_FALSE(m.has_gradient);
    EXPECT_NE(m.reason.find("degenerate"), std::string::npos) << m.reason;
  }
  // PONG on Case A: whatever the bound reports, a gradient it calls valid must be the derivative.
  PyramidOptions pf = p;
  pf.unit_tolerance = 1e-4;
  const Eigen::Matrix2Xd s = Eigen::Matrix2Xd::Constant(2, 4, 0.3);
  const PongResult r = pong_bound(case_a(), s, pf, {}, true);
  EXPECT_EQ(r.status, PongStatus::Ok);
  if (r.gradient_valid) {
    PongEvaluator ev(PongOptions{}, pf);
    check_gradient(case_a(), s, r.gradient,
                   [&](const ContactSet& cc, const Eigen::Matrix2Xd& ss) { return ev.evaluate(cc, ss, false).L; }, true);
  }
}

TEST(Degeneracy, RayShooterReportsRidgesAndNonSimplicialFacets) {
  // Cross-polytope {+-e_i}: simplicial facets. A ray through a facet centre is regular; a ray through a
  // vertex meets the hull on a lower-dimensional face (non-unique dual).
  Matrix6Xd X(6, 12);
  X << Eigen::Matrix<double, 6, 6>::Identity(), -Eigen::Matrix<double, 6, 6>::Identity();
  RayShooter rs;
  rs.reset(X, 1);
  auto classify = [&rs](const Vector6d& v) { rs.classify(rs.basis(), rs.weights(), rs.reduced_costs(), -v); };
  ASSERT_EQ(rs.shoot(-Vector6d::Ones()), RayStatus::Ok);
  classify(-Vector6d::Ones());
  EXPECT_NEAR(rs.theta(), 1.0 / 6.0, 1e-14);
  EXPECT_FALSE(rs.degenerate());
  EXPECT_FALSE(rs.dual_nonunique());
  Vector6d v = Vector6d::Zero();
  v[0] = -1.0;
  ASSERT_EQ(rs.shoot(v), RayStatus::Ok);
  classify(v);
  EXPECT_NEAR(rs.theta(), 1.0, 1e-14);
  EXPECT_TRUE(rs.dual_nonunique());
  // Hypercube {-1, 1}^6: 32 vertices on every facet, the weights of a facet point are not unique.
  Matrix6Xd H(6, 64);
  for (int c = 0; c < 64; ++c)
    for (int r = 0; r < 6; ++r) H(r, c) = (c >> r) & 1 ? 1.0 : -1.0;
  rs.reset(H, 1);
  Vector6d w;
  w << -1, -0.2, -0.1, 0.05, 0.3, -0.25;
  ASSERT_EQ(rs.shoot(w), RayStatus::Ok);
  classify(w);
  EXPECT_NEAR(rs.theta(), 1.0, 1e-12);
  EXPECT_TRUE(rs.degenerate());
}

TEST(Degeneracy, TiesBetweenDistinctRaysAreReported) {
  // Two edges with different rays whose thetas are within tie_tol of each other make eq. 26's min
  // non-differentiable. Exact ties are measure-zero on random grasps, so widen tie_tol to 0.9% and
  // check the report on grasps whose smallest gap falls inside it (and not with the default tolerance).
  std::mt19937_64 rng(25);
  PongOptions wide;
  wide.tie_tol = 0.009;
  int found = 0;
  for (int t = 0; t < 200 && found < 5; ++t) {
    const ContactSet c = random_fc_grasp(rng, 4, PyramidOptions{}, 0.1);
    const Eigen::Matrix2Xd s = Eigen::Matrix2Xd::Constant(2, 4, 0.2);
    PongEvaluator ev(PongOptions{}, PyramidOptions{});
    const PongResult r = ev.evaluate(c, s, true);
    const double gap = min_tie_gap(ev);
    if (!(gap > 1e-7 && gap < 0.009) || !r.gradient_valid) continue;
    ++found;
    const PongResult w = pong_bound(c, s, PyramidOptions{}, wide, true);
    EXPECT_FALSE(w.gradient_valid);
    EXPECT_NE(w.gradient_note.find("tie"), std::string::npos) << w.gradient_note;
    EXPECT_NEAR(w.L, r.L, 1e-15);  // the value itself is unaffected
  }
  EXPECT_EQ(found, 5);
}

TEST(Degeneracy, CountsDoNotCarryOverBetweenEvaluations) {
  // A reused evaluator must report the same degeneracy counts as a fresh one: the per-batch counters
  // (VlpBatch::degenerate_count, dual_nonunique_count) are reset for every evaluation.
  std::mt19937_64 rng(31);
  PongEvaluator reused(PongOptions{}, PyramidOptions{});
  int with_ridges = 0;
  for (int t = 0; t < 40; ++t) {
    const ContactSet c = random_fc_grasp(rng, 4, PyramidOptions{}, 0.05);
    const Eigen::Matrix2Xd s = Eigen::Matrix2Xd::Constant(2, 4, 0.2);
    for (const bool grad : {true, false}) {
      PongEvaluator fresh(PongOptions{}, PyramidOptions{});
      const PongResult& f = fresh.evaluate(c, s, grad);
      const PongResult& r = reused.evaluate(c, s, grad);
      EXPECT_EQ(r.degenerate_vlps, f.degenerate_vlps) << "grasp " << t << " gradient " << grad;
      EXPECT_EQ(reused.vlps().dual_nonunique_count, fresh.vlps().dual_nonunique_count);
      EXPECT_EQ(reused.vlps().degenerate_count, fresh.vlps().degenerate_count);
      if (grad && fresh.vlps().dual_nonunique_count > 0) ++with_ridges;
    }
  }
  EXPECT_GT(with_ridges, 0);  // the check exercises non-zero counts
}

TEST(Degeneracy, NotForceClosureGivesZeroWithReason) {
  // Two opposing fingers cannot resist the torque about their axis: rank deficient, L_fc = 0.
  Eigen::Matrix3Xd x(3, 2), n(3, 2);
  x << 0.03, -0.03, 0, 0, 0, 0;
  n << -1, 1, 0, 0, 0, 0;
  const ContactSet c = make_contacts(x, n);
  const MinWeightResult m = min_weight(c, PyramidOptions{});
  EXPECT_FALSE(m.force_closure);
  EXPECT_GT(m.rank_deficiency, 0);
  const PongResult r = pong_bound(c, Eigen::Matrix2Xd::Constant(2, 2, 0.1), {}, {}, true);
  EXPECT_EQ(r.status, PongStatus::NotForceClosure);
  EXPECT_EQ(r.L, 0.0);
  EXPECT_FALSE(r.reason.empty());
  EXPECT_TRUE(r.gradient.x.allFinite());
  const FerrariCannyResult fc = ferrari_canny_l1(c, PyramidOptions{});
  EXPECT_EQ(fc.epsilon, 0.0);
  EXPECT_FALSE(fc.reason.empty());
  // All normals pointing the same way: the origin is outside the hull.
  Eigen::Matrix3Xd x3(3, 3), n3(3, 3);
  x3 << 0.03, 0.0, -0.03, 0, 0.03, 0, 0, 0, 0.01;
  n3 << 0, 0, 0, 0, 0, 0, 1, 1, 1;
  const PongResult r3 = pong_bound(make_contacts(x3, n3), Eigen::Matrix2Xd::Constant(2, 3, 0.1));
  EXPECT_EQ(r3.status, PongStatus::NotForceClosure);
  EXPECT_EQ(r3.L, 0.0);
  EXPECT_EQ(ferrari_canny_l1(make_contacts(x3, n3), PyramidOptions{}).epsilon, 0.0);
}

TEST(Invariance, TorqueOriginAndScaleLeaveLstarAndLfcUnchanged) {
  std::mt19937_64 rng(24);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int t = 0; t < 100; ++t) {
    PyramidOptions p;
    p.mu = 0.4 + 0.6 * U(rng);
    const ContactSet c = random_fc_grasp(rng, 4, p, 0.05);
    const Eigen::Matrix2Xd s = Eigen::Matrix2Xd::Constant(2, 4, 0.05 + 0.3 * U(rng));
    PyramidOptions q = p;
    q.torque_origin = 0.1 * Eigen::Vector3d(U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5);
    q.torque_scale = std::exp(std::log(0.01) + U(rng) * std::log(1000.0));
    for (bool normalize : {false, true}) {
      MinWeightOptions mo;
      mo.normalize_torques = normalize;
      const MinWeightResult a = min_weight(c, p, mo, true), b = min_weight(c, q, mo, true);
      ASSERT_NEAR(a.l_star, b.l_star, 1e-11) << t;
      PongOptions po;
      po.normalize_torques = normalize;
      const PongResult la = pong_bound(c, s, p, po, true), lb = pong_bound(c, s, q, po, true);
      ASSERT_NEAR(la.L, lb.L, 1e-11 * std::max(1.0, la.L)) << t;
      if (la.gradient_valid && lb.gradient_valid) {
        ASSERT_LT((la.gradient.x - lb.gradient.x).norm(), 1e-7 * (1 + la.gradient.x.norm())) << t;
        ASSERT_LT((la.gradient.n - lb.gradient.n).norm(), 1e-7 * (1 + la.gradient.n.norm())) << t;
      }
    }
    // Ferrari-Canny is not invariant (a sanity check that the options do act).
    if (t < 10) {
      EXPECT_GT(std::abs(ferrari_canny_l1(c, p).epsilon - ferrari_canny_l1(c, q).epsilon), 1e-9);
    }
  }
}

}  // namespace
}  // namespace pong::grasp
