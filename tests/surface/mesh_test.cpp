// Marching-cubes mesh (watertight, close to the truth, curvature scalars), convex decomposition
// metrics on a U-shaped solid with known answers, the HACD baseline, bad inputs.
#include <gtest/gtest.h>

#include <cmath>

#include "datasets/core/error.h"
#include "datasets/mesh_check.h"
#include "datasets/mesher.h"
#include "datasets/object.h"
#include "datasets/sdf.h"
#include "surface/convex_decomposition.h"
#include "surface/density_surface.h"
#include "surface/marching_cubes.h"
#include "surface_fixtures.h"

using namespace pong;
using namespace pong::surface;
using namespace pong::surface::testing;
using Eigen::Vector3d;

TEST(MarchingCubes, DensitySphereMeshIsWatertightAndWithinTolerance) {
  const double r = 0.05;
  // A floater (small separate blob) that cleaning must remove.
  auto sdf = [&](const Vector3d& x) { return std::min(sphere_sdf(x, r), (x - Vector3d(0.06, 0.06, 0.06)).norm() - 0.008); };
  const reconstruct::Grid grid = density_grid(sdf, 0.08, 64);
  const DensitySurface s(grid, 1.0, 50.0);
  MeshStats st;
  const TriangleMesh m = extract_mesh(s.smoothed_density(), 50.0, true, {}, &s, &st);
  EXPECT_TRUE(st.watertight);
  EXPECT_TRUE(datasets::check_mesh(m).ok()) << datasets::check_mesh(m).problem();
  EXPECT_EQ(st.components, 2);
  EXPECT_GT(st.removed_faces, 0);
  double worst = 0;
  for (Eigen::Index i = 0; i < m.num_vertices(); ++i) worst = std::max(worst, std::abs(Vector3d(m.vertices.row(i)).norm() - r));
  // Vertices projected onto the smooth level set, which is within 0.4 mm of r (density_surface_test);
  // the volume accordingly within 3 x 0.4 / 50 = 2.4%.
  EXPECT_LT(worst, 4e-4);
  EXPECT_NEAR(datasets::mesh_volume(m), 4.0 / 3 * M_PI * r * r * r, 0.024 * 4.0 / 3 * M_PI * r * r * r);
  // Simplified to a size, still watertight.
  MeshOptions o;
  o.target_faces = 2000;
  const TriangleMesh small = extract_mesh(s.smoothed_density(), 50.0, true, o, &s, &st);
  EXPECT_LE(small.num_faces(), 2200);
  EXPECT_GE(small.num_faces(), 1800);
  EXPECT_TRUE(st.watertight);
  // Curvature scalars: ~1/r everywhere.
  TriangleMesh c = small;
  add_curvature_scalars(c, s);
  ASSERT_EQ(c.vertex_scalars.count("kappa1"), 1u);
  ASSERT_EQ(c.vertex_scalars.count("sigma2"), 1u);
  EXPECT_NEAR(c.vertex_scalars["mean_curvature"].mean(), 1 / r, 0.02 / r);
}

TEST(MarchingCubes, LevelOutsideTheFieldIsAClearError) {
  const reconstruct::Grid grid = density_grid([](const Vector3d& x) { return sphere_sdf(x); }, 0.08, 16);
  const ScalarGrid d = density_samples(grid, 1.0);
  try {
    extract_mesh(d, 1e5, true);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no surface at level"), std::string::npos);
  }
}

namespace {
// U-shaped solid: a 60 x 40 x 40 mm block with a 20 mm wide, 25 mm deep slot from the top (along y).
datasets::Sdf u_shape() {
  using namespace datasets::sdf;
  return subtract(box(Vector3d(0.03, 0.02, 0.02)), box(Vector3d(0.01, 0.05, 0.02)).translated(Vector3d(0, 0, 0.015)));
}
TriangleMesh box_mesh(const Vector3d& lo, const Vector3d& hi) {
  std::vector<Vector3d> pts;
  for (int i = 0; i < 8; ++i) pts.push_back(Vector3d(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z()));
  return convex_hull(pts).mesh;
}
TriangleMesh u_mesh() {
  TriangleMesh m = datasets::mesh_sdf(u_shape(), 0.001);
  m = datasets::decimate_mesh(m, 500);  // HACD is slow: ~28 s at 1500 triangles here
  return m;
}
}  // namespace

