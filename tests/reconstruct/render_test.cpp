// Volume renderer: forward against a closed form, backward against finite differences, and the
// two Ceres objectives (L-BFGS function, LM residuals) against each other.
#include <gtest/gtest.h>

#include <cmath>

#include "datasets/core/error.h"
#include "datasets/core/random.h"
#include "reconstruct/fit.h"
#include "reconstruct/grid.h"
#include "reconstruct/metrics.h"
#include "reconstruct/volume_render.h"

namespace pong::reconstruct {
namespace {

Grid random_grid(uint64_t seed, int cells = 6) {
  Grid g = Grid::covering(Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-1), Eigen::Vector3d::Constant(1)), cells, 1.5, 0);
  Rng rng(seed);
  for (int64_t p = 0; p < g.num_points(); ++p) {
    g.data[p * 4] = float(rng.uniform(-2, 2.5));
    for (int c = 1; c < 4; ++c) g.data[p * 4 + c] = float(rng.uniform(-2, 2));
  }
  return g;
}

Occupancy full(const Grid& g) {
  Occupancy o;
  o.cell_dims = g.cells();
  o.cells.assign(g.num_cells(), 1);
  o.finish(g);
  return o;
}

// Checks every stride-th entry of the trainer's gradient against central differences of its objective (steps
// of 1e-3, rounded to float as the grid stores them); restores the parameters. Returns the entries checked.
int expect_gradient_matches_central_differences(Trainer& t, const std::vector<double>& grad, size_t stride) {
  const std::vector<double> x = t.parameters();
  int checked = 0;
  for (size_t k = 0; k < x.size(); k += stride) {
    std::vector<double> xp = x, xm = x;
    xp[k] = double(float(x[k] + 1e-3));
    xm[k] = double(float(x[k] - 1e-3));
    t.set_parameters(xp);
    const double fp = t.objective(nullptr);
    t.set_parameters(xm);
    const double fm = t.objective(nullptr);
    const double fd = (fp - fm) / (xp[k] - xm[k]);
    EXPECT_NEAR(grad[k], fd, 1e-5 + 2e-4 * std::abs(fd)) << "parameter " << k;
    ++checked;
  }
  t.set_parameters(x);
  return checked;
}

TEST(VolumeRender, ConstantDensityMatchesBeerLambert) {
  Grid g = Grid::covering(Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-1), Eigen::Vector3d::Constant(1)), 8, 1.0, 0);
  for (int64_t p = 0; p < g.num_points(); ++p) {
    g.data[p * 4] = 0.3f;       // sigma = softplus(0.3)
    g.data[p * 4 + 1] = 2.0f;   // red = sigmoid(2)
    g.data[p * 4 + 2] = -1.0f;
    g.data[p * 4 + 3] = 0.0f;
  }
  const Occupancy occ = full(g);
  MarchOptions m;
  m.min_transmittance = 0;
  m.background = Eigen::Vector3d(0.2, 0.4, 0.6);
  Ray r;
  r.origin = Eigen::Vector3d(-3, 0.1, -0.05);
  r.dir = Eigen::Vector3d::UnitX();
  const RayOutput out = render_ray(g, occ, r, m);
  // The grid stores floats: compare with the activations of the stored values.
  const double sigma = softplus(double(0.3f)), dt = m.step_ratio * g.voxel;
  const double n = std::floor(2.0 / dt + 1e-9);
  const double opacity = 1 - std::exp(-sigma * n * dt);
  EXPECT_NEAR(out.opacity, opacity, 1e-9);
  EXPECT_NEAR(out.rgb[0], opacity * sigmoid(2.0) + (1 - opacity) * 0.2, 1e-9);
  EXPECT_NEAR(out.rgb[2], opacity * 0.5 + (1 - opacity) * 0.6, 1e-9);
  // A ray that misses the box renders the background with zero opacity.
  r.origin = Eigen::Vector3d(-3, 5, 0);
  const RayOutput miss = render_ray(g, occ, r, m);
  EXPECT_EQ(miss.opacity, 0);
  EXPECT_EQ(miss.rgb, m.background);
  EXPECT_EQ(miss.median_depth, 0);
  // The median depth: T(t) = exp(-sigma (t - 2)) from the box face at t = 2 reaches 1/2 at
  // 2 + ln 2 / sigma (inside the box), whatever the step.
  r.origin = Eigen::Vector3d(-3, 0.1, -0.05);
  EXPECT_NEAR(render_ray(g, occ, r, m).median_depth, 2 + std::log(2.0) / sigma, 1e-9);
  m.step_ratio = 0.37;
  EXPECT_NEAR(render_ray(g, occ, r, m).median_depth, 2 + std::log(2.0) / sigma, 1e-9);
  // Too little density to reach 1/2: no median depth.
  for (int64_t p = 0; p < g.num_points(); ++p) g.data[p * 4] = -6.0f;
  EXPECT_EQ(render_ray(g, occ, r, m).median_depth, 0);
}

