// Density-grid and mesh-SDF surfaces against known geometry, level selection, bad grids.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <chrono>
#include <random>

#include "capture/image.h"
#include "datasets/core/error.h"
#include "datasets/object.h"
#include "surface/density_surface.h"
#include "surface/level_selection.h"
#include "surface/mesh_sdf_surface.h"
#include "surface_fixtures.h"

using namespace pong;
using namespace pong::surface;
using namespace pong::surface::testing;
using Eigen::Vector3d;

namespace {
std::vector<Vector3d> directions(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  std::vector<Vector3d> d;
  for (int i = 0; i < n; ++i) d.push_back(Vector3d(g(rng), g(rng), g(rng)).normalized());
  return d;
}
}  // namespace

TEST(DensitySurface, RecoversTheSpheresRadiusNormalAndCurvature) {
  const double r = 0.05;
  const reconstruct::Grid grid = density_grid([&](const Vector3d& x) { return sphere_sdf(x, r); }, 0.08, 64);
  const DensitySurface s(grid, 1.0, 50.0);  // half maximum
  EXPECT_NEAR(s.smoothing_m(), 1.5 * grid.voxel, 1e-12);  // the default
  // Accuracy measured on this case (density edge sharper than a voxel, radius 20 voxels):
  // radius 0.29 mm, normal 0.07 deg, curvature 6.8%, |grad s| - 1 6%; limits leave a small margin.
  for (const Vector3d& d : directions(40, 11)) {
    const Vector3d x = s.project(r * d, 1e-10);
    // The blurred sphere's half-maximum level set sits within 0.2 mm of the true radius.
    EXPECT_NEAR(x.norm(), r, 4e-4);
    const SurfacePoint p = s.point(x);
    EXPECT_LT(std::acos(std::min(1.0, p.normal().dot(d))), 0.2 * M_PI / 180);  // < 0.2 degree
    EXPECT_NEAR(p.curvature.kappa1, 1 / r, 0.08 / r);
    EXPECT_NEAR(p.curvature.kappa2, 1 / r, 0.08 / r);
    // Normalised: |grad s| ~ 1 on the surface, so s ~ signed distance nearby.
    EXPECT_NEAR(p.curvature.gradient_norm, 1, 0.1);
    EXPECT_NEAR(s.value(x + 0.001 * d), 0.001, 2e-4);
    EXPECT_LT(s.value(x - 0.001 * d), 0);  // negative inside
  }
  // Defined far off the grid: finite value and gradient.
  double v;
  Vector3d g;
  s.evaluate(Vector3d(3, -2, 1), &v, &g, nullptr);
  EXPECT_TRUE(std::isfinite(v) && g.allFinite());
  EXPECT_GT(v, 0);
}

// A fingertip several centimetres out sees a flat density (no gradient): the projection still lands
// on the closest point of the surface (the initial grasp guesses depend on it).
TEST(DensitySurface, ProjectsPointsFarFromTheObjectOntoTheClosestSurfacePoint) {
  const double r = 0.03;
  const reconstruct::Grid grid = density_grid([&](const Vector3d& x) { return sphere_sdf(x, r); }, 0.08, 48);
  const DensitySurface s(grid, 1.0, 50.0);
  double v;
  Vector3d g;
  s.evaluate(Vector3d(0.07, 0, 0), &v, &g, nullptr);
  ASSERT_LT(g.norm(), 1e-3);  // the case at stake: Newton from here has no direction
  // At 3.3 mm voxels the smoothed 3 cm sphere's level set sits ~0.85 mm inside r: compare with it.
  const double radius = s.project(Vector3d(0, 0, r), 1e-10).norm();
  EXPECT_NEAR(radius, r, 1.5e-3);
  for (const Vector3d& d : directions(20, 5)) {
    for (double dist : {0.0, 0.002, 0.02, 0.045}) {
      const Vector3d x = s.project((r + dist) * d, 1e-9);
      EXPECT_NEAR(x.norm(), radius, 1e-4) << dist;
      // The closest point lies on the same ray, up to the start's facet error (under a voxel).
      EXPECT_LT((x.normalized() - d).norm() * radius, grid.voxel) << dist;
      EXPECT_LT(std::abs(s.value(x)), 1e-8);
    }
  }
  EXPECT_THROW(s.project(Vector3d(NAN, 0, 0)), NumericalError);
}

