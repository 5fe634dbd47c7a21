// surface/mesh_compare.h against meshes whose distances are known in closed form; the seen / unseen
// split with surface/view_visibility.h.
#include "surface/mesh_compare.h"

#include <gtest/gtest.h>

#include <cmath>

#include "../capture/test_meshes.h"
#include "datasets/core/error.h"
#include "surface/view_visibility.h"
#include "tests/surface/test_views.h"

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
  MeshCompareOptions seed0;
  seed0.samples = 3000;
  EXPECT_NE(compare_meshes(a, b, o).chamfer_m, compare_meshes(a, b, seed0).chamfer_m);
  EXPECT_THROW(compare_meshes(TriangleMesh{}, b), InputError);
  EXPECT_THROW(compare_meshes(a, TriangleMesh{}), InputError);
  MeshCompareOptions bad;
  bad.samples = 0;
  EXPECT_THROW(compare_meshes(a, b, bad), InputError);
  bad = {};
  bad.f_thresholds_m = {-1.0};
  EXPECT_THROW(compare_meshes(a, b, bad), InputError);
}

using test_views::ring;

// A 10 x 10 x 5 cm box on the table seen by 8 views from 30 deg above: its top is seen by all of them,
// each side by the views on its side only, its bottom and its inside by none; a point in free space in
// front of a face counts as seen when it faces the view (nothing hides it).
TEST(ViewVisibility, ABoxOnTheTableShowsItsTopAndSidesButNotItsBottom) {
  const TriangleMesh b = box(Vector3d(-0.05, -0.05, 0), Vector3d(0.05, 0.05, 0.05));
  const ViewVisibility vis(b, ring(8, 30, Vector3d(0, 0, 0.025)));
  EXPECT_EQ(vis.views(), 8);
  const Vector3d up(0, 0, 1), down(0, 0, -1), px(1, 0, 0);
  EXPECT_EQ(vis.views_seeing(Vector3d(0, 0, 0.05), up), 8);           // top centre
  EXPECT_EQ(vis.views_seeing(Vector3d(0.01, -0.02, 0), down), 0);     // bottom
  EXPECT_EQ(vis.views_seeing(Vector3d(0.049, -0.02, 0), down), 0);    // bottom, 1 mm from a seen side
  EXPECT_EQ(vis.views_seeing(Vector3d(0.035, -0.02, 0), up), 0);      // facing up 15 mm in, but hidden by the box
  const int side = vis.views_seeing(Vector3d(0.05, 0, 0.025), px);
  EXPECT_GE(side, 2);  // the views within 90 deg of azimuth of +x: 4 of 8, two of them at grazing 67.5 deg
  EXPECT_LE(side, 4);
  EXPECT_EQ(side, vis.views_seeing(Vector3d(-0.05, 0, 0.025), -px));  // the ring is symmetric
  EXPECT_EQ(vis.views_seeing(Vector3d(0, 0, 0.045), up), 0);          // 5 mm below the top, inside
  EXPECT_EQ(vis.views_seeing(Vector3d(0.06, 0, 0.025), px), side);    // in free space in front of +x
  EXPECT_TRUE(vis.seen(Vector3d(0.02, 0.02, 0.05), up));
  EXPECT_FALSE(vis.seen(Vector3d(0.02, 0.02, 0), down));
}

// The test mesh is the reference box with its bottom 4 mm lower. The split puts the error where it is:
// the unseen part (the bottom, a quarter of the area) is 4 mm off, the seen part (top and sides) is
// almost exact; the overall figures are those of the comparison without the split.
TEST(MeshCompare, TheSeenSplitPutsAnUnseenBottomsErrorInTheUnseenPart) {
  const TriangleMesh ref = box(Vector3d(-0.05, -0.05, 0), Vector3d(0.05, 0.05, 0.05));
  const TriangleMesh test = box(Vector3d(-0.05, -0.05, -0.004), Vector3d(0.05, 0.05, 0.05));
  const ViewVisibility vis(ref, ring(8, 30, Vector3d(0, 0, 0.025)));
  MeshCompareOptions o;
  o.samples = 20000;
  const MeshComparison plain = compare_meshes(test, ref, o);
  o.seen = [&vis](const Vector3d& p, const Vector3d& n) { return vis.seen(p, n); };
  const MeshComparison c = compare_meshes(test, ref, o);
  EXPECT_FALSE(plain.seen.has_value());
  ASSERT_TRUE(c.seen.has_value() && c.unseen.has_value());
  EXPECT_NEAR(c.seen->reference_area_fraction, 0.75, 0.02);  // top 100 + sides 200 of 400 cm^2
  EXPECT_NEAR(c.unseen->accuracy_m, 0.004, 2e-4);  // the lowered bottom, nearest to the true bottom
  // The true bottom is 4 mm from the test mesh, except within 4 mm of its edge, where the lowered
  // sides are nearer (t at t from the edge, 2 mm on average): 0.846 x 4 + 0.154 x 2 = 3.69 mm.
  EXPECT_NEAR(c.unseen->completeness_m, 0.00369, 8e-5);
  // The sides' 4 mm skirt below the true bottom edge (16 of the test mesh's 416 cm^2, 5% of the seen
  // part's 316) is t from that edge at depth t: 2 mm on average, so the seen accuracy is about
  // 0.05 x 2 mm = 0.1 mm; a bottom sample counted as seen would add 4 mm x its share.
  EXPECT_NEAR(c.seen->accuracy_m, 1.0e-4, 2e-5);
  EXPECT_LT(c.seen->completeness_m, 1e-9);
  EXPECT_LT(c.seen->normal_error_median_deg, 1e-6);
  const Json j = c.to_json();
  EXPECT_TRUE(j.contains("seen") && j.contains("unseen"));
  EXPECT_FALSE(plain.to_json().contains("seen"));
}

