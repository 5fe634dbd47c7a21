#include "datasets/sdf.h"

#include <gtest/gtest.h>

#include "datasets/core/error.h"
#include "datasets/mesher.h"
#include "datasets/texture.h"

namespace pong::datasets {
namespace {

using Eigen::Vector3d;
using namespace sdf;

TEST(Sdf, PrimitivesAreExactDistances) {
  EXPECT_NEAR(sphere(0.05).distance({0.1, 0, 0}), 0.05, 1e-12);
  EXPECT_NEAR(sphere(0.05).distance({0, 0, 0}), -0.05, 1e-12);
  const Sdf b = box({0.03, 0.02, 0.04});
  EXPECT_NEAR(b.distance({0.05, 0, 0}), 0.02, 1e-12);          // face region
  EXPECT_NEAR(b.distance({0.06, 0.06, 0}), std::hypot(0.03, 0.04), 1e-12);  // edge region
  EXPECT_NEAR(b.distance({0, 0, 0}), -0.02, 1e-12);             // inside: nearest face
  EXPECT_NEAR(rounded_box({0.03, 0.02, 0.04}, 0.008).distance({0.05, 0, 0}), 0.02, 1e-12);
  EXPECT_NEAR(cylinder(0.03, 0.04).distance({0.05, 0, 0}), 0.02, 1e-12);
  EXPECT_NEAR(cylinder(0.03, 0.04).distance({0, 0, 0.05}), 0.01, 1e-12);
  EXPECT_NEAR(torus(0.04, 0.01).distance({0.04, 0, 0}), -0.01, 1e-12);
  EXPECT_NEAR(torus(0.04, 0.01).distance({0, 0, 0}), 0.03, 1e-12);
  EXPECT_NEAR(capsule({0, 0, 0}, {0, 0, 0.1}, 0.01).distance({0.03, 0, 0.05}), 0.02, 1e-12);
  EXPECT_NEAR(capped_cone(0.05, 0.02, 0.04).distance({0, 0, 0.07}), 0.02, 1e-12);
  EXPECT_NEAR(ellipsoid({0.03, 0.02, 0.01}).distance({0.05, 0, 0}), 0.02, 1e-12);  // exact on the axes
  EXPECT_NEAR(halfspace({0, 0, 2}, 0.01).distance({5, 5, 0.03}), 0.02, 1e-12);
}

TEST(Sdf, BooleansTransformsAndParts) {
  const Sdf a = sphere(0.05, 1), b = sphere(0.05, 2).translated({0.06, 0, 0});
  const SdfSample u = unite(a, b)({-0.06, 0, 0});
  EXPECT_NEAR(u.distance, 0.01, 1e-12);
  EXPECT_EQ(u.part, 1);
  EXPECT_EQ(unite(a, b)({0.12, 0, 0}).part, 2);
  EXPECT_NEAR(intersect(a, b).distance({0.03, 0, 0}), -0.02, 1e-12);
  const SdfSample d = subtract(a, b)({0.0, 0, 0});  // inside a, 0.01 from b's surface
  EXPECT_NEAR(d.distance, -0.01, 1e-12);
  EXPECT_EQ(d.part, 2);  // the cut face belongs to the cutter
  EXPECT_LT(smooth_unite(a, b, 0.02).distance({0.03, 0.04, 0}), unite(a, b).distance({0.03, 0.04, 0}));
  EXPECT_NEAR(smooth_min(0.0, 1.0, 0.1), 0.0, 1e-15);     // far apart: exact min
  EXPECT_NEAR(smooth_min(0.0, 0.0, 0.1), -0.025, 1e-15);  // equal: k/4 below
  const Sdf r = box({0.01, 0.02, 0.03}).rotated(M_PI / 2, Vector3d::UnitZ()).translated({1, 0, 0});
  EXPECT_NEAR(r.distance({1.05, 0, 0}), 0.03, 1e-12);  // the 0.02 half extent now lies along x
  EXPECT_NEAR(sphere(0.05).scaled(2).distance({0.2, 0, 0}), 0.1, 1e-12);
  EXPECT_NEAR(sphere(0.05).shell(0.01).distance({0.05, 0, 0}), -0.005, 1e-12);
  EXPECT_NEAR(sphere(0.05).inflated(0.01).distance({0.1, 0, 0}), 0.04, 1e-12);
  const Sdf painted = sphere(0.05).painted([](const Vector3d& p, int) { return p.z() > 0 ? 7 : 3; });
  EXPECT_EQ(painted({0, 0, 0.05}).part, 7);
  EXPECT_EQ(painted({0, 0, -0.05}).part, 3);
  const Eigen::AlignedBox3d bb = r.bounds();
  EXPECT_NEAR(bb.min().x(), 0.98, 1e-12);
  EXPECT_NEAR(bb.max().y(), 0.01, 1e-12);
}

TEST(Mesher, TightBoundsAndClosedOutwardMesh) {
  // A smooth union's conservative bounds are loose; tight_bounds finds the solid.
  const Sdf s = smooth_unite(sphere(0.02), sphere(0.02).translated({0.03, 0, 0}), 0.05);
  const Eigen::AlignedBox3d b = tight_bounds(s);
  EXPECT_LT(b.max().x(), 0.06);
  EXPECT_GT(b.max().x(), 0.05);
  MeshingStats st;
  const TriangleMesh m = mesh_sdf(sphere(0.05), 0.004, &st);
  EXPECT_GT(m.num_faces(), 1000);
  EXPECT_GT(st.evaluations, 0);
  // Outward: the signed volume is close to the sphere's.
  double v = 0;
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    const Vector3d a = m.vertices.row(m.faces(f, 0)), bb = m.vertices.row(m.faces(f, 1)), c = m.vertices.row(m.faces(f, 2));
    v += a.dot(bb.cross(c)) / 6;
  }
  EXPECT_NEAR(v, 4.0 / 3.0 * M_PI * 1.25e-4, 0.02 * 5.2e-4);
  EXPECT_THROW(mesh_sdf(halfspace({0, 0, 1}, 0), 0.01), NumericalError);
}

TEST(Texture, NoiseIsDeterministicAndVaried) {
  TextureParams p;
  const Vector3d x(0.01, 0.02, 0.03);
  EXPECT_EQ(solid_noise(x, p), solid_noise(x, p));
  double lo = 1, hi = 0;
  for (int i = 0; i < 200; ++i) {
    const double n = solid_noise(Vector3d(0.0007 * i, 0.0003 * i, 0.0), p);
    lo = std::min(lo, n), hi = std::max(hi, n);
    EXPECT_GE(n, 0.0);
    EXPECT_LE(n, 1.0);
  }
  EXPECT_GT(hi - lo, 0.3);  // varies over ~14 cm at 3 mm features
  TextureParams q = p;
  q.seed = 2;
  EXPECT_NE(solid_noise(x, p), solid_noise(x, q));
}

}  // namespace
}  // namespace pong::datasets