TEST(ConvexDecomposition, MetricsOfExactAndOverlyConvexPieces) {
  const TriangleMesh u = datasets::mesh_sdf(u_shape(), 0.001);
  ASSERT_TRUE(datasets::check_mesh(u).ok());
  const double D = std::sqrt(0.06 * 0.06 + 0.04 * 0.04 + 0.04 * 0.04);
  // The exact pieces: the base and the two uprights.
  std::vector<ConvexPiece> exact = {{box_mesh({-0.03, -0.02, -0.02}, {0.03, 0.02, -0.005})},
                                    {box_mesh({-0.03, -0.02, -0.005}, {-0.01, 0.02, 0.02})},
                                    {box_mesh({0.01, -0.02, -0.005}, {0.03, 0.02, 0.02})}};
  const DecompositionMetrics e = decomposition_metrics(u, exact);
  EXPECT_EQ(e.pieces, 3);
  EXPECT_NEAR(e.diagonal_m, D, 1e-3);
  EXPECT_LT(e.excess_volume, 0.02);
  EXPECT_LT(e.missing_volume, 0.02);
  // The 1 mm marching-cubes mesh chamfers the edges: convex corners of the exact boxes stick out of
  // it (by up to sqrt(3) voxels), concave corners of the mesh bulge out of the boxes (< 0.5 voxel).
  EXPECT_LT(e.uncovered_pct, 100 * 0.0005 / D);
  EXPECT_LT(e.outside_pct, 100 * 0.0018 / D);
  EXPECT_GT(e.outside_pct, 0);
  // One hull of everything: fills the slot (20 x 40 x 25 mm = 25% of the 48 cm^3... of the solid).
  std::vector<Vector3d> all;
  for (Eigen::Index i = 0; i < u.num_vertices(); ++i) all.push_back(u.vertices.row(i));
  const DecompositionMetrics h = decomposition_metrics(u, {convex_hull(all)});
  const double solid = 0.06 * 0.04 * 0.04 - 0.02 * 0.04 * 0.025;
  EXPECT_NEAR(h.excess_volume, 0.02 * 0.04 * 0.025 / solid, 0.02);
  EXPECT_LT(h.uncovered_pct, 0.01);
  // The hull's top over the slot lies 10 mm (half the slot width) from the slot walls.
  EXPECT_NEAR(h.outside_pct, 100 * 0.01 / D, 0.1);
}

TEST(ConvexDecomposition, HacdBaselineOnAUShape) {
  const TriangleMesh u = u_mesh();
  ASSERT_TRUE(datasets::check_mesh(u).ok()) << datasets::check_mesh(u).problem();
  DecompositionOptions o;
  o.max_pieces = 4;
  double secs = 0;
  const auto pieces = decompose_hacd(u, o, &secs);
  EXPECT_GE(pieces.size(), 2u);
  EXPECT_LE(pieces.size(), 4u);
  for (const auto& p : pieces) EXPECT_TRUE(datasets::check_mesh(p.mesh).ok());
  const DecompositionMetrics m = decomposition_metrics(u, pieces);
  // Better than one hull (which adds 26%): the slot is not filled.
  EXPECT_LT(m.excess_volume, 0.10);
  EXPECT_LT(m.missing_volume, 0.05);
  std::printf("HACD U-shape: %d pieces, %.2f s, excess %.2f%%, missing %.2f%%, uncovered %.3f%%, outside %.3f%%\n",
              m.pieces, secs, 100 * m.excess_volume, 100 * m.missing_volume, m.uncovered_pct, m.outside_pct);
}

TEST(ConvexDecomposition, BadInputsAreClearErrors) {
  const TriangleMesh u = u_mesh();
  DecompositionOptions o;
  o.max_pieces = 0;
  try {
    decompose_hacd(u, o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("at least 1"), std::string::npos);
  }
  // Non-manifold: two tetrahedra... here, one face duplicated (an edge used by 3+ faces).
  TriangleMesh bad = u;
  bad.faces.conservativeResize(bad.faces.rows() + 1, 3);
  bad.faces.row(bad.faces.rows() - 1) = bad.faces.row(0).reverse();
  o.max_pieces = 4;
  try {
    decompose_hacd(bad, o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("input mesh"), std::string::npos) << e.what();
  }
}
