#include "capture/renderer.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>

#include "capture/plan.h"
#include "datasets/core/error.h"
#include "test_meshes.h"

namespace pong::capture {
namespace {

Intrinsics pinhole(int w, int h, double f) {
  Intrinsics k;
  k.width = w;
  k.height = h;
  k.fx = k.fy = f;
  k.cx = 0.5 * w;
  k.cy = 0.5 * h;
  return k;
}

// Ray through pixel centre (x + 0.5, y + 0.5), world frame (OpenGL camera axes, see camera.h).
Eigen::Vector3d pixel_ray(const Intrinsics& k, const Eigen::Matrix4d& c2w, int x, int y) {
  const Eigen::Vector3d d((x + 0.5 - k.cx) / k.fx, -(y + 0.5 - k.cy) / k.fy, -1.0);
  return (c2w.block<3, 3>(0, 0) * d).normalized();
}

// Analytic ray-sphere hit: distance t, or -1.
double ray_sphere(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& c, double r) {
  const Eigen::Vector3d oc = o - c;
  const double b = d.dot(oc), disc = b * b - (oc.squaredNorm() - r * r);
  if (disc < 0) return -1;
  return -b - std::sqrt(disc);
}

TEST(Renderer, SphereDepthAndNormalsMatchTheAnalyticSphere) {
  const Eigen::Vector3d c(0.0, 0.0, 0.05);
  const double r = 0.05;
  // Level-6 icosphere: vertices on the sphere, chordal error ~2.5 um.
  const TriangleMesh mesh = testing::icosphere(c, r, 6);
  RenderOptions opt;
  opt.table = false;
  opt.samples_per_pixel = 1;
  Renderer renderer(mesh, opt);
  const Intrinsics k = pinhole(160, 120, 150.0);
  const Eigen::Matrix4d c2w = look_at(Eigen::Vector3d(0.2, -0.15, 0.18), c);
  const RenderedView view = renderer.render(k, c2w);
  const Eigen::Vector3d eye = c2w.block<3, 1>(0, 3), forward = -c2w.block<3, 1>(0, 2);
  int checked = 0, inside_hits = 0;
  double max_depth_err = 0, max_normal_err = 0;
  for (int y = 0; y < k.height; ++y) {
    for (int x = 0; x < k.width; ++x) {
      const Eigen::Vector3d d = pixel_ray(k, c2w, x, y);
      const double t = ray_sphere(eye, d, c, r);
      const bool mesh_hit = view.mask.at(x, y) == 255;
      if (t < 0) {
        // The inscribed mesh lies inside the sphere: a miss of the sphere is a miss of the mesh.
        EXPECT_FALSE(mesh_hit) << x << "," << y;
        EXPECT_EQ(view.depth.at(x, y), 0.0f);
        continue;
      }
      const Eigen::Vector3d p = eye + t * d, n = (p - c) / r;
      if (-n.dot(d) < 0.3) continue;  // grazing rays: the mesh's chordal error is magnified
      ASSERT_TRUE(mesh_hit) << x << "," << y;
      ++inside_hits;
      const double depth = t * d.dot(forward);
      max_depth_err = std::max(max_depth_err, std::abs(view.depth.at(x, y) - depth));
      const Eigen::Vector3d nm(view.normal.at(x, y, 0), view.normal.at(x, y, 1), view.normal.at(x, y, 2));
      max_normal_err = std::max(max_normal_err, std::acos(std::clamp(nm.normalized().dot(n), -1.0, 1.0)));
      ++checked;
    }
  }
  EXPECT_GT(checked, 2000);
  EXPECT_GT(inside_hits, 2000);
  EXPECT_LT(max_depth_err, 2e-5) << "metres";   // chordal error x 1/cos(70 deg) plus float rounding
  EXPECT_LT(max_normal_err, 0.01) << "radians";
}

TEST(Renderer, MaskEqualsTheProjectedSilhouetteOfABox) {
  const Eigen::Vector3d lo(-0.03, -0.02, 0.0), hi(0.03, 0.02, 0.08);
  RenderOptions opt;
  opt.samples_per_pixel = 1;
  Renderer renderer(testing::box(lo, hi), opt);
  const Intrinsics k = pinhole(200, 150, 180.0);
  const Eigen::Matrix4d c2w = look_at(Eigen::Vector3d(0.25, 0.12, 0.2), Eigen::Vector3d(0, 0, 0.04));
  const RenderedView view = renderer.render(k, c2w);
  // Project the 8 corners with the OpenCV model (camera.h) and build their convex hull.
  const Eigen::Matrix4d w2c_cv = cv_from_gl(c2w).inverse();
  std::vector<Eigen::Vector2d> pts;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector4d pw((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(), (i & 4) ? hi.z() : lo.z(), 1);
    const Eigen::Vector4d pc = w2c_cv * pw;
    pts.emplace_back(k.fx * pc.x() / pc.z() + k.cx, k.fy * pc.y() / pc.z() + k.cy);
  }
  const auto hull = testing::convex_hull_2d(pts);
  int disagreements = 0, inside = 0;
  for (int y = 0; y < k.height; ++y) {
    for (int x = 0; x < k.width; ++x) {
      const double dist = testing::signed_distance_to_polygon(hull, Eigen::Vector2d(x + 0.5, y + 0.5));
      if (std::abs(dist) < 1e-3) continue;  // pixel centres on the silhouette's edge are ambiguous
      const bool expected = dist < 0;
      inside += expected;
      disagreements += expected != (view.mask.at(x, y) == 255);
    }
  }
  EXPECT_GT(inside, 1000);
  EXPECT_EQ(disagreements, 0);
}

TEST(Renderer, TableDepthIsThePlane) {
  RenderOptions opt;
  opt.samples_per_pixel = 1;
  Renderer renderer(testing::box({-0.01, -0.01, 0}, {0.01, 0.01, 0.02}), opt);
  const Intrinsics k = pinhole(64, 48, 60.0);
  const Eigen::Matrix4d c2w = look_at(Eigen::Vector3d(0.3, 0.0, 0.3), Eigen::Vector3d(0, 0, 0));
  const RenderedView view = renderer.render(k, c2w);
  const Eigen::Vector3d eye = c2w.block<3, 1>(0, 3), forward = -c2w.block<3, 1>(0, 2);
  int table = 0;
  for (int y = 0; y < k.height; ++y)
    for (int x = 0; x < k.width; ++x) {
      if (view.mask.at(x, y)) continue;
      const Eigen::Vector3d d = pixel_ray(k, c2w, x, y);
      if (d.z() >= 0) continue;
      const double t = -eye.z() / d.z();
      const Eigen::Vector3d p = eye + t * d;
      if (std::abs(p.x()) > 0.6 || std::abs(p.y()) > 0.6) continue;
      EXPECT_NEAR(view.depth.at(x, y), t * d.dot(forward), 1e-5);
      EXPECT_NEAR(view.normal.at(x, y, 2), 1.0, 1e-6);
      ++table;
    }
  EXPECT_GT(table, 1000);
}

TEST(Renderer, DeterministicAcrossThreadCountsWithNoise) {
  RenderOptions opt;
  opt.image_noise_sigma = 4.0;
  opt.seed = 7;
  Renderer renderer(testing::icosphere({0, 0, 0.05}, 0.05, 3), opt);
  const Intrinsics k = pinhole(96, 96, 90.0);
  const Eigen::Matrix4d c2w = look_at(Eigen::Vector3d(0.25, 0.1, 0.2), Eigen::Vector3d(0, 0, 0.05));
  RenderedView a, b, c;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    a = renderer.render(k, c2w, 3);
  }
  b = renderer.render(k, c2w, 3);
  c = renderer.render(k, c2w, 4);  // another view index draws other noise
  EXPECT_EQ(a.rgb.data, b.rgb.data);
  EXPECT_EQ(a.depth.data, b.depth.data);
  EXPECT_NE(a.rgb.data, c.rgb.data);
}

// Does the ray p + s dir (s > 0) pass through the box [lo, hi]? (slab test)
bool ray_hits_box(const Eigen::Vector3d& p, const Eigen::Vector3d& dir, const Eigen::Vector3d& lo,
                  const Eigen::Vector3d& hi) {
  double t0 = 1e-9, t1 = 1e300;
  for (int a = 0; a < 3; ++a) {
    double ta = (lo[a] - p[a]) / dir[a], tb = (hi[a] - p[a]) / dir[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 <= t1;
}

TEST(Renderer, ShadowsOnTheTableMatchTheAnalyticShadow) {
  RenderOptions lit, unlit;
  lit.samples_per_pixel = unlit.samples_per_pixel = 1;
  unlit.shadows = false;
  const Eigen::Vector3d lo(-0.02, -0.02, 0), hi(0.02, 0.02, 0.1);
  const TriangleMesh mesh = testing::box(lo, hi);
  const Intrinsics k = pinhole(160, 160, 200.0);
  const Eigen::Matrix4d c2w = look_at(Eigen::Vector3d(0.0, 0.0, 0.6), Eigen::Vector3d(0, 0, 0));
  const auto a = Renderer(mesh, lit).render(k, c2w), b = Renderer(mesh, unlit).render(k, c2w);
  const Eigen::Vector3d eye = c2w.block<3, 1>(0, 3), key = lit.key_light_dir.normalized();
  const Eigen::Vector3d margin(1e-3, 1e-3, 1e-3);
  int shadowed = 0, wrong = 0;
  for (int y = 0; y < k.height; ++y)
    for (int x = 0; x < k.width; ++x) {
      if (a.mask.at(x, y)) continue;
      const Eigen::Vector3d d = pixel_ray(k, c2w, x, y);
      const Eigen::Vector3d p = eye + (-eye.z() / d.z()) * d;  // on the table
      const bool big = ray_hits_box(p, key, lo - margin, hi + margin);
      const bool small = ray_hits_box(p, key, lo + margin, hi - margin);
      if (big != small) continue;  // within 1 mm of the shadow's edge
      const bool darker = a.rgb.at(x, y, 0) < b.rgb.at(x, y, 0);
      shadowed += small;
      wrong += darker != small;
    }
  EXPECT_GT(shadowed, 300);
  EXPECT_EQ(wrong, 0);
}

TEST(Renderer, BadInputIsRefused) {
  RenderOptions opt;
  EXPECT_THROW(Renderer(TriangleMesh{}, opt), InputError);
  Renderer renderer(testing::box({-0.01, -0.01, 0}, {0.01, 0.01, 0.02}), opt);
  Intrinsics k = pinhole(32, 32, 30);
  k.k1 = 0.1;
  EXPECT_THROW(renderer.render(k, Eigen::Matrix4d::Identity()), InputError);
  opt.samples_per_pixel = 3;
  EXPECT_THROW(opt.check(), InputError);
}

}  // namespace
}  // namespace pong::capture