TEST(DensitySurface, LevelWithoutSurfaceAndNaNsAreClearErrors) {
  const reconstruct::Grid grid = density_grid([](const Vector3d& x) { return sphere_sdf(x); }, 0.08, 16);
  try {
    DensitySurface s(grid, 1.0, 1e6);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no surface at density level 1e+06"), std::string::npos) << e.what();
  }
  reconstruct::Grid bad = grid;
  bad.at(3, 4, 5)[0] = NAN;
  try {
    DensitySurface s(bad, 1.0, 50.0);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("non-finite raw density"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("(3, 4, 5)"), std::string::npos) << e.what();
  }
}

// A post-activation grid (reconstruct/grid.h): raw density a linear ramp across the surface, 4 per
// voxel, clamped to [-12, 8] like a fit's empty space and interior. Its activated samples are a near
// step at the points (the sub-voxel position is lost); the raw field keeps it.
reconstruct::Grid ramp_grid(double r, double half, int cells) {
  reconstruct::Grid g = reconstruct::Grid::covering(
      Eigen::AlignedBox3d(Vector3d::Constant(-half), Vector3d::Constant(half)), cells, 1.0, 0.0f);
  for (int i = 0; i < g.dims.x(); ++i)
    for (int j = 0; j < g.dims.y(); ++j)
      for (int k = 0; k < g.dims.z(); ++k)
        g.at(i, j, k)[0] = float(std::clamp(-4 * sphere_sdf(g.point_position(i, j, k), r) / g.voxel, -12.0, 8.0));
  return g;
}

struct SphereErrors {
  double radius_m = 0, normal_deg = 0;  // worst over the directions
};

SphereErrors sphere_errors(const DensitySurface& s, double r) {
  SphereErrors e;
  for (const Vector3d& d : directions(60, 7)) {
    const Vector3d x = s.project(r * d, 1e-10);
    e.radius_m = std::max(e.radius_m, std::abs(x.norm() - r));
    e.normal_deg = std::max(e.normal_deg, std::acos(std::min(1.0, s.point(x).normal().dot(x.normalized()))) * 180 / M_PI);
  }
  return e;
}

TEST(DensitySurface, RawFieldKeepsTheSubVoxelPositionTheActivatedSamplesLose) {
  const double r = 0.05;
  const reconstruct::Grid grid = ramp_grid(r, 0.08, 32);  // 5 mm voxels
  const double smoothing = 0.5 * grid.voxel;
  const double level = raw_level(std::log(2.0), grid.density_scale);  // raw 0: the true sphere
  EXPECT_NEAR(level, 0, 1e-12);
  const DensitySurface raw(gaussian_smoothed(raw_density_samples(grid, 1.0), smoothing), level, smoothing);
  const DensitySurface act(gaussian_smoothed(density_samples(grid, 1.0), smoothing), std::log(2.0), smoothing);
  const SphereErrors er = sphere_errors(raw, r), ea = sphere_errors(act, r);
  std::printf("raw: %.3f mm %.2f deg; activated: %.3f mm %.2f deg\n", 1e3 * er.radius_m, er.normal_deg, 1e3 * ea.radius_m,
              ea.normal_deg);
  // Measured: raw 0.121 mm / 0.16 deg, the radius error being the smoothing's own shift of a
  // distance-like field's level set, sigma^2 / r = 0.125 mm; activated 0.92 mm / 2.3 deg.
  EXPECT_LT(er.radius_m, 0.15e-3);
  EXPECT_LT(er.normal_deg, 0.5);
  EXPECT_GT(ea.normal_deg, 3 * er.normal_deg);
  EXPECT_GT(ea.radius_m, 3 * er.radius_m);
  // Activation of the raw samples is the density path's field.
  const ScalarGrid a = activated(raw_density_samples(grid, 1.0), grid.density_scale), d = density_samples(grid, 1.0);
  for (size_t i = 0; i < a.values.size(); i += 97) EXPECT_NEAR(a.values[i], d.values[i], 1e-9 * (1 + d.values[i]));
}

TEST(DensitySurface, RawFieldBadInputsAreClearErrors) {
  EXPECT_THROW(raw_level(0.0, 1.0), InputError);
  EXPECT_THROW(raw_level(-1.0, 1.0), InputError);
  EXPECT_THROW(raw_level(1.0, 0.0), InputError);
  EXPECT_THROW(raw_level(NAN, 1.0), InputError);
  EXPECT_EQ(parse_density_field("raw"), DensityField::kRaw);
  EXPECT_EQ(parse_density_field(density_field_name(DensityField::kActivated)), DensityField::kActivated);
  try {
    parse_density_field("log");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'log'"), std::string::npos) << e.what();
  }
  reconstruct::Grid bad = ramp_grid(0.05, 0.08, 16);
  bad.at(1, 2, 3)[0] = INFINITY;
  try {
    raw_density_samples(bad, 1.0, "g.npy");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("g.npy: 1 non-finite raw density"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("(1, 2, 3)"), std::string::npos) << e.what();
  }
  reconstruct::Grid empty;
  EXPECT_THROW(raw_density_samples(empty, 1.0), InputError);
}

