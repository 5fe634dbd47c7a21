// TriangleMesh <-> CGAL::Surface_mesh (EPICK points), for the .cpp files that hand meshes to CGAL
// (checks, ground truth, smoothing, simplification, hulls). Include it only from .cpp files: CGAL stays
// out of the public headers of the stages (as VTK does, vtk_mesh.h).
#pragma once

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>

#include "datasets/core/mesh.h"

namespace pong::datasets {

using CgalMesh = CGAL::Surface_mesh<CGAL::Exact_predicates_inexact_constructions_kernel::Point_3>;

// Replaces sm by the mesh: vertex i of the mesh is CgalMesh::Vertex_index(i), one face per triangle in
// order. Returns -1, or the first face CGAL refused (the surface is not manifold there; sm is then partial).
Eigen::Index to_surface_mesh(const TriangleMesh& m, CgalMesh& sm);

// The live vertices (in index order) and faces (their first three vertices) of sm.
TriangleMesh from_surface_mesh(const CgalMesh& sm);

}  // namespace pong::datasets