// Views from below see the box's bottom through empty space, but not through a table at z = 0 (on
// which it rests), and nothing under the table is seen; a part
// without samples has no figures (NaN, null in JSON), not zeros.
TEST(ViewVisibility, ATableHidesTheBottomFromBelowAndAnEmptyPartHasNoFigures) {
  const TriangleMesh b = box(Vector3d(-0.05, -0.05, 0), Vector3d(0.05, 0.05, 0.05));
  std::vector<ViewCamera> views = ring(8, 30, Vector3d(0, 0, 0.025));
  for (const ViewCamera& v : ring(8, -30, Vector3d(0, 0, 0.025))) views.push_back(v);
  const Vector3d bottom(0.01, -0.02, 0), down(0, 0, -1);
  const ViewVisibility open(b, views);
  EXPECT_EQ(open.views_seeing(bottom, down), 8);
  VisibilityOptions with_table;
  with_table.table_z_m = 0;
  const ViewVisibility table(b, views, with_table);
  EXPECT_EQ(table.views_seeing(bottom, down), 0);
  EXPECT_EQ(table.views_seeing(Vector3d(0, 0, 0.05), Vector3d(0, 0, 1)), 8);  // the top: only the upper ring
  EXPECT_GT(open.views_seeing(Vector3d(0.2, 0, -0.01), Vector3d(0, 0, 1)), 0);  // beside the box, under z = 0, in 2 images
  EXPECT_EQ(table.views_seeing(Vector3d(0.2, 0, -0.01), Vector3d(0, 0, 1)), 0);

  MeshCompareOptions o;
  o.samples = 4000;
  o.seen = open.seen_test();  // every face is seen by some view
  const MeshComparison c = compare_meshes(b, b, o);
  EXPECT_EQ(c.seen->reference_area_fraction, 1.0);
  EXPECT_EQ(c.unseen->test_samples, 0);
  EXPECT_TRUE(std::isnan(c.unseen->accuracy_m));
  EXPECT_TRUE(std::isnan(c.unseen->normal_error_median_deg));
  EXPECT_TRUE(c.to_json()["unseen"]["normal_error_median_deg"].is_null());
  EXPECT_LT(c.seen->chamfer_pct_diagonal, 1e-9);
}

TEST(ViewVisibility, BadInputIsRefused) {
  const TriangleMesh b = box(Vector3d(-0.05, -0.05, 0), Vector3d(0.05, 0.05, 0.05));
  EXPECT_THROW(ViewVisibility(b, {}), InputError);
  std::vector<ViewCamera> bad_view = ring(3, 30, Vector3d::Zero());
  bad_view[1].fx = 0;
  try {
    ViewVisibility(b, bad_view);
    ADD_FAILURE() << "a view with fx = 0 was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("view 1"), std::string::npos) << e.what();
  }
  VisibilityOptions too_many;
  too_many.min_views = 3;
  EXPECT_THROW(ViewVisibility(b, ring(2, 30, Vector3d::Zero()), too_many), InputError);
  EXPECT_THROW(ViewVisibility(TriangleMesh{}, ring(2, 30, Vector3d::Zero())), InputError);
  VisibilityOptions o;
  o.min_views = 0;
  EXPECT_THROW(ViewVisibility(b, ring(2, 30, Vector3d::Zero()), o), InputError);
  o = {};
  o.tolerance_m = -1;
  EXPECT_THROW(ViewVisibility(b, ring(2, 30, Vector3d::Zero()), o), InputError);
  o = {};
  o.slack_pixels = std::nan("");
  EXPECT_THROW(ViewVisibility(b, ring(2, 30, Vector3d::Zero()), o), InputError);
}

}  // namespace
}  // namespace pong::surface
