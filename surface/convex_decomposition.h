// Approximate convex decomposition of a closed mesh into at most N convex pieces (collision
// geometry for grasp synthesis), and the metrics that say how good a decomposition is.
//
// Method (the packaged baseline): K. Mamou and F. Ghorbel, "A simple and efficient approach for 3D
// mesh approximate convex decomposition", ICIP 2009 (HACD), as shipped by Debian's
// libbullet-extras-dev. Each piece is the convex hull HACD returns for one cluster of faces.
// Our own concavity-driven decomposition (V-HACD / CoACD style): concavity_decomposition.h.
//
// Metrics (all against the input mesh; D = the mesh's bounding-box diagonal):
//  - excess_volume: vol(union of pieces minus mesh) / vol(mesh), and missing_volume: vol(mesh minus
//    union) / vol(mesh); by point sampling on a regular grid of `volume_samples` points along the
//    longest side (inside the mesh: the winding number along one vertical ray per grid column,
//    column_winding.h; inside a piece: all its planes);
//  - uncovered_pct: the largest distance from a mesh surface sample (vertices + face centroids) to
//    the union of pieces, in % of D (0 when every sample lies in some piece);
//  - outside_pct: the largest exact signed distance to the mesh of a piece surface sample (hull
//    vertices, face centroids and edge midpoints), in % of D (how far collision geometry bulges out).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "datasets/core/json_io.h"
#include "datasets/core/mesh.h"

namespace pong::datasets {
class GroundTruthSurface;
}

namespace pong::surface {

struct ConvexPiece {
  TriangleMesh mesh;  // closed convex triangle mesh, outward faces
  double volume_m3 = 0;
};

struct DecompositionOptions {
  int max_pieces = 16;            // N (FRoGGeR uses 16); >= 1
  int max_hull_vertices = 64;     // per piece (HACD's nVerticesPerCH)
  double hacd_concavity = 0.2;    // HACD's concavity threshold as a fraction of D (clustering stops
                                  // at N pieces or when merging would exceed it; large = reach N)
  double hacd_compacity_weight = 1e-4;
  double hacd_volume_weight = 0.0;
  bool hacd_extra_points = true;  // HACD's AddExtraDistPoints / AddFacesPoints (better concavity)
};

struct DecompositionMetrics {
  int pieces = 0;
  double mesh_volume_m3 = 0, union_volume_m3 = 0;
  double excess_volume = 0;    // fraction of the mesh volume
  double missing_volume = 0;   // fraction of the mesh volume
  double uncovered_pct = 0;    // % of D
  double outside_pct = 0;      // % of D
  double diagonal_m = 0;
  double seconds = 0;          // decomposition time (not metrics)
  Json to_json() const;
};

struct MetricsOptions {
  int volume_samples = 96;       // grid points along the longest side of the union's box
  int64_t max_surface_samples = 20000;
};

// Throws InputError for N < 1 or a mesh that is not closed/manifold/outward (check_mesh's problem is
// named), NumericalError when HACD fails or returns no pieces.
std::vector<ConvexPiece> decompose_hacd(const TriangleMesh& mesh, const DecompositionOptions& options = {},
                                        double* seconds = nullptr);

// The convex hull (CGAL convex_hull_3) of points as a closed outward triangle mesh.
// Throws NumericalError for fewer than 4 non-coplanar points.
ConvexPiece convex_hull(const std::vector<Eigen::Vector3d>& points);

// The largest distance from a mesh surface sample (vertices + face centroids, thinned to at most
// max_surface_samples) to the union of the pieces, in % of the mesh's diagonal (decomposition_metrics'
// uncovered_pct; also for a mesh other than the one decomposed, e.g. the full-resolution original of a
// decimated copy).
double uncovered_pct(const TriangleMesh& mesh, const std::vector<ConvexPiece>& pieces, int64_t max_surface_samples = 20000);

// The largest exact signed distance to the mesh of a piece surface sample (hull vertices, face
// centroids and edge midpoints), in % of the mesh's diagonal (decomposition_metrics' outside_pct).
double outside_pct(const TriangleMesh& mesh, const std::vector<ConvexPiece>& pieces);
// The same against the mesh behind `gt` (its AABB tree, built once), in % of `diagonal`.
double outside_pct(const datasets::GroundTruthSurface& gt, double diagonal, const std::vector<ConvexPiece>& pieces);

DecompositionMetrics decomposition_metrics(const TriangleMesh& mesh, const std::vector<ConvexPiece>& pieces,
                                           const MetricsOptions& options = {});

}  // namespace pong::surface