// Mip-NeRF 360 eq. 15 by its definition, O(n^2), from the samples ray_loss kept.
double distortion_brute_force(const Grid& g, const MarchOptions& m, const std::vector<Sample>& samples) {
  const double L = g.voxel * (g.dims.maxCoeff() - 1), delta = m.step_ratio * g.voxel / L;
  std::vector<double> w;
  double T = 1;
  for (const Sample& s : samples) {
    const double alpha = 1 - std::exp(-s.tau);
    w.push_back(T * alpha);
    T *= 1 - alpha;
  }
  double l = 0;
  for (size_t i = 0; i < w.size(); ++i) {
    for (size_t j = 0; j < w.size(); ++j) l += w[i] * w[j] * std::abs(samples[i].t - samples[j].t) / L;
    l += w[i] * w[i] * delta / 3;
  }
  return l;
}

TEST(VolumeRender, DistortionLossMatchesItsDefinition) {
  const Grid g = random_grid(21);
  const Occupancy occ = full(g);
  const ParameterMap pm = make_parameter_map(g, occ);
  MarchOptions m;
  RayTarget t;
  t.mask = 1;
  std::vector<Sample> scratch;
  Rng rng(5);
  int checked = 0;
  for (int i = 0; i < 8; ++i) {
    Ray r;
    r.origin = Eigen::Vector3d(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), -3);
    r.dir = (Eigen::Vector3d(rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), 0) - r.origin).normalized();
    const double plain = ray_loss(g, occ, pm, r, t, {1.0, 0.5, 0.0}, m, 1.0, nullptr, &scratch);
    const double with = ray_loss(g, occ, pm, r, t, {1.0, 0.5, 0.7}, m, 1.0, nullptr, &scratch);
    ASSERT_GT(scratch.size(), 3u);
    const double brute = distortion_brute_force(g, m, scratch);
    EXPECT_GT(brute, 1e-4);
    EXPECT_NEAR(with - plain, 0.7 * brute, 1e-12 + 1e-9 * brute);
    ++checked;
  }
  EXPECT_EQ(checked, 8);
  // A thin opaque shell has a smaller distortion than the same opacity spread through the volume.
  Grid thin = g, thick = g;
  for (int64_t p = 0; p < g.num_points(); ++p) {
    const double x = g.origin.z() + g.voxel * (p % g.dims.z());
    thin.data[p * 4] = std::abs(x) < 0.4 ? 6.0f : -8.0f;
    thick.data[p * 4] = 0.5f;
  }
  Ray r;
  r.origin = Eigen::Vector3d(0.1, 0.1, -3);
  r.dir = Eigen::Vector3d::UnitZ();
  m.min_transmittance = 0;
  const double o_thin = render_ray(thin, occ, r, m).opacity, o_thick = render_ray(thick, occ, r, m).opacity;
  ASSERT_GT(std::min(o_thin, o_thick), 0.9);
  const RayLossWeights only{0.0, 0.0, 1.0};
  EXPECT_LT(ray_loss(thin, occ, pm, r, t, only, m, 1.0, nullptr, &scratch),
            0.5 * ray_loss(thick, occ, pm, r, t, only, m, 1.0, nullptr, &scratch));
}