TEST(LevelSelection, GradientCriterionFindsTheHalfMaximumOfABlurredSphere) {
  const double r = 0.05;
  const reconstruct::Grid grid = density_grid([&](const Vector3d& x) { return sphere_sdf(x, r); }, 0.08, 64);
  const ScalarGrid d = gaussian_smoothed(density_samples(grid, 1.0), grid.voxel);
  const LevelChoice c = select_level(d, {});
  EXPECT_EQ(c.method, LevelMethod::kGradient);
  EXPECT_NE(c.reason.find("automatic"), std::string::npos);
  const DensitySurface s(d, c.level, grid.voxel);
  EXPECT_NEAR(s.project(Vector3d(r, 0, 0)).norm(), r, 5e-4) << "level " << c.level;
  // The user's level is kept and reported.
  LevelOptions user;
  user.user_level = 20.0;
  const LevelChoice u = select_level(d, user);
  EXPECT_EQ(u.method, LevelMethod::kUser);
  EXPECT_EQ(u.level, 20.0);
  user.user_level = 1e9;
  EXPECT_THROW(select_level(d, user), InputError);
}

TEST(LevelSelection, EmptyGridHasNoLevelCrossing) {
  ScalarGrid d;
  d.dims = {8, 8, 8};
  d.spacing = 0.01;
  d.values.assign(512, 0.0);
  try {
    select_level(d, {});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no level crossing"), std::string::npos) << e.what();
  }
}

TEST(LevelSelection, SilhouettesFindTheMaskedSurfaceWhereTheGradientCriterionDoesNot) {
  // The density's half maximum sits 2 mm outside the true sphere (whose silhouettes are the masks).
  const double r = 0.04, shift = 0.002;
  const reconstruct::Grid grid = density_grid([&](const Vector3d& x) { return sphere_sdf(x, r); }, 0.07, 64, 100, 1e-3, shift);
  const ScalarGrid d = gaussian_smoothed(density_samples(grid, 1.0), grid.voxel);
  const auto dir = temp_dir("silhouettes");
  capture::Capture cap;
  cap.root = dir;
  const int W = 160, H = 120;
  capture::Intrinsics in;
  in.width = W, in.height = H, in.fx = in.fy = 300, in.cx = W / 2.0, in.cy = H / 2.0;
  int n = 0;
  for (const Vector3d& eye_dir : directions(6, 5)) {
    const Vector3d eye = 0.3 * eye_dir;
    // Camera looking at the origin (OpenGL axes: -z forward).
    const Vector3d back = eye.normalized();
    const Vector3d right = Vector3d::UnitZ().cross(back).normalized(), up = back.cross(right);
    capture::Frame f;
    f.intrinsics = in;
    f.c2w_gl.setIdentity();
    f.c2w_gl.block<3, 1>(0, 0) = right;
    f.c2w_gl.block<3, 1>(0, 1) = up;
    f.c2w_gl.block<3, 1>(0, 2) = back;
    f.c2w_gl.block<3, 1>(0, 3) = eye;
    capture::ImageU8 mask(W, H, 1, 0);
    const Eigen::Matrix4d cv = f.c2w_cv();
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        const Vector3d ray = (cv.block<3, 3>(0, 0) * Vector3d((u + 0.5 - in.cx) / in.fx, (v + 0.5 - in.cy) / in.fy, 1)).normalized();
        const double b = (eye - eye.dot(ray) * ray).norm();  // closest approach to the centre
        mask.at(u, v) = b < r ? 255 : 0;
      }
    f.mask_path = dir / ("mask_" + std::to_string(n++) + ".png");
    capture::write_image_atomic(*f.mask_path, mask);
    cap.frames.push_back(f);
  }
  LevelOptions o;
  o.capture = &cap;
  o.rays_per_view = W * H;
  const LevelChoice c = select_level(d, o);
  EXPECT_EQ(c.method, LevelMethod::kSilhouettes);
  EXPECT_EQ(c.views_used, 6);
  EXPECT_GT(c.silhouette_iou, 0.97);
  const double r_sil = DensitySurface(d, c.level, grid.voxel).project(Vector3d(r, 0, 0)).norm();
  EXPECT_NEAR(r_sil, r, 6e-4) << "level " << c.level;
  const LevelChoice g = select_level(d, {});
  const double r_grad = DensitySurface(d, g.level, grid.voxel).project(Vector3d(r, 0, 0)).norm();
  EXPECT_GT(r_grad - r, 1.5e-3);  // the gradient criterion alone lands on the density's half maximum
  std::filesystem::remove_all(dir);
}

