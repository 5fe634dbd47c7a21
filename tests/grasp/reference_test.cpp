// Reference values of shared/design/pong-math.md (independent SciPy/HiGHS prototype, same
// conventions). Each value must match to the digits given (half a unit of the last digit), which is at
// least as strict as 1e-6 for every value given with 6 or more decimals.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "grasp/dense_simplex.h"
#include "grasp/ferrari_canny.h"
#include "grasp/gaussian_polygon.h"
#include "grasp/min_weight.h"
#include "grasp/pong_bound.h"
#include "grasp_test_util.h"

namespace pong::grasp {
namespace {

using testing::case_a;
using testing::case_b;
using testing::case_c;

// Tolerance implied by a decimal literal: "0.04531688" -> 0.5e-8.
double tol_of(const std::string& s) {
  const auto dot = s.find('.');
  const int decimals = dot == std::string::npos ? 0 : static_cast<int>(s.size() - dot - 1);
  return 0.5 * std::pow(10.0, -decimals) + 1e-12;
}
#define EXPECT_DIGITS(value, literal) EXPECT_NEAR(value, std::stod(literal), tol_of(literal)) << #value

PyramidOptions pyr(double mu, int ns) {
  PyramidOptions p;
  p.mu = mu;
  p.n_s = ns;
  return p;
}

// pong-math.md's min-weight / Ferrari-Canny table uses FRoGGeR's primitive forces [mu cos, mu sin, 1] in
// the frame (t1, t2, n), i.e. generators rotated by pi/2 (PyramidOptions::generator_phase). For n_s = 4
// and 8 this is the same edge set as the paper's convention (checked below); for n_s = 3 and 6 it is not.
PyramidOptions frogger_pyr(double mu, int ns) {
  PyramidOptions p = pyr(mu, ns);
  p.generator_phase = M_PI / 2;
  return p;
}

PongOptions pong_opts(int K, int nodes = 32) {
  PongOptions o;
  o.K = K;
  o.nodes = nodes;
  return o;
}

struct CaseCRow {
  double mu;
  int ns;
  const char* l_star;
  const char* lbar_star;
  const char* fc_l1;
};

TEST(ReferenceCaseC, MinWeightAndFerrariCannyEveryRow) {
  const CaseCRow rows[] = {{0.5, 4, "0.04531688", "0.725070", "0.00560392"},
                           {0.7, 3, "0.06512325", "0.781479", "0.00470366"},
                           {0.7, 4, "0.04968992", "0.795039", "0.00709080"},
                           {0.7, 6, "0.03422100", "0.821304", "0.00855987"},
                           {0.7, 8, "0.02607116", "0.834277", "0.00862396"}};
  for (const auto& r : rows) {
    SCOPED_TRACE("mu " + std::to_string(r.mu) + " n_s " + std::to_string(r.ns));
    const MinWeightResult m = min_weight(case_c(), frogger_pyr(r.mu, r.ns));
    EXPECT_TRUE(m.force_closure);
    EXPECT_DIGITS(m.l_star, r.l_star);
    EXPECT_DIGITS(m.lbar_star, r.lbar_star);
    const FerrariCannyResult fc = ferrari_canny_l1(case_c(), frogger_pyr(r.mu, r.ns));
    EXPECT_TRUE(fc.force_closure);
    EXPECT_DIGITS(fc.epsilon, r.fc_l1);
  }
}

TEST(ReferenceCaseC, GeneratorPhaseIrrelevantWhenSidesAreMultipleOfFour) {
  for (int ns : {4, 8}) {
    const double a = min_weight(case_c(), pyr(0.7, ns)).l_star, b = min_weight(case_c(), frogger_pyr(0.7, ns)).l_star;
    EXPECT_NEAR(a, b, 1e-14) << ns;
    EXPECT_NEAR(ferrari_canny_l1(case_c(), pyr(0.7, ns)).epsilon, ferrari_canny_l1(case_c(), frogger_pyr(0.7, ns)).epsilon,
                1e-14);
    const Eigen::Matrix2Xd s = Eigen::Matrix2Xd::Constant(2, 4, 0.3);
    EXPECT_NEAR(pong_bound(case_c(), s, pyr(0.7, ns)).L, pong_bound(case_c(), s, frogger_pyr(0.7, ns)).L, 1e-13);
  }
  // ... and does matter for n_s = 3 (so the table's convention is pinned down by the test above).
  EXPECT_GT(std::abs(min_weight(case_c(), pyr(0.7, 3)).l_star - min_weight(case_c(), frogger_pyr(0.7, 3)).l_star), 1e-3);
}

TEST(ReferenceCaseC, PongBoundAndPerFinger) {
  const PyramidOptions p = pyr(0.7, 4);
  struct Row {
    double sigma;
    int K;
    const char* L;
    const char* P[4];
  };
  const Row rows[] = {{0.1, 8, "0.934961", {"0.990162", "0.983977", "0.967377", "0.991989"}},
                      {0.1, 16, "0.942283", {nullptr, nullptr, nullptr, nullptr}},
                      {0.3, 8, "0.04888816202", {"0.459572", "0.446822", "0.491785", "0.484106"}},
                      {0.3, 16, "0.059301", {nullptr, nullptr, nullptr, nullptr}}};
  for (const auto& r : rows) {
    SCOPED_TRACE("sigma " + std::to_string(r.sigma) + " K " + std::to_string(r.K));
    const Eigen::Matrix2Xd s = Eigen::Matrix2Xd::Constant(2, 4, r.sigma);
    const PongResult res = pong_bound(case_c(), s, p, pong_opts(r.K), false);
    ASSERT_EQ(res.status, PongStatus::Ok) << res.reason;
    EXPECT_DIGITS(res.L, r.L);
    for (int i = 0; i < 4; ++i)
      if (r.P[i]) {
        EXPECT_DIGITS(res.per_finger[i], r.P[i]);
      }
    // The product of the per-finger values is the bound (eq. 4).
    EXPECT_NEAR(res.L, res.per_finger.prod(), 1e-15);
  }
}

TEST(ReferenceCaseC, ThetaValuesFingerZero) {
  const Eigen::Matrix2Xd s = Eigen::Matrix2Xd::Constant(2, 4, 0.3);
  const PongResult res = pong_bound(case_c(), s, pyr(0.7, 4), pong_opts(8), false);
  const char* ref[8] = {"0.270787", "0.338776", "0.461413", "0.323757",
                        "0.309515", "0.497101", "0.373696", "0.286178"};
  for (int k = 0; k < 8; ++k) EXPECT_DIGITS(res.theta(k, 0), ref[k]) << "k = " << k;
}

TEST(ReferenceCaseC, AnisotropicPolygon) {
  const Eigen::Matrix2Xd s = Eigen::Matrix2Xd::Constant(2, 4, 0.3);
  const PongResult res = pong_bound(case_c(), s, pyr(0.7, 4), pong_opts(8), false);
  Eigen::Matrix2Xd Y(2, 8);
  for (int k = 0; k < 8; ++k) {
    const double a = 2.0 * M_PI * k / 8;
    Y.col(k) = res.theta(k, 0) * Eigen::Vector2d(std::cos(a), std::sin(a));
  }
  EXPECT_DIGITS(gaussian_polygon_probability(Y, 0.2, 0.5, 32), "0.41060");
  // The same through the bound: only finger 0 anisotropic changes only P_0.
  Eigen::Matrix2Xd s2 = s;
  s2(0, 0) = 0.2;
  s2(1, 0) = 0.5;
  const PongResult r2 = pong_bound(case_c(), s2, pyr(0.7, 4), pong_opts(8), false);
  EXPECT_DIGITS(r2.per_finger[0], "0.41060");
  EXPECT_NEAR(r2.per_finger[1], res.per_finger[1], 1e-15);
}

TEST(ReferenceCaseC, FiniteDifferenceFiguresMatchAnalyticGradient) {
  const Eigen::Matrix2Xd s = Eigen::Matrix2Xd::Constant(2, 4, 0.3);
  const PongResult res = pong_bound(case_c(), s, pyr(0.7, 4), pong_opts(8), true);
  ASSERT_TRUE(res.has_gradient);
  // Some of Case C's rays meet the wrench hull on a ridge (structurally: see vlp.h), so their duals are not
  // unique, but the derivative along the dual's free directions vanishes: the gradient is unique.
  EXPECT_TRUE(res.gradient_valid) << res.gradient_note;
  EXPECT_DIGITS(res.gradient.x(0, 0), "-0.39677");
  EXPECT_DIGITS(res.gradient.x(1, 0), "0.33556");
  EXPECT_DIGITS(res.gradient.x(2, 0), "-0.54976");
  EXPECT_DIGITS(res.gradient.sigma(0, 0), "-0.124236");
}

TEST(ReferenceCaseC, MuAndSidesSensitivity) {
  const Eigen::Matrix2Xd s = Eigen::Matrix2Xd::Constant(2, 4, 0.3);
  const std::pair<double, const char*> mus[] = {{0.3, "0.00065"}, {0.5, "0.0109"}, {0.7, "0.0489"}, {1.0, "0.174"}};
  for (const auto& [mu, ref] : mus)
    EXPECT_DIGITS(pong_bound(case_c(), s, pyr(mu, 4), pong_opts(8)).L, ref) << "mu " << mu;
  EXPECT_DIGITS(pong_bound(case_c(), s, pyr(0.7, 3), pong_opts(8)).L, "0.0242");
  EXPECT_DIGITS(pong_bound(case_c(), s, pyr(0.7, 6), pong_opts(8)).L, "0.0715");
}

TEST(ReferenceCaseA, SymmetricSphere) {
  const MinWeightResult m = min_weight(case_a(), pyr(0.7, 4), {}, true);
  EXPECT_TRUE(m.force_closure);
  EXPECT_DIGITS(m.lbar_star, "1.000000");
  // Symmetric and degenerate: reported, no gradient.
  EXPECT_TRUE(m.degenerate);
  EXPECT_FALSE(m.has_gradient);
  EXPECT_DIGITS(ferrari_canny_l1(case_a(), pyr(0.5, 4)).epsilon, "0.01266289");
  EXPECT_DIGITS(ferrari_canny_l1(case_a(), pyr(0.7, 4)).epsilon, "0.01707076");
  const auto L = [](double sigma, int K) {
    return pong_bound(case_a(), Eigen::Matrix2Xd::Constant(2, 4, sigma), pyr(0.7, 4), pong_opts(K), false).L;
  };
  EXPECT_DIGITS(L(0.1, 8), "0.998953");
  EXPECT_DIGITS(L(0.3, 8), "0.162778");
  EXPECT_DIGITS(L(0.3, 16), "0.191557");
}

TEST(ReferenceCaseB, CubeFaceCentres) {
  const MinWeightResult m = min_weight(case_b(), pyr(0.7, 4));
  EXPECT_TRUE(m.force_closure);
  EXPECT_DIGITS(m.l_star, "0.0625");
  EXPECT_DIGITS(ferrari_canny_l1(case_b(), pyr(0.5, 4)).epsilon, "0.00734762");
  EXPECT_DIGITS(ferrari_canny_l1(case_b(), pyr(0.7, 4)).epsilon, "0.00942186");
}

// ---- LP regression cases (QuantEcon's simplex tests) for the dense solver ----
TEST(DenseSimplexRegression, Nontrivial) {
  LpProblem p;
  p.c = -Eigen::Vector4d(-1, 8, 4, -6);
  p.A_ub.resize(4, 4);
  p.A_ub << -7, -7, 6, 9, 1, -1, -3, 0, 10, -10, -7, 7, 6, -1, 3, 4;
  p.b_ub = Eigen::Vector4d(-3, 6, -6, 6);
  p.A_eq.resize(1, 4);
  p.A_eq << -10, 1, 1, -8;
  p.b_eq = Eigen::VectorXd::Constant(1, -4);
  const LpResult r = solve_lp(p);
  ASSERT_EQ(r.status, LpStatus::Optimal);
  EXPECT_NEAR(r.objective, -7083.0 / 1391.0, 1e-12);
  const Eigen::Vector4d x = Eigen::Vector4d(101, 1462, 0, 752) / 1391.0;
  EXPECT_LT((r.x - x).norm(), 1e-12);
}

TEST(DenseSimplexRegression, KleeMinty) {
  LpProblem p;
  p.c = Eigen::Vector3d(100, 10, 1);
  p.A_ub.resize(3, 3);
  p.A_ub << 1, 0, 0, 20, 1, 0, 200, 20, 1;
  p.b_ub = Eigen::Vector3d(1, 100, 10000);
  p.b_eq.resize(0);
  const LpResult r = solve_lp(p);
  ASSERT_EQ(r.status, LpStatus::Optimal);
  EXPECT_LT((r.x - Eigen::Vector3d(0, 0, 10000)).norm(), 1e-9);
  EXPECT_NEAR(r.objective, 10000.0, 1e-9);
}

TEST(DenseSimplexRegression, BlandCycling) {
  LpProblem p;
  p.c = -Eigen::Vector4d(-10, 57, 9, 24);
  p.A_ub.resize(3, 4);
  p.A_ub << 0.5, -5.5, -2.5, 9, 0.5, -1.5, -0.5, 1, 1, 0, 0, 0;
  p.b_ub = Eigen::Vector3d(0, 0, 1);
  p.b_eq.resize(0);
  // Force Dantzig pricing for a long stretch, so the cycle would be entered without Bland's rule.
  LpOptions o;
  o.bland_after = 50;
  const LpResult r = solve_lp(p, o);
  ASSERT_EQ(r.status, LpStatus::Optimal);
  EXPECT_LT((r.x - Eigen::Vector4d(1, 0, 1, 0)).norm(), 1e-12);
}

TEST(DenseSimplexRegression, Infeasible) {
  LpProblem p;
  p.c = Eigen::Vector2d(1, 1);
  p.A_ub.resize(3, 2);
  p.A_ub << 1, 0, 0, 1, -1, -1;
  p.b_ub = Eigen::Vector3d(2, 2, -5);
  p.b_eq.resize(0);
  EXPECT_EQ(solve_lp(p).status, LpStatus::Infeasible);
}

TEST(DenseSimplexRegression, Unbounded) {
  LpProblem p;
  p.c = Eigen::Vector2d(1, 1);
  p.A_ub.resize(2, 2);
  p.A_ub << -1, 1, -1, -1;
  p.b_ub = Eigen::Vector2d(-1, -2);
  p.b_eq.resize(0);
  EXPECT_EQ(solve_lp(p).status, LpStatus::Unbounded);
}

TEST(GaussLegendre, IntegratesPolynomialsExactly) {
  for (int n : {2, 3, 8, 16, 32, 64}) {
    const GaussLegendreRule& g = gauss_legendre(n);
    for (int deg = 0; deg <= 2 * n - 1; deg += std::max(1, (2 * n - 1) / 7)) {
      double s = 0.0;
      for (int q = 0; q < n; ++q) s += g.weights[q] * std::pow(g.nodes[q], deg);
      EXPECT_NEAR(s, 1.0 / (deg + 1), 1e-14) << "n " << n << " degree " << deg;
    }
  }
}

TEST(GaussianPolygon, AxisAlignedRectangleMatchesErfProduct) {
  // P[a1 < Z1 < b1] P[a2 < Z2 < b2] for a rectangle, counter-clockwise, several sigma scales incl. tiny.
  const double a1 = -0.2, b1 = 0.35, a2 = -0.1, b2 = 0.4;
  Eigen::Matrix2Xd Y(2, 4);
  Y << a1, b1, b1, a1, a2, a2, b2, b2;
  for (double s1 : {0.5, 0.1, 0.01, 1e-4})
    for (double s2 : {0.3, 0.02, 1e-5}) {
      const double ref = 0.25 * (std::erf(b1 / (std::sqrt(2.0) * s1)) - std::erf(a1 / (std::sqrt(2.0) * s1))) *
                         (std::erf(b2 / (std::sqrt(2.0) * s2)) - std::erf(a2 / (std::sqrt(2.0) * s2)));
      for (int nodes : {8, 16, 32})
        EXPECT_NEAR(gaussian_polygon_probability(Y, s1, s2, nodes), ref, nodes >= 16 ? 1e-12 : 1e-8)
            << "s1 " << s1 << " s2 " << s2 << " nodes " << nodes;
    }
}

TEST(GaussianPolygon, TinySigmaGivesOneNotNaN) {
  Eigen::Matrix2Xd Y(2, 8);
  for (int k = 0; k < 8; ++k) {
    const double a = 2.0 * M_PI * k / 8;
    Y.col(k) = (0.3 + 0.05 * k) * Eigen::Vector2d(std::cos(a), std::sin(a));
  }
  for (double s : {1e-3, 1e-6, 1e-9}) {
    PolygonGradient g;
    const double P = gaussian_polygon_probability(Y, s, 2 * s, 16, &g);
    EXPECT_NEAR(P, 1.0, 1e-12) << s;
    EXPECT_TRUE(g.vertices.allFinite());
    EXPECT_TRUE(std::isfinite(g.sigma1) && std::isfinite(g.sigma2));
  }
}

}  // namespace
}  // namespace pong::grasp