TEST(VolumeRender, DepthSpreadMatchesItsDefinitionAndPaysForAHaze) {
  // L_spread (volume_render.h) against a brute-force sum over the ray's samples, and its purpose: a
  // haze in front of an opaque step plus a leak through it can give the target's expected depth D
  // exactly (L_depth = 0) while the spread term still pays for it.
  const Grid g = random_grid(23);
  const Occupancy occ = full(g);
  const ParameterMap pm = make_parameter_map(g, occ);
  MarchOptions m;
  m.min_transmittance = 0;
  std::vector<Sample> scratch;
  Ray r;
  r.origin = Eigen::Vector3d(0.1, -0.05, -3);
  r.dir = Eigen::Vector3d::UnitZ();
  double t_in = 0, t_far = 0;
  const Eigen::AlignedBox3d box(g.origin, g.origin + g.voxel * (g.dims - Eigen::Vector3i::Ones()).cast<double>());
  ASSERT_TRUE(intersect_box(r, box, &t_in, &t_far));
  const double L = g.voxel * (g.dims.maxCoeff() - 1);
  RayTarget t;
  t.depth = 3.1f;
  const RayLossWeights spread_only{0.0, 0.0, 0.0, 0.0, 1.0};
  // With a gradient buffer the scratch keeps the ray's samples (their alphas) for the brute force.
  std::vector<double> gbuf(size_t(pm.num_active()) * kChannels, 0.0);
  const double l = ray_loss(g, occ, pm, r, t, spread_only, m, 1.0, gbuf.data(), &scratch);
  ASSERT_GT(scratch.size(), 5u);
  double T = 1, brute = 0;
  for (const Sample& s : scratch) {
    brute += T * s.alpha * std::pow((s.t - t.depth) / L, 2);
    T *= 1 - s.alpha;
  }
  brute += T * std::pow((t_far - t.depth) / L, 2);
  EXPECT_NEAR(l, brute, 1e-12 + 1e-9 * brute);
  // A sharp opaque step at z = 0 against a haze from z = -0.6 to 0.6 whose leak puts D at the same place.
  Grid step = g, haze = g;
  for (int64_t p = 0; p < g.num_points(); ++p) {
    const double z = g.origin.z() + g.voxel * double(p % g.dims.z());
    step.data[p * 4] = z > 0 ? 8.0f : -12.0f;
    haze.data[p * 4] = std::abs(z) < 0.6 ? -0.4f : -12.0f;
  }
  const RayOutput o_step = render_ray(step, occ, r, m), o_haze = render_ray(haze, occ, r, m);
  auto expected_D = [&](const Grid& grid) {  // D with the background term, as L_depth has it
    ray_loss(grid, occ, pm, r, t, spread_only, m, 1.0, gbuf.data(), &scratch);
    double Tk = 1, D = 0;
    for (const Sample& s : scratch) D += Tk * s.alpha * s.t, Tk *= 1 - s.alpha;
    return D + Tk * t_far;
  };
  ASSERT_GT(o_step.opacity, 0.999);
  ASSERT_LT(o_haze.opacity, 0.95);  // the haze leaks
  RayTarget at;
  at.depth = float(expected_D(haze));  // the haze's D is exactly on target
  const RayLossWeights depth_only{0.0, 0.0, 0.0, 1.0, 0.0};
  EXPECT_LT(ray_loss(haze, occ, pm, r, at, depth_only, m, 1.0, nullptr, &scratch), 1e-12);
  RayTarget at_step;
  at_step.depth = float(expected_D(step));
  const double spread_step = ray_loss(step, occ, pm, r, at_step, spread_only, m, 1.0, nullptr, &scratch);
  const double spread_haze = ray_loss(haze, occ, pm, r, at, spread_only, m, 1.0, nullptr, &scratch);
  EXPECT_GT(spread_haze, 10 * spread_step);
  // Without a depth target the term is off.
  EXPECT_EQ(ray_loss(haze, occ, pm, r, RayTarget{}, spread_only, m, 1.0, nullptr, &scratch), 0.0);
}

