// The hot LP paths against GLPK: the warm-started ray shooter (VLPs, eq. 27) and the dense min-weight
// LP on thousands of random grasps, the dense simplex on random LPs, and the Monte Carlo membership test.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "grasp/dense_simplex.h"
#include "grasp/glpk_reference.h"
#include "grasp/min_weight.h"
#include "grasp/pong_bound.h"
#include "grasp/vlp.h"
#include "grasp_test_util.h"

namespace pong::grasp {
namespace {

using testing::random_fc_grasp;
using testing::random_grasp;

PyramidOptions random_pyramid(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  PyramidOptions p;
  p.mu = 0.3 + 0.8 * U(rng);
  const int sides[] = {3, 4, 4, 4, 5, 6, 8};
  p.n_s = sides[rng() % 7];
  return p;
}

TEST(LpVersusGlpk, MinWeightOnRandomGrasps) {
  std::mt19937_64 rng(11);
  int fc = 0, nonfc = 0;
  double max_err = 0.0;
  for (int g = 0; g < 3000; ++g) {
    const PyramidOptions p = random_pyramid(rng);
    const ContactSet c = random_grasp(rng, 2 + static_cast<int>(rng() % 4));
    MinWeightOptions mo;
    const MinWeightResult ours = min_weight(c, p, mo, true);
    PyramidOptions po = p;
    po.torque_scale *= torque_normalization(c, p);
    const GlpkLpResult ref = glpk_min_weight(wrench_matrix(c, po));
    ASSERT_EQ(ref.optimal, ours.feasible) << "grasp " << g;
    if (!ref.optimal) continue;
    max_err = std::max(max_err, std::abs(ours.l_star - ref.value));
    ASSERT_NEAR(ours.l_star, ref.value, 1e-10) << "grasp " << g;
    (ours.force_closure ? fc : nonfc)++;
    // The gradient from our duals and GLPK's duals agree where the optimum is non-degenerate.
    if (ours.has_gradient && !ref.degenerate) {
      ContactGradient gr;
      gr.resize_zero(c.size());
      accumulate_wrench_gradient(c, po, ref.nu * ref.alpha.transpose(), gr);
      const double scale = 1.0 + ours.gradient.x.cwiseAbs().maxCoeff();
      ASSERT_LT((gr.x - ours.gradient.x).cwiseAbs().maxCoeff(), 1e-7 * scale) << g;
      ASSERT_LT((gr.n - ours.gradient.n).cwiseAbs().maxCoeff(), 1e-7 * scale) << g;
    }
  }
  std::printf("[ min-weight ] 3000 grasps (%d force closure), max |l* - l*_GLPK| = %.2e\n", fc, max_err);
  EXPECT_GT(fc, 300);
  EXPECT_GT(nonfc, 300);
}

TEST(LpVersusGlpk, VlpThetasOnRandomGrasps) {
  // Every theta_ijk of the warm-started ray shooter against one GLPK LP (27) per (finger, edge,
  // direction), and the gradient from our duals against the one from GLPK's duals.
  std::mt19937_64 rng(12);
  long lps = 0, grasps = 0, gradients = 0;
  double max_rel = 0.0, max_grad = 0.0;
  for (int g = 0; g < 1000; ++g) {
    const PyramidOptions p = random_pyramid(rng);
    const int nf = 3 + static_cast<int>(rng() % 3);
    const ContactSet c = random_fc_grasp(rng, nf, p, 0.02);
    PongOptions o;
    o.K = (g % 4 == 0) ? 16 : 8;
    const Eigen::Matrix2Xd s = Eigen::Matrix2Xd::Constant(2, nf, 0.2);
    PongEvaluator ev(o, p);
    const bool grad = g % 4 == 1;
    const PongResult& ours = ev.evaluate(c, s, grad);
    ASSERT_EQ(ours.status, PongStatus::Ok) << ours.reason;
    VlpBatch ref_batch;
    const PongResult ref = pong_bound_glpk(c, s, p, o, grad, &ref_batch);
    ASSERT_EQ(ref.status, PongStatus::Ok) << ref.reason;
    const Eigen::MatrixXd& a = ev.vlps().theta_all;
    const Eigen::MatrixXd& b = ref_batch.theta_all;
    ASSERT_EQ(a.rows(), b.rows());
    for (int i = 0; i < nf; ++i)
      for (int r = 0; r < a.rows(); ++r) {
        const double rel = std::abs(a(r, i) - b(r, i)) / b(r, i);
        max_rel = std::max(max_rel, rel);
        ASSERT_LT(rel, 1e-9) << "grasp " << g << " finger " << i << " (k n_s + j) " << r;
        ++lps;
      }
    EXPECT_NEAR(ours.L, ref.L, 1e-12 + 1e-9 * ref.L);
    if (grad && ours.gradient_valid) {
      // Our optimum is non-degenerate (its derivative is unique), so any optimal GLPK duals give it.
      ++gradients;
      const double scale = 1e-3 + ours.gradient.x.cwiseAbs().maxCoeff() + ours.gradient.n.cwiseAbs().maxCoeff();
      for (const auto& [x, y] : {std::pair{&ours.gradient.x, &ref.gradient.x}, {&ours.gradient.n, &ref.gradient.n},
                                 {&ours.gradient.t1, &ref.gradient.t1}, {&ours.gradient.t2, &ref.gradient.t2}}) {
        const double e = (*x - *y).cwiseAbs().maxCoeff() / scale;
        max_grad = std::max(max_grad, e);
        ASSERT_LT(e, 1e-7) << "gradient, grasp " << g;
      }
      ASSERT_LT((ours.gradient.sigma - ref.gradient.sigma).cwiseAbs().maxCoeff(), 1e-9);
    }
    ++grasps;
  }
  std::printf("[ vlp ] %ld grasps, %ld theta_ijk compared with GLPK; max rel |theta - theta_GLPK| = %.2e; "
              "%ld gradients vs GLPK duals, max rel diff %.2e\n",
              grasps, lps, max_rel, gradients, max_grad);
  EXPECT_GT(gradients, 150);
}

// Five contacts on which the shooter used to fail (VlpThetasOnAGraspThatBrokeTheWarmStart).
ContactSet grasp_that_broke_the_warm_start() {
  Eigen::Matrix3Xd x(3, 5), n(3, 5), t1(3, 5), t2(3, 5);
  x << -0.029581821935760727, -0.021782041805383127, 0.025868839018294773, 0.010853666072828578, -0.044796716233204491,
      -0.035921533461140451, 0.038609559737237342, 0.036943974468676394, 0.044679783252978417, 0.0098272832378054446,
      0.0053512646908116862, 0.015130146751279688, -0.012650008194991506, -0.0089438073702655246, -0.0095265685278445433;
  n << 0.6326309034946771, 0.87036326695496813, -0.50422714534614743, -0.11427210785996215, 0.95320644195037674,
      0.76626615312969737, -0.48534869116565005, -0.82738694959306003, -0.98247789940497254, -0.26162988985691715,
      -0.11231350101979647, -0.08309290895897993, 0.24735767936162065, 0.14723811512659948, 0.15148359567213979;
  t1 << -0.041492161619378742, 0.35393022385933298, 0.091263044182100739, 0.25651775586788955, 0.04641068884492381,
      0.17835018822188434, 0.49929955084256833, 0.23377733708010573, 0.11400281004789022, 0.62176685558000644,
      0.98309186289246131, 0.79084344542222262, 0.96799752759723023, 0.95979268606594748, 0.78182608376997187;
  t2 << 0.77334115399845371, -0.34234657903118787, -0.85873514115977057, -0.95976066094091539, -0.29873655113702213,
      -0.61727416350357134, -0.71773017667658379, 0.51066524486284148, 0.147446724215824, -0.73821120151052222,
      0.14462387978237343, 0.60635155917457884, -0.042367027586120778, 0.23899568453903039, 0.60481459554077277;
  ContactSet c;
  c.points = x;
  c.normals = n;
  c.t1 = t1;
  c.t2 = t2;
  return c;
}

// Regression: on the grasp above (five contacts, n_s = 6, mu = 0.5, K = 16) the warm-started RayShooter
// used to stop at non-optimal facets (46 of 480 theta_ijk up to 50% too small; L_fc 0.01054 instead of
// GLPK's 0.01366 with these sigmas). Cause: the dual ratio test accepted pivot elements down to an absolute 1e-12. After a small
// (legitimate) pivot row r of B^-1 W had entries ~3e3, and three columns of finger 0 that are exactly
// dependent on the basis (entries ~1e-12 = rounding noise, reduced costs ~-4e-15 so ratio 0) won the ratio
// test; the pivot made the basis singular (|B^-1| ~ 1e16), the maintained reduced costs stayed >= 0 by
// construction while the true ones were -2.6, and the shooter reported primal feasible = optimal. Both
// the relative pivot tolerance and the optimality certificate (vlp.h) fix it independently.
TEST(LpVersusGlpk, VlpThetasOnAGraspThatBrokeTheWarmStart) {
  const ContactSet c = grasp_that_broke_the_warm_start();
  PyramidOptions p;
  p.n_s = 6;
  p.mu = 0.5;
  p.unit_tolerance = 1e-9;
  PongOptions o;
  o.K = 16;
  const Eigen::Matrix2Xd s = Eigen::Matrix2Xd::Constant(2, 5, 0.2);
  PongEvaluator ev(o, p);
  const PongResult& ours = ev.evaluate(c, s, true);
  ASSERT_EQ(ours.status, PongStatus::Ok) << ours.reason;
  VlpBatch ref_batch;
  const PongResult ref = pong_bound_glpk(c, s, p, o, false, &ref_batch);
  ASSERT_EQ(ref.status, PongStatus::Ok) << ref.reason;
  const Eigen::MatrixXd& a = ev.vlps().theta_all;
  const Eigen::MatrixXd& b = ref_batch.theta_all;
  ASSERT_EQ(a.rows(), b.rows());
  for (int i = 0; i < 5; ++i)
    for (int r = 0; r < a.rows(); ++r) EXPECT_LT(std::abs(a(r, i) - b(r, i)) / b(r, i), 1e-9) << i << " " << r;
  EXPECT_NEAR(ours.L, ref.L, 1e-12 + 1e-9 * ref.L);
}

TEST(LpVersusGlpk, VlpThetasStressAcrossPyramidsAndDirections) {
  // Every theta_ijk of the warm-started shooter (with its certificate and fallbacks) against one GLPK LP
  // (27) per (finger, edge, direction): 2160 random force-closure grasps, 40 per combination of
  // n_s in {3, 4, 6}, mu in {0.3, 0.5, 1.0}, K in {8, 16}, 3-5 contacts, a third of them barely force
  // closure (lbar* >= 0: facets close to the origin, ill-conditioned bases).
  std::mt19937_64 rng(15);
  const int sides[] = {3, 4, 6}, dirs[] = {8, 16};
  const double mus[] = {0.3, 0.5, 1.0};
  long lps = 0, grasps = 0, pivots = 0, cold = 0, repairs = 0;
  double max_rel = 0.0;
  for (int ns : sides)
    for (double mu : mus)
      for (int K : dirs)
        for (int nf = 3; nf <= 5; ++nf) {
          PyramidOptions p;
          p.n_s = ns;
          p.mu = mu;
          PongOptions o;
          o.K = K;
          PongEvaluator ev(o, p);
          for (int t = 0; t < 40; ++t) {
            const double min_lbar[] = {0.0, 0.01, 0.05};
            const ContactSet c = random_fc_grasp(rng, nf, p, min_lbar[t % 3]);
            const Eigen::Matrix2Xd s = Eigen::Matrix2Xd::Constant(2, nf, 0.2);
            const PongResult& ours = ev.evaluate(c, s, t % 2 == 0);
            ASSERT_EQ(ours.status, PongStatus::Ok) << ours.reason;
            const VlpBatch& vb = ev.vlps();
            pivots += vb.pivots;
            cold += vb.cold_starts;
            repairs += vb.repairs;
            PyramidOptions po = p;
            po.torque_scale *= torque_normalization(c, p);
            GlpkVlpSolver glpk(wrench_matrix(c, po));
            const DirectionTrig& dt = direction_trig(K);
            const GeneratorTrig gt(po);
            for (int i = 0; i < nf; ++i) {
              const Eigen::Vector3d r = torque_arm(c.points.col(i), po);
              for (int k = 0; k < K; ++k)
                for (int j = 0; j < ns; ++j) {
                  const Eigen::Vector3d d = dt.c[k] * c.t1.col(i) + dt.s[k] * c.t2.col(i);
                  const Eigen::Vector3d g = gt.c[j] * c.t1.col(i) + gt.s[j] * c.t2.col(i);
                  const GlpkLpResult ref = glpk.solve(vlp_ray(r, g, d, po.mu));
                  ASSERT_TRUE(ref.optimal);
                  const double rel = std::abs(vb.theta_all(k * ns + j, i) - ref.value) / ref.value;
                  max_rel = std::max(max_rel, rel);
                  ASSERT_LT(rel, 1e-7) << "n_s " << ns << " mu " << mu << " K " << K << " n_f " << nf << " grasp "
                                       << t << " finger " << i << " edge " << j << " direction " << k;
                  ++lps;
                }
            }
            ++grasps;
          }
        }
  std::printf("[ vlp stress ] %ld grasps, %ld theta_ijk vs GLPK, max rel diff %.2e; %ld pivots, %ld cold starts, "
              "%ld failed certificates\n",
              grasps, lps, max_rel, pivots, cold, repairs);
  EXPECT_EQ(grasps, 2160);
}

// Checks one answer of the shooter independently of its internals: the reported basis, factorised
// afresh, must be primal feasible for z = -v, dual feasible (W^T y <= 1 with y = B^-T 1) and give the
// reported theta, i.e. it is an optimal basis of the gauge LP and theta = 1 / gauge(-v).
::testing::AssertionResult optimal_answer(const Matrix6Xd& W, const RayShooter& sh, const Vector6d& v) {
  Eigen::Matrix<double, 6, 6> B;
  for (int b = 0; b < 6; ++b) B.col(b) = W.col(sh.basis()[b]);
  const Eigen::PartialPivLU<Eigen::Matrix<double, 6, 6>> lu(B);
  const Vector6d x = lu.solve(Vector6d(-v));
  const Vector6d y = lu.transpose().solve(Vector6d::Ones());
  const double dmin = (Eigen::VectorXd::Ones(W.cols()) - W.transpose() * y).minCoeff();
  const double theta = 1.0 / x.sum();
  if (x.minCoeff() < -1e-9 * x.cwiseAbs().maxCoeff() || dmin < -1e-7 || !(std::abs(theta - sh.theta()) <= 1e-7 * theta))
    return ::testing::AssertionFailure() << "theta " << sh.theta() << ", basis gives " << theta << ", min x_B "
                                         << x.minCoeff() << ", min reduced cost " << dmin;
  return ::testing::AssertionSuccess();
}

TEST(RayShooter, EveryAnswerIsAnOptimalBasisOnNearDegenerateGrasps) {
  // 20000 barely force-closure grasps (lbar* >= 0), random n_s in {3, 4, 6}, mu in {0.3, 0.5, 1.0},
  // K in {8, 16}, 3-5 contacts, every ray of eq. 27 (all edges in index order within a direction, the
  // order solve_vlps used when the bug was found): each answer checked by optimal_answer (GLPK would take minutes). The shooter before the
  // relative pivot tolerance and the certificate failed this on 17 of these grasps (442 answers), while
  // VlpThetasStressAcrossPyramidsAndDirections passed with it: the bug needs ~1000 grasps near the
  // force-closure boundary to show.
  std::mt19937_64 rng(16);
  const int sides[] = {3, 4, 6}, dirs[] = {8, 16};
  const double mus[] = {0.3, 0.5, 1.0};
  RayShooter sh;
  long answers = 0, cold = 0, repairs = 0;
  for (int g = 0; g < 20000; ++g) {
    PyramidOptions p;
    p.n_s = sides[rng() % 3];
    p.mu = mus[rng() % 3];
    const int K = dirs[rng() % 2], nf = 3 + static_cast<int>(rng() % 3);
    const ContactSet c = random_fc_grasp(rng, nf, p, 0.0);
    PyramidOptions po = p;
    po.torque_scale *= torque_normalization(c, p);
    const Matrix6Xd W = wrench_matrix(c, po);
    sh.reset(W, p.n_s);
    const DirectionTrig& dt = direction_trig(K);
    const GeneratorTrig gt(po);
    for (int i = 0; i < nf; ++i) {
      const Eigen::Vector3d r = torque_arm(c.points.col(i), po);
      for (int k = 0; k < K; ++k)
        for (int j = 0; j < p.n_s; ++j) {
          const Eigen::Vector3d d = dt.c[k] * c.t1.col(i) + dt.s[k] * c.t2.col(i);
          const Eigen::Vector3d gen = gt.c[j] * c.t1.col(i) + gt.s[j] * c.t2.col(i);
          const Vector6d v = vlp_ray(r, gen, d, po.mu);
          ASSERT_EQ(sh.shoot(v), RayStatus::Ok) << "grasp " << g;
          ASSERT_TRUE(optimal_answer(W, sh, v)) << "grasp " << g << " finger " << i << " direction " << k;
          ++answers;
        }
    }
    cold += sh.cold_starts();
    repairs += sh.repairs();
  }
  std::printf("[ ray shooter ] %ld answers on 20000 near-degenerate grasps, all optimal bases; %ld cold starts, "
              "%ld failed certificates\n",
              answers, cold, repairs);
}

TEST(RayShooter, CertificateCatchesAnUnsafeRatioTest) {
  // With the pivot tolerance at 0 any negative entry of row r may pivot, rounding noise included (the
  // failure mode of the bug above, made frequent). The certificate must catch every wrong answer: on
  // the grasp of VlpThetasOnAGraspThatBrokeTheWarmStart all thetas still agree with GLPK, through the
  // refactor / cold-start fallbacks, which must have been used.
  const ContactSet c = grasp_that_broke_the_warm_start();
  PyramidOptions p;
  p.n_s = 6;
  p.mu = 0.5;
  p.unit_tolerance = 1e-9;
  PyramidOptions po = p;
  po.torque_scale *= torque_normalization(c, p);
  const Matrix6Xd W = wrench_matrix(c, po);
  for (double tol : {RayShooter::kPivotTol, 0.0}) {
    RayShooter sh;
    sh.set_pivot_tolerance(tol);
    VlpBatch batch;
    solve_vlps(c, po, W, 16, 1e-9, 1e-9, sh, batch, true);
    ASSERT_EQ(batch.status, RayStatus::Ok) << batch.reason;
    GlpkVlpSolver glpk(W);
    const DirectionTrig& dt = direction_trig(16);
    const GeneratorTrig gt(po);
    for (int i = 0; i < 5; ++i) {
      const Eigen::Vector3d r = torque_arm(c.points.col(i), po);
      for (int k = 0; k < 16; ++k)
        for (int j = 0; j < 6; ++j) {
          const Eigen::Vector3d d = dt.c[k] * c.t1.col(i) + dt.s[k] * c.t2.col(i);
          const Eigen::Vector3d g = gt.c[j] * c.t1.col(i) + gt.s[j] * c.t2.col(i);
          const double ref = glpk.solve(vlp_ray(r, g, d, po.mu)).value;
          ASSERT_LT(std::abs(batch.theta_all(k * 6 + j, i) - ref) / ref, 1e-9) << tol << " " << i << " " << j << " " << k;
        }
    }
    if (tol == 0.0) {
      EXPECT_GT(batch.repairs, 10);
      EXPECT_GT(batch.cold_starts, 10);
    } else {
      EXPECT_EQ(batch.repairs, 0);
      EXPECT_EQ(batch.cold_starts, 1);
    }
  }
}

TEST(DenseSimplex, RandomLpsSatisfyOptimalityCertificates) {
  // maximise c.x s.t. A_ub x <= b_ub, A_eq x = b_eq, x >= 0 with random data: every optimum must carry
  // an optimality certificate (primal feasibility, dual feasibility, equal objectives).
  std::mt19937_64 rng(13);
  std::normal_distribution<double> N(0.0, 1.0);
  int optimal = 0, infeasible = 0, unbounded = 0;
  for (int t = 0; t < 3000; ++t) {
    const int n = 2 + static_cast<int>(rng() % 8), mu = 1 + static_cast<int>(rng() % 6), me = static_cast<int>(rng() % 3);
    LpProblem p;
    p.c = Eigen::VectorXd::NullaryExpr(n, [&] { return N(rng); });
    p.A_ub = Eigen::MatrixXd::NullaryExpr(mu, n, [&] { return N(rng); });
    p.b_ub = Eigen::VectorXd::NullaryExpr(mu, [&] { return N(rng) + 1.0; });
    p.A_eq = Eigen::MatrixXd::NullaryExpr(me, n, [&] { return N(rng); });
    p.b_eq = Eigen::VectorXd::NullaryExpr(me, [&] { return N(rng); });
    const LpResult r = solve_lp(p);
    if (r.status == LpStatus::Optimal) {
      ++optimal;
      ASSERT_GE(r.x.minCoeff(), -1e-12);
      ASSERT_LE(((p.A_ub * r.x) - p.b_ub).maxCoeff(), 1e-9);
      if (me > 0) {
        ASSERT_LE((p.A_eq * r.x - p.b_eq).cwiseAbs().maxCoeff(), 1e-9);
      }
      // Dual: minimise b_ub.u + b_eq.v s.t. A_ub^T u + A_eq^T v >= c, u >= 0. Strong duality.
      ASSERT_GE(r.dual_ub.minCoeff(), -1e-9);
      Eigen::VectorXd red = p.A_ub.transpose() * r.dual_ub - p.c;
      if (me > 0) red += p.A_eq.transpose() * r.dual_eq;
      ASSERT_GE(red.minCoeff(), -1e-8) << t;
      const double dual_obj = p.b_ub.dot(r.dual_ub) + (me > 0 ? p.b_eq.dot(r.dual_eq) : 0.0);
      ASSERT_NEAR(dual_obj, r.objective, 1e-8 * (1 + std::abs(r.objective))) << t;
    } else if (r.status == LpStatus::Infeasible) {
      ++infeasible;
    } else {
      ASSERT_EQ(r.status, LpStatus::Unbounded);
      ++unbounded;
    }
  }
  EXPECT_GT(optimal, 500);
  EXPECT_GT(infeasible + unbounded, 50);
}

TEST(LpVersusGlpk, OriginMembershipOfSampledWrenches) {
  // The Monte Carlo event (0 in conv W, via the dense min-weight LP) against GLPK's feasibility LP on
  // wrench matrices of perturbed normals, about half of them containing the origin.
  std::mt19937_64 rng(14);
  std::normal_distribution<double> N(0.0, 1.0);
  int in = 0, out = 0;
  MinWeightLp lp;
  MinWeightResult r;
  for (int t = 0; t < 3000; ++t) {
    PyramidOptions p;
    p.mu = 0.5;
    ContactSet c = random_grasp(rng, 3 + static_cast<int>(rng() % 2));
    for (int i = 0; i < c.size(); ++i) c.normals.col(i) += 0.6 * N(rng) * c.t1.col(i) + 0.6 * N(rng) * c.t2.col(i);
    PyramidOptions po = p;
    po.torque_scale = torque_normalization(c, p);
    const Matrix6Xd W = wrench_matrix(c, po);
    lp.solve(W, MinWeightOptions{}, r);
    const bool ours = r.feasible && r.lbar_star >= -1e-9;
    const bool ref = glpk_contains_origin(W);
    if (std::abs(r.lbar_star) > 1e-7) {
      ASSERT_EQ(ours, ref) << t << " lbar* " << r.lbar_star;
    }
    (ref ? in : out)++;
  }
  EXPECT_GT(in, 300);
  EXPECT_GT(out, 300);
}

}  // namespace
}  // namespace pong::grasp
