// Geometric accuracy of a surface mesh against a reference (ground truth): the quality
// figures for reconstructed objects. Both meshes in the same frame and units (metres): a synthetic
// capture's world frame is the object frame (capture/renderer.h), so a reconstructed mesh compares
// directly with the dataset object's mesh.
//
// Definitions (n points sampled uniformly by area on each mesh, deterministic from `seed`):
//   d(a, B)          distance from a sample a of one mesh to the other mesh B (exact point-to-triangle,
//                    CGAL AABB tree through datasets::GroundTruthSurface)
//   accuracy         mean d(test samples, reference)        (how far the reconstruction is from truth)
//   completeness     mean d(reference samples, test)        (how much of the truth is missed)
//   chamfer          (accuracy + completeness) / 2, the symmetric L1 Chamfer distance; also as a % of
//                    the reference's bounding-box diagonal (the issue's <= 0.5% target)
//   hausdorff        max over both directions (of the samples)
//   median / p90     the median and 90th percentile of d in each direction: accuracy_median_m is
//                    "the level set lies within X (median) of the true surface" (the reconstruct
//                    issue's 1 mm geometry target), robust to the few far-off patches that dominate
//                    the means
//   signed accuracy  the median of the signed distance (> 0 outside the reference) of the test samples:
//                    the level set's bias, e.g. a reconstruction that sits outside the truth
//   normal error     at each test sample, the angle between the test face's outward normal and the
//                    reference's outward (pseudo-)normal at the closest point; median and mean, degrees
//                    (an inside-out patch counts as up to 180 degrees)
//   F-score at tau   precision P = fraction of test samples with d <= tau, recall R = fraction of
//                    reference samples with d <= tau, F = 2PR / (P + R) (Knapitsch et al., Tanks and
//                    Temples, 2017); tau = 1 mm and 2 mm by default
//   seen / unseen    with a visibility test (options.seen, e.g. view_visibility.h: which reference
//                    points a capture's views see), the same figures on the two parts of the truth: a
//                    test sample belongs to the part its closest reference point is in, a reference
//                    sample to its own. What no view saw is the fit's guess (the underside between a
//                    camera's feet); what the views saw is what the images constrain.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "datasets/core/json_io.h"
#include "datasets/core/mesh.h"

namespace pong::surface {

struct MeshCompareOptions {
  int samples = 100000;                     // per mesh
  std::vector<double> f_thresholds_m = {0.001, 0.002};
  uint64_t seed = 0;
  // When set: true for the reference points (position, outward normal) the capture saw; called from
  // several threads.
  std::function<bool(const Eigen::Vector3d&, const Eigen::Vector3d&)> seen;
  void validate() const;                    // throws InputError naming the field
};

struct FScore {
  double threshold_m = 0, precision = 0, recall = 0, f = 0;
};

// The figures on one part (seen or unseen) of the reference; NaN (null in JSON) where the part has no
// samples on the side a figure needs (e.g. everything is seen: the unseen part has none).
struct PartComparison {
  double reference_area_fraction = 0;  // of the reference's samples (so of its area)
  int test_samples = 0, reference_samples = 0;
  double accuracy_m = 0, completeness_m = 0, chamfer_pct_diagonal = 0;  // means over the part's samples
  double normal_error_median_deg = 0, normal_error_mean_deg = 0;
  Json to_json() const;
};

struct MeshComparison {
  double accuracy_m = 0, completeness_m = 0, chamfer_m = 0, hausdorff_m = 0;
  double accuracy_median_m = 0, accuracy_p90_m = 0, completeness_median_m = 0, completeness_p90_m = 0;
  double signed_accuracy_median_m = 0;  // > 0: the test mesh lies outside the reference (median)
  double reference_diagonal_m = 0, chamfer_pct_diagonal = 0;
  double normal_error_median_deg = 0, normal_error_mean_deg = 0;
  std::vector<FScore> f_scores;
  int samples = 0;
  std::optional<PartComparison> seen, unseen;  // with options.seen
  Json to_json() const;
};

// Points sampled uniformly by area on a mesh (with each point's face index), deterministic from seed.
// Throws InputError for a mesh without area.
std::vector<Eigen::Vector3d> sample_mesh_surface(const TriangleMesh& mesh, int count, uint64_t seed,
                                                 std::vector<int>* faces = nullptr);

// Throws InputError for an empty mesh (naming which) or bad options.
MeshComparison compare_meshes(const TriangleMesh& test, const TriangleMesh& reference,
                              const MeshCompareOptions& options = {});

}  // namespace pong::surface