// Checks every 7th parameter (all channels in turn); `min_nonzero` of them must have a gradient
// above 1e-4 so that the check is not vacuous.
void check_gradient(const RayLossWeights& w, uint64_t seed, int min_nonzero);

TEST(VolumeRender, GradientMatchesFiniteDifferences) { check_gradient({1.0, 0.5, 0.0}, 7, 20); }

TEST(VolumeRender, GradientWithDistortionMatchesFiniteDifferences) {
  check_gradient({1.0, 0.5, 0.3}, 8, 20);
  check_gradient({0.0, 0.0, 1.0}, 9, 5);  // the distortion alone: density parameters only
}

void check_gradient(const RayLossWeights& w, uint64_t seed, int min_nonzero) {
  Grid g = random_grid(seed);
  const Occupancy occ = full(g);
  const ParameterMap pm = make_parameter_map(g, occ);
  MarchOptions m;
  m.min_transmittance = 0;  // early termination is a (tiny) discontinuity: keep the function smooth
  m.background = Eigen::Vector3d(0.9, 0.8, 0.1);
  Rng rng(3);
  std::vector<Ray> rays;
  std::vector<RayTarget> targets;
  for (int i = 0; i < 6; ++i) {
    Ray r;
    r.origin = Eigen::Vector3d(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), -3);
    r.dir = (Eigen::Vector3d(rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), 0) - r.origin).normalized();
    rays.push_back(r);
    RayTarget t;
    for (int c = 0; c < 3; ++c) t.rgb[c] = float(rng.uniform());
    t.mask = i % 2 ? 1.0f : 0.0f;
    targets.push_back(t);
  }
  std::vector<Sample> scratch;
  auto total = [&](std::vector<double>* grad) {
    double l = 0;
    for (size_t i = 0; i < rays.size(); ++i)
      l += ray_loss(g, occ, pm, rays[i], targets[i], w, m, 1.0, grad ? grad->data() : nullptr, &scratch);
    return l;
  };
  std::vector<double> grad(pm.num_active() * kChannels, 0.0);
  total(&grad);
  int checked = 0, nonzero = 0;
  for (size_t k = 0; k < grad.size(); k += 7) {
    const int64_t point = pm.point_of_param[k / kChannels];
    float& v = g.data[point * kChannels + k % kChannels];
    const float v0 = v;
    v = v0 + 1e-3f;
    const double hp = double(v) - v0, fp = total(nullptr);
    v = v0 - 1e-3f;
    const double hm = double(v0) - v, fm = total(nullptr);
    v = v0;
    const double fd = (fp - fm) / (hp + hm);
    EXPECT_NEAR(grad[k], fd, 2e-4 * std::max(1.0, std::abs(fd))) << "parameter " << k;
    ++checked;
    nonzero += std::abs(grad[k]) > 1e-4;
  }
  EXPECT_GT(checked, 100);
  EXPECT_GE(nonzero, min_nonzero);  // the check is not vacuous
}