TEST(MeshSdfSurface, MatchesTheExactDistanceAndTheSpheresCurvature) {
  datasets::BuiltinOptions bo;
  bo.resolution = 64;  // 38k triangles
  const datasets::Object sphere = datasets::make_builtin_object("sphere", bo);  // radius 0.05, resting on z = 0
  const Vector3d c = 0.5 * (sphere.mesh.bbox_min() + sphere.mesh.bbox_max());
  MeshSdfOptions o;
  o.spacing_m = 0.003;  // default smoothing: one spacing. Measured: radius 0.19 mm inside, kappa 1.6%, normal 0.03 deg
  // (without smoothing the facets give 40% curvature errors).
  const MeshSdfSurface s(sphere.mesh, o);
  int checked = 0;
  for (const Vector3d& d : directions(30, 3)) {
    for (double off : {-0.004, 0.0, 0.003, 0.02}) {
      const Vector3d x = c + (0.05 + off) * d;
      EXPECT_NEAR(s.value(x), s.exact_signed_distance(x), 3e-4) << off;
      ++checked;
    }
    const SurfacePoint p = s.point(s.project(c + 0.05 * d));
    EXPECT_NEAR(p.curvature.kappa1, 20, 0.6);
    EXPECT_NEAR(p.curvature.kappa2, 20, 0.6);
    EXPECT_LT(std::acos(std::min(1.0, p.normal().dot(d))), 0.1 * M_PI / 180);
  }
  EXPECT_EQ(checked, 120);
  // Far outside the sampled box: finite and growing.
  EXPECT_GT(s.value(c + Vector3d(1, 0, 0)), s.value(c + Vector3d(0.5, 0, 0)));
}

// Outside its sampled box the surface continues as s(p) + |x - p| (p the box's closest point): no
// zero crossing and no stationary point anywhere outside (the spline's own linear continuation
// crossed zero off the box's edges and corners: phantom contacts of the grasp stage), continuous
// across the box, and its gradient and Hessian are its derivatives.
TEST(MeshSdfSurface, OutsideItsGridItIsPositiveAndDistanceLike) {
  datasets::BuiltinOptions bo;
  bo.resolution = 32;
  const datasets::Object box_object = datasets::make_builtin_object("box", bo);
  MeshSdfOptions o;
  o.spacing_m = 0.004;
  const MeshSdfSurface s(box_object.mesh, o);
  const Eigen::AlignedBox3d grid = s.samples().box();
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int outside = 0;
  for (int k = 0; k < 400; ++k) {
    // Points around the edges and corners of the sampled box, up to 1 m out.
    const Vector3d x = grid.center() + Vector3d(u(rng), u(rng), u(rng)).cwiseProduct(grid.sizes() + Vector3d::Constant(2.0));
    if (grid.contains(x)) continue;
    ++outside;
    const double v = s.value(x);
    EXPECT_GT(v, 0.0);
    EXPECT_GE(v, grid.exteriorDistance(x));
    const Vector3d g = s.gradient(x);
    EXPECT_GE(g.norm(), 1 - 1e-9);  // no stationary point for an optimiser to stall on
    const Eigen::Matrix3d H = s.hessian(x);
    const double h = 1e-6;
    for (int a = 0; a < 3; ++a) {
      const Vector3d e = h * Vector3d::Unit(a);
      EXPECT_NEAR(g[a], (s.value(x + e) - s.value(x - e)) / (2 * h), 1e-6);
      const Vector3d dg = (s.gradient(x + e) - s.gradient(x - e)) / (2 * h);
      for (int b = 0; b < 3; ++b) EXPECT_NEAR(H(b, a), dg[b], 1e-4 * (1 + std::abs(dg[b])));
    }
  }
  EXPECT_GT(outside, 300);
  // Continuous across the box: just inside vs just outside a face and a corner.
  const Vector3d face(grid.max().x(), grid.center().y(), grid.center().z());
  EXPECT_NEAR(s.value(face - Vector3d(1e-7, 0, 0)), s.value(face + Vector3d(1e-7, 0, 0)), 1e-6);
  EXPECT_NEAR(s.value(grid.max() - Vector3d::Constant(1e-7)), s.value(grid.max() + Vector3d::Constant(1e-7)), 1e-6);
}

