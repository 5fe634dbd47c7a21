// Fitting tiny synthetic captures: quality reached, determinism, coarse to fine.
#include <gtest/gtest.h>

#include "capture/transforms.h"
#include "datasets/object.h"
#include "datasets/core/error.h"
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

// RMS distance (m) of the fitted surface (median depth, the opacity-1/2 level set) from two flat
// faces of the builtin box, probed by rays along the faces' normals over their inner 70%: the top
// (z = z_max) and the +x side (x = x_max). A probe ray that never reaches opacity 1/2 counts as
// 1 cm off.
double flat_face_rms(const FitResult& r, const Eigen::AlignedBox3d& truth) {
  MarchOptions m;
  m.background = r.background;
  const Eigen::Vector3d hi = truth.max(), c = truth.center(), h = 0.35 * truth.sizes();
  double sum = 0;
  int n = 0;
  auto probe = [&](const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double face_t) {
    Ray ray;
    ray.origin = origin;
    ray.dir = dir;
    const RayOutput out = render_ray(r.grid, r.occupancy, ray, m);
    const double e = out.median_depth > 0 ? out.median_depth - face_t : 0.01;
    sum += e * e;
    ++n;
  };
  for (int i = 0; i <= 10; ++i)
    for (int j = 0; j <= 10; ++j) {
      const double a = -1 + 0.2 * i, b = -1 + 0.2 * j;
      probe(Eigen::Vector3d(c.x() + a * h.x(), c.y() + b * h.y(), hi.z() + 0.03), -Eigen::Vector3d::UnitZ(), 0.03);
      probe(Eigen::Vector3d(hi.x() + 0.03, c.y() + a * h.y(), c.z() + b * h.z()), -Eigen::Vector3d::UnitX(), 0.03);
    }
  return std::sqrt(sum / n);
}

TEST(Fit, DepthSupervisionFlattensAOneColourFace) {
  // The builtin box is one colour: on its faces the photometric loss cannot see the shape (issue 5,
  // README Surface "Depth supervision"). With the capture's depth maps as targets the faces come
  // out flatter and in place; without the term the same check fails.
  const capture::Capture cap = capture::read_capture(testing::tiny_capture("box", 24, 64, true));
  LoadOptions lo;
  lo.train_depth = true;
  const Dataset data = load_dataset(cap, lo);
  ASSERT_EQ(data.train_depth_views, 21);
  for (const View& v : data.test) ASSERT_TRUE(v.sensor_depth.empty());  // held-out views never train
  datasets::BuiltinOptions bo;
  bo.resolution = 48;
  const datasets::Object obj = datasets::make_builtin_object("box", bo);
  const Eigen::AlignedBox3d truth(obj.mesh.bbox_min().cast<double>(), obj.mesh.bbox_max().cast<double>());
  FitOptions o = testing::fast_options(32);
  const FitResult plain = fit(data, o);
  o.loss.depth = 10;
  const FitResult depth = fit(data, o);
  const double e_plain = flat_face_rms(plain, truth), e_depth = flat_face_rms(depth, truth);
  MarchOptions m;
  m.background = depth.background;
  const EvalResult ev = evaluate_views(depth.grid, depth.occupancy, m, data.test, 2);
  std::printf("tiny box: flat faces RMS %.3f mm without, %.3f mm with depth supervision; held-out PSNR %.2f dB with it\n",
              1e3 * e_plain, 1e3 * e_depth, ev.psnr);
  EXPECT_LT(e_depth, 0.6 * e_plain);
  EXPECT_GT(ev.psnr, 24.0);
  // A capture without depth maps is refused by name when the term is on.
  const Dataset no_depth = load_dataset(capture::read_capture(testing::tiny_capture("box", 24, 64)), lo);
  try {
    fit(no_depth, o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no training view has a depth map"), std::string::npos) << e.what();
  }
}

TEST(Fit, DepthMapsAreReadInWorldUnits) {
  // The maps hold metres; views, rays and depth targets are in world units. A capture whose unit is
  // 2 m (metres_per_unit 2) gives half the values of the same maps at 1 m per unit.
  capture::Capture cap = capture::read_capture(testing::tiny_capture("box", 24, 64, true));
  LoadOptions lo;
  lo.train_depth = true;
  const Dataset metres = load_dataset(cap, lo);
  cap.metres_per_unit = 2.0;
  const Dataset units = load_dataset(cap, lo);
  ASSERT_FALSE(metres.train.empty());
  int compared = 0;
  for (size_t v = 0; v < metres.train.size(); ++v) {
    ASSERT_EQ(metres.train[v].sensor_depth.size(), units.train[v].sensor_depth.size());
    for (size_t p = 0; p < metres.train[v].sensor_depth.size(); ++p)
      if (metres.train[v].sensor_depth[p] > 0) {
        EXPECT_FLOAT_EQ(units.train[v].sensor_depth[p], 0.5f * metres.train[v].sensor_depth[p]);
        ++compared;
      }
  }
  EXPECT_GT(compared, 1000);
  for (size_t v = 0; v < metres.test.size(); ++v)
    for (size_t p = 0; p < metres.test[v].depth.size(); ++p)
      if (metres.test[v].depth[p] > 0) {
        EXPECT_FLOAT_EQ(units.test[v].depth[p], 0.5f * metres.test[v].depth[p]);
      }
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