// A two-view dataset looking at the unit box, with random targets (no capture on disk needed).
Dataset tiny_dataset() {
  Dataset d;
  d.has_masks = true;
  Rng rng(11);
  for (int v = 0; v < 2; ++v) {
    View view;
    view.frame = v;
    view.width = view.height = 8;
    view.K << 8, 0, 4, 0, 8, 4, 0, 0, 1;
    const double a = v * 1.2;
    const Eigen::Vector3d eye(3 * std::cos(a), 3 * std::sin(a), 0.5);
    const Eigen::Vector3d back = eye.normalized(), right = Eigen::Vector3d::UnitZ().cross(back).normalized();
    view.c2w_gl.setIdentity();
    view.c2w_gl.block<3, 1>(0, 0) = right;
    view.c2w_gl.block<3, 1>(0, 1) = back.cross(right);
    view.c2w_gl.block<3, 1>(0, 2) = back;
    view.c2w_gl.block<3, 1>(0, 3) = eye;
    for (int p = 0; p < 64; ++p) {
      for (int c = 0; c < 3; ++c) view.rgb.push_back(float(rng.uniform()));
      view.mask.push_back(p % 3 ? 1.0f : 0.0f);
    }
    d.train.push_back(view);
  }
  return d;
}

FitOptions tiny_options() {
  FitOptions o;
  o.march.min_transmittance = 0;
  o.march.background = Eigen::Vector3d(1, 1, 1);
  o.tv_density = 1e-2;  // large enough that the TV part of the gradient is exercised
  o.tv_color = 3e-2;
  o.loss.distortion = 0;  // the LM residuals have no distortion term: both objectives are the same without it
  o.threads = 2;
  return o;
}

TEST(Objective, TrainerGradientWithTvMatchesFiniteDifferences) {
  const Dataset d = tiny_dataset();
  Grid g = random_grid(5, 4);
  Occupancy occ = full(g);
  occ.cells[0] = 0;  // some fixed points, so TV edges to fixed neighbours are exercised
  occ.cells[5] = 0;
  occ.finish(g);
  FitOptions o = tiny_options();
  o.loss.distortion = 0.2;  // exercised through the trainer too (L-BFGS only)
  o.laplacian_density = 3e-2;  // and the second-order density prior
  Trainer t(d, o, g, occ);
  ASSERT_GT(t.num_candidates(), 50);
  t.sample_rays(40, 1);
  std::vector<double> grad;
  t.objective(&grad);
  EXPECT_GT(expect_gradient_matches_central_differences(t, grad, 3), 50);
}

TEST(Objective, DepthTermGradientMatchesFiniteDifferences) {
  // The depth term (volume_render.h L_depth) through the trainer: targets from the views' sensor
  // depth maps (some pixels invalid), rays with and without a target, the background term t_far.
  Dataset d = tiny_dataset();
  Rng rng(3);
  for (View& v : d.train) {
    v.sensor_depth.resize(size_t(v.width) * v.height);
    for (float& z : v.sensor_depth) z = rng.uniform() < 0.2 ? 0.0f : float(rng.uniform(2.0, 3.6));
  }
  d.train_depth_views = int(d.train.size());
  Grid g = random_grid(21, 4);
  const Occupancy occ = full(g);
  FitOptions o = tiny_options();
  o.loss.depth = 0.5;
  o.loss.depth_spread = 0.7;  // the spread term on the same targets
  o.loss.distortion = 0.1;  // all three share the backward pass's per-sample loop
  Trainer t(d, o, g, occ);
  t.sample_rays(40, 5);
  std::vector<double> grad;
  const double f_depth = t.objective(&grad);
  // The term is in the objective (not a no-op): without it the objective is smaller.
  FitOptions o0 = o;
  o0.loss.depth = 0;
  Trainer t0(d, o0, g, occ);
  t0.sample_rays(40, 5);
  const double f_spread = t0.objective(nullptr);
  EXPECT_LT(f_spread, f_depth - 1e-4);
  o0.loss.depth_spread = 0;  // and the spread term too
  Trainer t00(d, o0, g, occ);
  t00.sample_rays(40, 5);
  EXPECT_LT(t00.objective(nullptr), f_spread - 1e-4);
  // The spread term alone, without the mean-depth term: its own gradient.
  FitOptions os = o;
  os.loss.depth = 0;
  Trainer ts(d, os, g, occ);
  ts.sample_rays(40, 5);
  std::vector<double> grad_s;
  ts.objective(&grad_s);
  EXPECT_GT(expect_gradient_matches_central_differences(ts, grad_s, 4), 50);
  EXPECT_GT(expect_gradient_matches_central_differences(t, grad, 4), 50);  // the density channel: all depth touches
  // The LM residuals have neither depth term: each is refused by name.
  o.solver = Solver::kLmCgnr;
  o.loss.distortion = 0;
  auto expect_refused = [](const FitOptions& opts, const std::string& message) {
    try {
      opts.check();
      ADD_FAILURE() << "accepted; expected: " << message;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
    }
  };
  expect_refused(o, "depth: not available with the lm solver");
  o.loss.depth = 0;
  o.loss.depth_spread = 1;
  expect_refused(o, "depth_spread: not available with the lm solver");
}

