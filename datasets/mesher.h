// Meshing signed-distance models: sample on a regular grid (in parallel with TBB; deterministic, every
// sample depends only on its position) and extract the zero level set with VTK's flying edges
// (W. Schroeder, R. Maynard, B. Geveci, "Flying edges: a high-performance scalable isocontouring
// algorithm", IEEE LDAV 2015). The grid is padded so the solid never touches its border: the result is
// closed by construction, and faces are oriented outward (flipped if the enclosed volume is negative).
//
// Sampling uses a narrow band: blocks of 8^3 samples whose centre is farther from the surface than
// twice the block's half-diagonal are filled with the centre value (same sign everywhere in the block
// for a 1-Lipschitz distance bound), the others are sampled point by point.
#pragma once

#include <Eigen/Core>

#include "datasets/core/mesh.h"
#include "datasets/sdf.h"

namespace pong::datasets {

struct MeshingStats {
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();  // grid samples along x, y, z
  double voxel_size_m = 0.0;
  int64_t evaluations = 0;                          // SDF evaluations actually made
  double seconds = 0.0;
};

// A tight box around the solid sdf <= 0: sdf.bounds() is conservative (smooth unions and transforms
// grow it), so the solid is located by sampling sdf.bounds() at `probes` samples along its longest
// side; samples within half a probe diagonal of the surface or inside bound the result, which is then
// grown by one probe spacing. Throws NumericalError if no sample is near the solid.
Eigen::AlignedBox3d tight_bounds(const Sdf& sdf, int probes = 128);

// Meshes the solid sdf <= 0 with cubic voxels of `voxel_size_m`, inside tight_bounds(sdf) plus a margin.
// Throws ResourceError if the grid would exceed 150 M samples, NumericalError if the level set is empty.
TriangleMesh mesh_sdf(const Sdf& sdf, double voxel_size_m, MeshingStats* stats = nullptr);

// Quadric-error decimation (vtkQuadricDecimation, M. Garland and P. Heckbert, SIGGRAPH 1997) to about
// `target_faces` triangles, with volume preservation. Colours and scalars are dropped (callers re-bake).
// Does not check the result: callers must (decimation can break manifoldness).
TriangleMesh decimate_mesh(const TriangleMesh& mesh, int64_t target_faces);

}  // namespace pong::datasets
