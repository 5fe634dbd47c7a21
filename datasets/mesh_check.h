// Watertightness checks for triangle meshes: what every object mesh must pass before it is accepted.
//
//   MeshReport r = check_mesh(mesh);
//   if (!r.ok()) throw InputError(file + ": " + r.problem());   // e.g. "not watertight: 12 open boundary edges"
//
// The combinatorial counts (boundary edges, non-manifold edges, inconsistently oriented edges,
// non-manifold vertices) are computed directly from the face list; closedness, outward orientation
// and the enclosed volume come from CGAL's Polygon_mesh_processing on a Surface_mesh
// (CGAL::is_closed, PMP::is_outward_oriented, PMP::volume).
#pragma once

#include <cstdint>
#include <string>

#include "datasets/core/mesh.h"

namespace pong::datasets {

struct MeshReport {
  int64_t vertices = 0;
  int64_t faces = 0;
  int64_t bad_indices = 0;              // faces referring to a vertex index outside [0, V)
  int64_t degenerate_faces = 0;         // faces repeating a vertex index (combinatorially degenerate)
  int64_t boundary_edges = 0;           // edges used by exactly one face (holes: not closed)
  int64_t non_manifold_edges = 0;       // edges used by three or more faces
  int64_t inconsistent_edges = 0;       // edges whose two faces traverse them in the same direction
  int64_t non_manifold_vertices = 0;    // vertices whose faces form more than one fan
  int64_t components = 0;               // connected components (by shared edges)
  bool closed = false;                  // CGAL::is_closed on the Surface_mesh
  bool outward = false;                 // PMP::is_outward_oriented (only meaningful when closed)
  double volume_m3 = 0.0;               // PMP::volume (signed: negative for an inward mesh)
  double area_m2 = 0.0;

  // Closed 2-manifold, consistently oriented, outward, volume > 0.
  bool ok() const;
  // Closed, manifold and consistently oriented, but every face points inward (fixable by flipping).
  bool inward_only() const;
  // Empty when ok(); else what is wrong, e.g. "not watertight: 12 open boundary edges, 2 non-manifold
  // edges" or "inward-oriented faces (volume -1.2e-04 m^3); use --orient to flip them".
  std::string problem() const;
};

MeshReport check_mesh(const TriangleMesh& mesh);

// Signed volume enclosed by the faces (m^3): positive for a closed outward mesh, negative for an
// inward one; meaningful only for closed meshes.
double signed_volume(const TriangleMesh& mesh);

// Throws InputError "<what>: <problem>" unless check_mesh(mesh).ok(). `what` names the file or object.
void require_watertight(const TriangleMesh& mesh, const std::string& what);

// Repairs orientation of a closed, manifold mesh: makes face orientation consistent (CGAL
// PMP::orient_polygon_soup) and outward (PMP::orient_to_bound_a_volume). Returns the number of faces
// that were flipped. Leaves geometry untouched; does not close holes.
int64_t orient_outward(TriangleMesh& mesh);

}  // namespace pong::datasets
