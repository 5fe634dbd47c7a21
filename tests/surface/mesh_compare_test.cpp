// surface/mesh_compare.h against meshes whose distances are known in closed form.
#include "surface/mesh_compare.h"

#include <gtest/gtest.h>

#include <cmath>

#include "../capture/test_meshes.h"
#include "datasets/core/error.h"

namespace pong::surface {
namespace {

using capture::testing::box;
using capture::testing::icosphere;
using Eigen::Vector3d;

TEST(MeshCompare, AMeshAgainstItselfIsExact) {
  const TriangleMesh m = icosphere(Vector3d(0, 0, 0.05), 0.05, 3);
  MeshCompareOptions o;
  o.samples = 4000;
  const MeshComparison c = compare_meshes(m, m, o);
  EXPECT_LT(c.chamfer_m, 1e-12);
  EXPECT_LT(c.hausdorff_m, 1e-12);
  EXPECT_LT(c.normal_error_median_deg, 1e-4);
  ASSERT_EQ(c.f_scores.size(), 2u);
  EXPECT_EQ(c.f_scores[0].f, 1.0);
  EXPECT_NEAR(c.reference_diagonal_m, std::sqrt(3.0) * 0.1, 1e-3);
}

// Concentric spheres 2 mm apart: every distance is 2 mm up to the facets' sagitta (~0.03 mm at
// 4 subdivisions of a 5 cm sphere), normals agree, the F-score switches between 1 mm and 3 mm.
TEST(MeshCompare, ConcentricSpheresAreTheirGapApart) {
  const TriangleMesh inner = icosphere(Vector3d::Zero(), 0.05, 4), outer = icosphere(Vector3d::Zero(), 0.052, 4);
  MeshCompareOptions o;
  o.samples = 5000;
  o.f_thresholds_m = {0.001, 0.003};
  const MeshComparison c = compare_meshes(outer, inner, o);
  EXPECT_NEAR(c.accuracy_m, 0.002, 1e-4);
  EXPECT_NEAR(c.completeness_m, 0.002, 1e-4);
  EXPECT_NEAR(c.chamfer_m, 0.002, 1e-4);
  EXPECT_NEAR(c.hausdorff_m, 0.002, 1.5e-4);
  EXPECT_NEAR(c.accuracy_median_m, 0.002, 1e-4);
  EXPECT_NEAR(c.signed_accuracy_median_m, 0.002, 1e-4);  // the outer sphere lies outside the inner one
  EXPECT_NEAR(compare_meshes(inner, outer, o).signed_accuracy_median_m, -0.002, 1e-4);  // and inside the other way
  EXPECT_NEAR(c.completeness_median_m, 0.002, 1e-4);
  EXPECT_NEAR(c.accuracy_p90_m, 0.002, 1e-4);
  EXPECT_NEAR(c.completeness_p90_m, 0.002, 1e-4);
  EXPECT_NEAR(c.chamfer_pct_diagonal, 100 * 0.002 / (std::sqrt(3.0) * 0.1), 0.01);
  EXPECT_LT(c.normal_error_median_deg, 2.0);  // facets of two spheres, not parallel everywhere
  EXPECT_EQ(c.f_scores[0].f, 0.0);
  EXPECT_EQ(c.f_scores[1].f, 1.0);
}

// A box that misses half of the reference: accuracy stays 0 (every test point is on the truth),
// completeness and recall show the missing half.
TEST(MeshCompare, CompletenessSeesWhatIsMissing) {
  const TriangleMesh ref = box(Vector3d(0, 0, 0), Vector3d(0.1, 0.02, 0.02));
  const TriangleMesh half = box(Vector3d(0, 0, 0), Vector3d(0.05, 0.02, 0.02));
  MeshCompareOptions o;
  o.samples = 20000;
  o.f_thresholds_m = {0.001};
  const MeshComparison c = compare_meshes(half, ref, o);
  // The half box's end cap at x = 0.05 lies inside the reference, 1 cm from its nearest faces.
  EXPECT_GT(c.accuracy_m, 0.0);
  EXPECT_GT(c.completeness_m, 0.005);
  EXPECT_GT(c.f_scores[0].precision, 0.85);
  EXPECT_LT(c.f_scores[0].recall, 0.6);
  EXPECT_NEAR(c.hausdorff_m, std::sqrt(0.05 * 0.05 + 0.0), 2e-3);  // the far end cap, 5 cm away
  // The inner end cap is 8% of the half box's area: the median and the 90th percentile of the
  // test -> truth distances are still points on the truth, while the means see the cap.
  EXPECT_LT(c.accuracy_median_m, 1e-9);
  EXPECT_LT(c.accuracy_p90_m, 1e-9);
  // The missing half (50% of the truth's area, 0-5 cm from the half box): its 80th percentile is
  // ~4 cm, the whole set's 90th.
  EXPECT_GT(c.completeness_p90_m, 0.03);
  EXPECT_LT(c.completeness_p90_m, 0.05);
}

TEST(MeshCompare, InsideOutNormalsCountAs180Degrees) {
  const TriangleMesh m = icosphere(Vector3d::Zero(), 0.05, 2);
  TriangleMesh flipped = m;
  flipped.faces.col(1).swap(flipped.faces.col(2));
  MeshCompareOptions o;
  o.samples = 1000;
  const MeshComparison c = compare_meshes(flipped, m, o);
  EXPECT_GT(c.normal_error_median_deg, 179.0);
  EXPECT_LT(c.chamfer_m, 1e-12);
}

TEST(MeshCompare, SameSeedSameFiguresAndBadInputIsRefused) {
  const TriangleMesh a = icosphere(Vector3d::Zero(), 0.05, 3), b = icosphere(Vector3d(0.001, 0, 0), 0.05, 2);
  MeshCompareOptions o;
  o.samples = 3000;
  EXPECT_EQ(compare_meshes(a, b, o).to_json().dump(), compare_meshes(a, b, o).to_json().dump());
  o.seed = 7;
  EXPECT_NE(compare_meshes(a, b, o).chamfer_m, compare_meshes(a, b, MeshCompareOptions{.samples = 3000}).chamfer_m);
  EXPECT_THROW(compare_meshes(TriangleMesh{}, b), InputError);
  EXPECT_THROW(compare_meshes(a, TriangleMesh{}), InputError);
  MeshCompareOptions bad;
  bad.samples = 0;
  EXPECT_THROW(compare_meshes(a, b, bad), InputError);
  bad = {};
  bad.f_thresholds_m = {-1.0};
  EXPECT_THROW(compare_meshes(a, b, bad), InputError);
}

}  // namespace
}  // namespace pong::surface
