// The surface mesh: marching cubes (VTK's vtkFlyingEdges3D, W. Schroeder, R. Maynard, B. Geveci,
// IEEE LDAV 2015) of a level of a sampled field, cleaned for collision and viewing:
//   1. the field is padded with one layer of "outside" values, so the contour is closed by
//      construction (no holes can reach the grid border); values equal to the level are nudged
//      off it (no zero-area triangles at grid points);
//   2. only the largest connected component (by faces) is kept: floaters and internal voids go;
//   3. vertices are optionally moved onto the smooth (B-spline) level set by one Newton step, then
//      optionally denoised (mesh_smoothing.h: vertices move, faces stay);
//   4. faces are oriented outward (signed volume > 0);
//   5. optional quadric decimation to `target_faces` (datasets::decimate_mesh);
//   6. datasets::check_mesh: the result must be closed, manifold, consistently and outwardly
//      oriented, else NumericalError naming the problem (nothing is written by callers then).
// Per-vertex curvature (add_curvature_scalars) is written as named PLY vertex properties:
//   kappa1, kappa2, mean_curvature, gaussian_curvature (1/m, 1/m^2; positive convex), sigma1,
//   sigma2 (eq. 12, curvature_sigma.h), s (the implicit function at the vertex).
#pragma once

#include <cstdint>

#include "datasets/core/mesh.h"
#include "surface/bspline_grid.h"
#include "surface/curvature_sigma.h"
#include "surface/implicit_surface.h"
#include "surface/mesh_smoothing.h"

namespace pong::surface {

struct MeshOptions {
  int64_t target_faces = 0;       // > 0: decimate to about this many triangles
  bool largest_component = true;
  bool check = true;              // run datasets::check_mesh at the end (CGAL; the slowest step)
  MeshSmoothingOptions smoothing; // after the Newton projection (step 3)
};

struct MeshStats {
  int64_t contour_faces = 0;      // flying edges output
  int64_t components = 0;         // before keeping the largest
  int64_t removed_faces = 0;      // in smaller components
  int64_t faces = 0, vertices = 0;
  int64_t flipped = 0;            // 1 when orientation was flipped
  bool watertight = false;        // check_mesh ok (only when options.check)
  double seconds_contour = 0, seconds_clean = 0, seconds_decimate = 0, seconds_check = 0;
  MeshSmoothingStats smoothing;   // seconds_clean includes smoothing.seconds
};

// Meshes {field = level} with the solid on the side `inside_greater` (true: field > level is
// inside, a density; false: field < level, a distance). `project_onto` (may be null): an implicit
// surface whose zero level set is the same surface; each vertex takes one Newton step onto it.
// Throws InputError when the level is outside the field's range ("a level with no surface") or the
// field is bad, NumericalError when the cleaned mesh fails the watertight check.
TriangleMesh extract_mesh(const ScalarGrid& field, double level, bool inside_greater, const MeshOptions& options = {},
                          const ImplicitSurface* project_onto = nullptr, MeshStats* stats = nullptr);

// Samples s of a surface on a regular grid of `spacing_m` covering bounds() + margin (for
// surfaces without their own grid, e.g. analytic ones). Parallel.
ScalarGrid sample_surface(const ImplicitSurface& surface, double spacing_m, double margin_m);

// Adds the per-vertex scalars listed at the top of the file. Vertices where the gradient vanishes
// get NaN curvature (PLY keeps them; viewers show them as missing).
void add_curvature_scalars(TriangleMesh& mesh, const ImplicitSurface& surface, const SigmaOptions& sigma = {});

// Connected components by shared vertices: component id per face; returns the count.
int64_t face_components(const TriangleMesh& mesh, std::vector<int>* component_of_face);

}  // namespace pong::surface