TEST(Objective, LevenbergMarquardtResidualsGiveTheSameGradient) {
  // J^T r from the LM residual blocks equals the hand-written L-BFGS gradient: checks every
  // residual Jacobian (colour, mask, TV) against the backward pass tested above.
  const Dataset d = tiny_dataset();
  const Grid g = random_grid(13, 4);
  Occupancy occ = full(g);
  occ.cells[3] = 0;
  occ.finish(g);
  Trainer t(d, tiny_options(), g, occ);
  t.sample_rays(50, 4);
  std::vector<double> g_lbfgs, g_lm;
  const double f = t.objective(&g_lbfgs);
  const double f_lm = t.lm_objective(&g_lm);
  EXPECT_NEAR(f_lm, f, 1e-9 * f);
  ASSERT_EQ(g_lm.size(), g_lbfgs.size());
  double max_abs = 0;
  for (size_t k = 0; k < g_lm.size(); ++k) {
    EXPECT_NEAR(g_lm[k], g_lbfgs[k], 1e-9 + 1e-7 * std::abs(g_lbfgs[k])) << "parameter " << k;
    max_abs = std::max(max_abs, std::abs(g_lbfgs[k]));
  }
  EXPECT_GT(max_abs, 1e-4);
}

TEST(Objective, LevenbergMarquardtMinimisesTheSameObjective) {
  const Dataset d = tiny_dataset();
  const Grid g = random_grid(9, 4);
  Trainer lm(d, tiny_options(), g, full(g));
  lm.sample_rays(60, 2);
  const double f0 = lm.objective(nullptr);
  const SolveReport r = lm.solve_lm(5);
  const double f1 = lm.objective(nullptr);
  // Ceres' final cost (1/2 sum of squared residuals) is the L-BFGS objective at the same point.
  EXPECT_NEAR(r.loss, f1, 1e-6 * f1);
  EXPECT_LT(f1, 0.7 * f0);
  Trainer lb(d, tiny_options(), g, full(g));
  lb.sample_rays(60, 2);
  EXPECT_DOUBLE_EQ(lb.objective(nullptr), f0);
  lb.solve_lbfgs(20);
  EXPECT_LT(lb.objective(nullptr), 0.7 * f0);
}

TEST(Metrics, PsnrAndSsim) {
  std::vector<float> a(32 * 32 * 3), b;
  Rng rng(1);
  for (auto& v : a) v = float(rng.uniform());
  b = a;
  EXPECT_NEAR(ssim(a, b, 32, 32), 1.0, 1e-12);
  for (auto& v : b) v += 0.1f;
  EXPECT_NEAR(psnr(a, b), 20.0, 1e-4);  // MSE 0.01
  // A constant shift lowers SSIM only through the luminance term: (2 mx my + C1) / (mx^2 + my^2 + C1).
  const double s = ssim(a, b, 32, 32);
  EXPECT_LT(s, 1.0);
  EXPECT_GT(s, 0.9);
  std::vector<float> noise(a.size());
  for (auto& v : noise) v = float(rng.uniform());
  EXPECT_LT(ssim(a, noise, 32, 32), 0.1);  // independent images
}

}  // namespace
}  // namespace pong::reconstruct
