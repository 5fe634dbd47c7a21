// Soundness of the PONG bound (eq. 4, Prop. 2): L_fc <= P_fc on random force-closure grasps with random
// sigmas, P_fc estimated by Monte Carlo under the same normal model (monte_carlo.h). A violation is
// L_fc > p_hat + 3 SE; there must be none.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "grasp/monte_carlo.h"
#include "grasp/pong_bound.h"
#include "grasp_test_util.h"

namespace pong::grasp {
namespace {

TEST(Soundness, BoundBelowMonteCarloOnRandomForceClosureGrasps) {
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  constexpr int kGrasps = 2000;
  constexpr int kSamples = 1000;
  int violations = 0, informative = 0;
  double worst_margin = -1.0, sum_L = 0.0, sum_p = 0.0;
  for (int g = 0; g < kGrasps; ++g) {
    PyramidOptions p;
    p.mu = 0.4 + 0.6 * U(rng);
    p.n_s = (g % 5 == 0) ? 3 : ((g % 5 == 1) ? 6 : 4);
    const int nf = 3 + static_cast<int>(rng() % 3);
    const ContactSet c = testing::random_fc_grasp(rng, nf, p, 0.05);
    // Random anisotropic sigmas, log-uniform in [0.02, 0.5].
    Eigen::Matrix2Xd s(2, nf);
    for (int i = 0; i < nf; ++i)
      for (int r = 0; r < 2; ++r) s(r, i) = std::exp(std::log(0.02) + U(rng) * std::log(25.0));
    PongOptions o;
    o.K = (g % 2) ? 8 : 16;
    const PongResult L = pong_bound(c, s, p, o);
    ASSERT_EQ(L.status, PongStatus::Ok) << L.reason;
    MonteCarloOptions mo;
    mo.samples = kSamples;
    std::mt19937_64 mc_rng(1000 + g);
    const MonteCarloResult mc = monte_carlo_pfc(c, s, p, mo, mc_rng);
    ASSERT_EQ(mc.lp_failures, 0);
    const double margin = L.L - (mc.p + 3.0 * mc.standard_error);
    worst_margin = std::max(worst_margin, margin);
    if (margin > 0) {
      ++violations;
      ADD_FAILURE() << "grasp " << g << ": L_fc " << L.L << " > P_fc " << mc.p << " + 3 SE " << mc.standard_error;
    }
    if (L.L > 0.05 && L.L < 0.95) ++informative;
    sum_L += L.L;
    sum_p += mc.p;
  }
  std::printf("[ soundness ] %d grasps x %d samples: %d violations, max L_fc - (p + 3SE) = %.4f, "
              "%d grasps with 0.05 < L_fc < 0.95, mean L_fc %.3f, mean P_fc %.3f\n",
              kGrasps, kSamples, violations, worst_margin, informative, sum_L / kGrasps, sum_p / kGrasps);
  EXPECT_EQ(violations, 0);
  EXPECT_GT(informative, kGrasps / 5) << "the random sigmas should give many informative bounds";
}

TEST(MonteCarlo, ReproducibleAndMatchesCaseC) {
  const ContactSet c = testing::case_c();
  const Eigen::Matrix2Xd s = Eigen::Matrix2Xd::Constant(2, 4, 0.3);
  MonteCarloOptions mo;
  mo.samples = 4000;
  std::mt19937_64 a(7), b(7);
  const MonteCarloResult ra = monte_carlo_pfc(c, s, PyramidOptions{}, mo, a);
  const MonteCarloResult rb = monte_carlo_pfc(c, s, PyramidOptions{}, mo, b);
  EXPECT_EQ(ra.hits, rb.hits);
  // pong-math.md: sigma = 0.3 gives L = 0.049 while Monte Carlo P_fc ~ 0.99.
  EXPECT_NEAR(ra.p, 0.99, 4 * ra.standard_error + 0.005);
  // The anisotropic polygon of finger 0 (sigma 0.2, 0.5): P = 0.41060, Monte Carlo 0.41030 in
  // pong-math.md; here the event is the polygon itself, so estimate it directly.
  const PongResult L = pong_bound(c, s, PyramidOptions{}, PongOptions{});
  std::mt19937_64 rng(3);
  std::normal_distribution<double> N(0.0, 1.0);
  int in = 0;
  const int n = 200000;
  Eigen::Matrix2Xd Y(2, 8);
  for (int k = 0; k < 8; ++k) Y.col(k) = L.theta(k, 0) * Eigen::Vector2d(std::cos(M_PI * k / 4), std::sin(M_PI * k / 4));
  for (int t = 0; t < n; ++t) {
    const Eigen::Vector2d e(0.2 * N(rng), 0.5 * N(rng));
    // Inside the star-shaped polygon: find the sector and test against its edge.
    double ang = std::atan2(e.y(), e.x());
    if (ang < 0) ang += 2 * M_PI;
    const int k = static_cast<int>(ang / (M_PI / 4)) % 8;
    const Eigen::Vector2d a0 = Y.col(k), a1 = Y.col((k + 1) % 8);
    const double cross = (a1 - a0).x() * (e - a0).y() - (a1 - a0).y() * (e - a0).x();
    if (cross >= 0) ++in;
  }
  const double p = static_cast<double>(in) / n, se = std::sqrt(p * (1 - p) / n);
  EXPECT_NEAR(p, 0.41060, 4 * se);
}

}  // namespace
}  // namespace pong::grasp
