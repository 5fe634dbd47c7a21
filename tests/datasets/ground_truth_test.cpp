// GroundTruthSurface: exact distances on a cube, analytic comparison on the sphere mesh, sign against
// CGAL's Side_of_triangle_mesh on a non-convex object (the teacup), outward normals.
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Surface_mesh.h>
#include <gtest/gtest.h>

#include <random>

#include "datasets/core/error.h"
#include "datasets/object.h"
#include "test_util.h"

namespace pong::datasets {
namespace {

using Eigen::Vector3d;

Object coarse(const std::string& name, int resolution) {
  BuiltinOptions bo;
  bo.resolution = resolution;
  return make_builtin_object(name, bo);
}

TEST(GroundTruth, CubeFacesEdgesVertices) {
  GroundTruthSurface gt(test::cube_mesh(1.0));
  EXPECT_NEAR(gt.signed_distance({0.5, 0.5, 0.5}), -0.5, 1e-12);
  EXPECT_NEAR(gt.signed_distance({0.3, 0.5, 0.5}), -0.3, 1e-12);
  EXPECT_NEAR(gt.signed_distance({2, 0.5, 0.5}), 1.0, 1e-12);
  EXPECT_NEAR(gt.signed_distance({2, 2, 0.5}), std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(gt.signed_distance({-1, -1, -1}), std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(gt.signed_distance({0.01, 0.01, 0.01}), -0.01, 1e-12);
  Vector3d n;
  EXPECT_TRUE(gt.closest_point({2, 0.5, 0.5}, &n).isApprox(Vector3d(1, 0.5, 0.5)));
  EXPECT_TRUE(n.isApprox(Vector3d(1, 0, 0)));
  EXPECT_TRUE(gt.closest_point({2, 2, 0.5}, &n).isApprox(Vector3d(1, 1, 0.5)));
  EXPECT_TRUE(n.isApprox(Vector3d(1, 1, 0).normalized())) << n.transpose();  // edge pseudo-normal
  EXPECT_TRUE(gt.closest_point({2, 2, 2}, &n).isApprox(Vector3d(1, 1, 1)));
  EXPECT_TRUE(n.isApprox(Vector3d(1, 1, 1).normalized(), 1e-9));  // angle-weighted vertex normal
  // Moved-from and moved-to objects behave.
  GroundTruthSurface moved = std::move(gt);
  EXPECT_NEAR(moved.signed_distance({2, 0.5, 0.5}), 1.0, 1e-12);
  EXPECT_THROW(GroundTruthSurface(TriangleMesh{}), InputError);
}

TEST(GroundTruth, SphereMatchesTheAnalyticDistance) {
  const int resolution = 96;
  const Object sphere = coarse("sphere", resolution);
  const GroundTruthSurface gt(sphere.mesh);
  const double r = 0.05, h = 2 * r / resolution;
  const Vector3d c(0, 0, r);  // object frame: resting on z = 0
  // Marching-cubes vertices lie on the sphere up to O(h^2 / r) (linear interpolation of an exact
  // distance), and chords fall inside by at most h^2 / (8 r) per triangle edge of length ~h.
  const double tol = 0.5 * h * h / r + 1e-6;
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-0.09, 0.09);
  double worst = 0, worst_angle = 0;
  for (int i = 0; i < 3000; ++i) {
    const Vector3d p = c + Vector3d(u(rng), u(rng), u(rng));
    const GroundTruthSurface::Query q = gt.query(p);
    const double exact = (p - c).norm() - r;
    worst = std::max(worst, std::abs(q.signed_distance - exact));
    EXPECT_NEAR((q.closest_point - c).norm(), r, tol);
    if ((p - c).norm() > 0.2 * r)
      worst_angle = std::max(worst_angle, std::acos(std::clamp(q.normal.dot((q.closest_point - c).normalized()), -1.0, 1.0)));
  }
  EXPECT_LT(worst, tol) << "h = " << h;
  EXPECT_LT(worst_angle * 180 / M_PI, 5.0);
  RecordProperty("max_abs_error_m", std::to_string(worst));
}

TEST(GroundTruth, SignAgreesWithSideOfTriangleMeshOnTeacup) {
  using K = CGAL::Simple_cartesian<double>;
  using Mesh = CGAL::Surface_mesh<K::Point_3>;
  const Object cup = coarse("teacup", 80);
  Mesh sm;
  std::vector<Mesh::Vertex_index> vi;
  for (Eigen::Index i = 0; i < cup.mesh.num_vertices(); ++i)
    vi.push_back(sm.add_vertex(K::Point_3(cup.mesh.vertices(i, 0), cup.mesh.vertices(i, 1), cup.mesh.vertices(i, 2))));
  for (Eigen::Index f = 0; f < cup.mesh.num_faces(); ++f)
    ASSERT_NE(sm.add_face(vi[cup.mesh.faces(f, 0)], vi[cup.mesh.faces(f, 1)], vi[cup.mesh.faces(f, 2)]), Mesh::null_face());
  const CGAL::Side_of_triangle_mesh<Mesh, K> side(sm);
  const GroundTruthSurface gt(cup.mesh);
  const Vector3d lo = cup.mesh.bbox_min().array() - 0.005, hi = cup.mesh.bbox_max().array() + 0.005;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  int inside = 0, disagree = 0, n = 0;
  for (int i = 0; i < 4000; ++i) {
    Vector3d p = lo + (hi - lo).cwiseProduct(Vector3d(u(rng), u(rng), u(rng)));
    // Half the points near the surface (in the 3 mm walls, the rim, the handle), where signs are hard.
    if (i % 2) {
      const int v = static_cast<int>(u(rng) * cup.mesh.num_vertices()) % cup.mesh.num_vertices();
      p = cup.mesh.vertices.row(v).transpose() + 0.002 * Vector3d(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
    }
    const double sd = gt.signed_distance(p);
    if (std::abs(sd) < 1e-9) continue;
    const auto s = side(K::Point_3(p.x(), p.y(), p.z()));
    if (s == CGAL::ON_BOUNDARY) continue;
    ++n;
    const bool in = s == CGAL::ON_BOUNDED_SIDE;
    inside += in;
    disagree += in != (sd < 0);
  }
  EXPECT_EQ(disagree, 0) << "of " << n;
  EXPECT_GT(inside, 300);  // the test does probe the thin walls
}

TEST(GroundTruth, NormalsPointOutward) {
  const Object cup = coarse("teacup", 80);
  const GroundTruthSurface gt(cup.mesh);
  std::mt19937 rng(3);
  int checked = 0;
  for (int i = 0; i < 500; ++i) {
    const int f = static_cast<int>(rng() % cup.mesh.num_faces());
    const Vector3d a = cup.mesh.vertices.row(cup.mesh.faces(f, 0)), b = cup.mesh.vertices.row(cup.mesh.faces(f, 1)),
                   c = cup.mesh.vertices.row(cup.mesh.faces(f, 2));
    const Vector3d centroid = (a + b + c) / 3;
    Vector3d n;
    const Vector3d cp = gt.closest_point(centroid, &n);
    EXPECT_LT((cp - centroid).norm(), 1e-9);
    const double eps = 1e-4;  // far below the 3 mm wall
    // Stepping along the normal leaves the solid; against it enters. (The distance is eps unless a
    // neighbouring face is closer, as in the fillets' creases.)
    const double out = gt.signed_distance(centroid + eps * n), in = gt.signed_distance(centroid - eps * n);
    EXPECT_GT(out, 0.0);
    EXPECT_LT(in, 0.0);
    EXPECT_LE(std::abs(out), eps * (1 + 1e-9));
    EXPECT_LE(std::abs(in), eps * (1 + 1e-9));
    EXPECT_NEAR(n.norm(), 1.0, 1e-9);
    ++checked;
  }
  EXPECT_EQ(checked, 500);
}

}  // namespace
}  // namespace pong::datasets
