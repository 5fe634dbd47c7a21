// Ground-truth implicit surface of a closed mesh (a dataset object, or a user's mesh), so grasping
// and evaluation can run on known geometry.
//
// The mesh's exact signed distance (datasets::GroundTruthSurface: AABB tree + angle-weighted
// pseudo-normals; negative inside) is sampled on a regular grid covering the mesh's box plus a
// margin, then interpolated by the C2 tricubic spline of bspline_grid.h. Narrow band: the grid is
// visited in blocks of 4^3 cells; a block whose 8 corner distances all exceed (in absolute value)
// 1.5 block diagonals cannot contain the surface (the distance is 1-Lipschitz), and its interior
// points are filled by trilinear interpolation of the corners (a smooth, sign-correct, slightly
// low estimate of the distance far from the surface); the others are sampled exactly. Outside the
// grid the spline continues linearly (bspline_grid.h).
// Accuracy: the exact SDF of a triangle mesh is only C0 across its edges on the surface; the spline
// smooths it at the scale of `spacing_m`, so curvatures are those of the mesh smoothed over about a
// spacing: choose spacing >= the mesh's edge length for meaningful curvature of a tessellated shape.
#pragma once

#include <memory>

#include "datasets/core/mesh.h"
#include "surface/bspline_grid.h"
#include "surface/implicit_surface.h"

namespace pong::datasets {
class GroundTruthSurface;
}

namespace pong::surface {

struct MeshSdfOptions {
  double spacing_m = 0;      // grid spacing; 0: bbox diagonal / 160
  double margin_m = 0;       // around the mesh box; 0: 10% of the diagonal + 4 spacings
  // Gaussian smoothing of the samples before interpolation (m); < 0: one spacing; 0: none. Removes
  // the facets' kinks from the curvature; moves a convex level set inward by ~ smoothing^2 kappa / 2.
  double smoothing_m = -1;
  int64_t max_points = 64'000'000;  // ResourceError above
};

class MeshSdfSurface : public ImplicitSurface {
 public:
  // Throws InputError for an empty mesh or a bad option, ResourceError when the grid is too large.
  // The mesh must be closed and outward oriented (require_watertight is checked: InputError).
  explicit MeshSdfSurface(const TriangleMesh& mesh, const MeshSdfOptions& options = {});
  ~MeshSdfSurface() override;

  void evaluate(const Eigen::Vector3d& x, double* v, Eigen::Vector3d* g, Eigen::Matrix3d* h) const override;
  Eigen::AlignedBox3d bounds() const override { return bounds_; }
  std::string description() const override;

  // The exact (non-smooth) distance of the mesh, for evaluation.
  double exact_signed_distance(const Eigen::Vector3d& x) const;
  const ScalarGrid& samples() const { return samples_; }
  int64_t exact_evaluations() const { return exact_evaluations_; }
  double smoothing_m() const { return smoothing_m_; }

 private:
  std::unique_ptr<datasets::GroundTruthSurface> exact_;
  ScalarGrid samples_;
  BSplineGrid spline_;
  Eigen::AlignedBox3d bounds_;
  int64_t exact_evaluations_ = 0;
  int64_t faces_ = 0;
  double smoothing_m_ = 0;
};

}  // namespace pong::surface
