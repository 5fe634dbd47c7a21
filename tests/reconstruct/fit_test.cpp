// Fitting tiny synthetic captures: quality reached, determinism, coarse to fine.
#include <gtest/gtest.h>

#include "capture/transforms.h"
#include "datasets/core/files.h"
#include "reconstruct/fit.h"
#include "reconstruct/render.h"
#include "tests/reconstruct/fixtures.h"

namespace pong::reconstruct {
namespace {

TEST(Fit, TinySphereReachesHeldOutPsnr) {
  const capture::Capture cap = capture::read_capture(testing::tiny_capture("sphere", 24, 64));
  const Dataset data = load_dataset(cap, {});
  ASSERT_EQ(data.test.size(), 3u);  // frames 0, 8, 16
  ASSERT_TRUE(data.has_masks);
  const FitResult r = fit(data, testing::fast_options(32));
  EXPECT_EQ(r.grid.dims.maxCoeff(), 33);
  EXPECT_NE(r.bounds.source.find("visual hull"), std::string::npos);
  const EvalResult e = evaluate_views(r.grid, r.occupancy, [&] {
    MarchOptions m;
    m.background = r.background;
    return m;
  }(), data.test, 2);
  std::printf("tiny sphere: held-out PSNR %.2f dB, SSIM %.4f, object-only %.2f dB\n", e.psnr, e.ssim, e.psnr_object);
  // Measured 32.7 dB (SSIM 0.96) here; 26 dB leaves room for libm / compiler differences while
  // failing on a broken gradient or occupancy.
  EXPECT_GT(e.psnr, 26.0);
  EXPECT_GT(e.ssim, 0.9);
  EXPECT_GT(e.psnr_object, 18.0);
  // Training loss goes down over the solves.
  ASSERT_GE(r.solves.size(), 4u);
  EXPECT_LT(r.solves.back().loss, r.solves.front().loss);
}

TEST(Fit, RealCaptureWithoutMasksWorkspaceOrMetricScale) {
  // What a phone capture gives: poses in arbitrary units (here x 7.3), no masks, no workspace.
  const fs::path cap = testing::temp_dir("unmasked") / "capture";
  fs::copy(testing::tiny_capture("sphere", 24, 64), cap, fs::copy_options::recursive);
  Json j = Json::parse(read_file(cap / "transforms.json"));
  j.erase("pong_workspace_min");
  j.erase("pong_workspace_max");
  j["pong_metres_per_unit"] = 1 / 7.3;
  for (auto& f : j["frames"]) {
    f.erase("mask_path");
    for (int r = 0; r < 3; ++r) f["transform_matrix"][r][3] = f["transform_matrix"][r][3].get<double>() * 7.3;
  }
  write_json_atomic(cap / "transforms.json", j);
  const Dataset data = load_dataset(capture::read_capture(cap), {});
  ASSERT_FALSE(data.has_masks);
  const FitResult r = fit(data, testing::fast_options(32));
  EXPECT_EQ(r.bounds.source, "camera frusta");
  // The box holds the sphere (radius 0.05 m = 0.365 units, centre at 0.365 units up) and is not
  // much larger than the region the cameras share.
  EXPECT_TRUE(r.bounds.box.contains(Eigen::Vector3d(0, 0, 0.365)));
  EXPECT_GT(r.bounds.box.sizes().minCoeff(), 0.73);
  EXPECT_LT(r.bounds.box.sizes().maxCoeff(), 6.0);
  MarchOptions m;
  m.background = r.background;
  const EvalResult e = evaluate_views(r.grid, r.occupancy, m, data.test, 2);
  std::printf("unmasked, rescaled capture: held-out PSNR %.2f dB, SSIM %.4f, box size %.2f units\n", e.psnr, e.ssim,
              r.bounds.box.sizes().maxCoeff());
  EXPECT_GT(e.psnr, 24.0);
}

// Mean distortion (Mip-NeRF 360 eq. 15) of the held-out rays that meet the grid: how spread out
// along the rays the rendered weights are.
double mean_distortion(const FitResult& r, const Dataset& data) {
  MarchOptions m;
  m.background = r.background;
  const ParameterMap pm = make_parameter_map(r.grid, r.occupancy);
  std::vector<Sample> scratch;
  double sum = 0;
  int n = 0;
  for (const View& v : data.test)
    for (int p = 0; p < v.width * v.height; ++p) {
      const Ray ray = pixel_ray(v.K, v.c2w_gl, p % v.width + 0.5, p / v.width + 0.5);
      if (render_ray(r.grid, r.occupancy, ray, m).opacity < 0.5) continue;
      sum += ray_loss(r.grid, r.occupancy, pm, ray, RayTarget{}, {0.0, 0.0, 1.0}, m, 1.0, nullptr, &scratch);
      ++n;
    }
  return n ? sum / n : 0;
}

TEST(Fit, DistortionLossThinsTheSurface) {
  const capture::Capture cap = capture::read_capture(testing::tiny_capture("sphere", 24, 64));
  const Dataset data = load_dataset(cap, {});
  FitOptions o = testing::fast_options(32);
  o.loss.distortion = 0;
  const FitResult plain = fit(data, o);
  o.loss.distortion = 0.3;
  const FitResult thin = fit(data, o);
  MarchOptions m;
  m.background = thin.background;
  const EvalResult e = evaluate_views(thin.grid, thin.occupancy, m, data.test, 2);
  const double d_plain = mean_distortion(plain, data), d_thin = mean_distortion(thin, data);
  std::printf("tiny sphere: held-out distortion %.3g without, %.3g with the loss; PSNR %.2f dB with it\n", d_plain,
              d_thin, e.psnr);
  EXPECT_LT(d_thin, 0.8 * d_plain);
  EXPECT_GT(e.psnr, 26.0);  // as without the loss (TinySphereReachesHeldOutPsnr)
}

// Mean squared 7-point Laplacian of the raw density over the active points with six neighbours
// (the quantity FitOptions::laplacian_density penalises).
double mean_squared_laplacian(const FitResult& r) {
  const ParameterMap pm = make_parameter_map(r.grid, r.occupancy);
  const Grid& g = r.grid;
  double sum = 0;
  int64_t n = 0;
  for (int i = 1; i + 1 < g.dims.x(); ++i)
    for (int j = 1; j + 1 < g.dims.y(); ++j)
      for (int k = 1; k + 1 < g.dims.z(); ++k) {
        if (pm.param_of_point[g.point_index(i, j, k)] < 0) continue;
        const double lap = double(g.at(i + 1, j, k)[0]) + g.at(i - 1, j, k)[0] + g.at(i, j + 1, k)[0] +
                           g.at(i, j - 1, k)[0] + g.at(i, j, k + 1)[0] + g.at(i, j, k - 1)[0] - 6.0 * g.at(i, j, k)[0];
        sum += lap * lap;
        ++n;
      }
  return n ? sum / double(n) : 0;
}

TEST(Fit, LaplacianPriorSmoothsTheDensity) {
  // The second-order prior (fit.h laplacian_density) is applied by the fit: the fitted raw density's
  // squared Laplacian drops, the images are still fitted. (Its effect on the dataset objects' meshes
  // is measured in README Surface, "Second-order density prior": not a default.)
  const capture::Capture cap = capture::read_capture(testing::tiny_capture("box", 24, 64));
  const Dataset data = load_dataset(cap, {});
  FitOptions o = testing::fast_options(24);
  const FitResult plain = fit(data, o);
  o.laplacian_density = 3e-3;
  const FitResult smooth = fit(data, o);
  const double e_plain = mean_squared_laplacian(plain), e_smooth = mean_squared_laplacian(smooth);
  MarchOptions m;
  m.background = smooth.background;
  const EvalResult ev = evaluate_views(smooth.grid, smooth.occupancy, m, data.test, 2);
  std::printf("tiny box: mean squared Laplacian of the raw density %.3g without, %.3g with the prior; held-out "
              "PSNR %.2f dB with it\n", e_plain, e_smooth, ev.psnr);
  EXPECT_LT(e_smooth, 0.5 * e_plain);
  EXPECT_GT(ev.psnr, 24.0);
}

TEST(Fit, DeterministicForFixedThreadCount) {
  const capture::Capture cap = capture::read_capture(testing::tiny_capture("sphere", 24, 64));
  const Dataset data = load_dataset(cap, {});
  FitOptions o = testing::fast_options(16);
  o.rays = {4096, 4096};
  o.iterations = {10, 10};
  const FitResult a = fit(data, o), b = fit(data, o);
  EXPECT_EQ(a.grid.data, b.grid.data);
  o.seed = 1;
  const FitResult c = fit(data, o);
  EXPECT_NE(a.grid.data, c.grid.data);  // the seed does choose the rays
}

}  // namespace
}  // namespace pong::reconstruct
