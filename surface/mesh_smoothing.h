// Feature-preserving denoising of a closed marching-cubes mesh (issue 5: the reconstructed objects'
// mesh normals). The fitted density has bumps of a few voxels (signed-distance std 1.4-3.6 mm
// against 0.1-0.3 mm for the truth as a density, README Surface), so the mesh normals are off by
// 5-19 degrees (median) while the level set sits within ~0.5 mm of the truth. These filters move
// vertices only: the face list (topology, watertightness, orientation) is unchanged.
//
//   kWindowedSinc     VTK's vtkWindowedSincPolyDataFilter (G. Taubin, T. Zhang, G. Golub, "Optimal
//                     surface smoothing as filter design", ECCV 1996): a windowed-sinc low-pass
//                     polynomial of the graph Laplacian; no shrinkage. `passband` (0, 2): lower
//                     smooths longer wavelengths; `iterations` = the polynomial degree. With
//                     `feature_edges`, edges whose dihedral angle exceeds `feature_angle_deg`
//                     are smoothed only along themselves (VTK FeatureEdgeSmoothing).
//   kCgalShape        CGAL PMP::smooth_shape: implicit mean-curvature flow (Desbrun et al. 1999),
//                     `time_step` (s of flow) per iteration; shrinks (mean-curvature flow).
//   kCgalAngleArea    CGAL PMP::angle_and_area_smoothing: tangential relaxation of the triangles
//                     (projected back onto the input surface): triangle quality, not denoising.
//   kBilateralNormal  bilateral normal filtering + vertex update (Y. Zheng, H. Fu, O. Au, C.-L. Tai,
//                     "Bilateral normal filtering for mesh denoising", IEEE TVCG 2011, the local
//                     scheme, eq. 7-8; vertex update of X. Sun et al., "Fast and effective
//                     feature-preserving mesh denoising", IEEE TVCG 2007, eq. 10). Face normals
//                     are averaged over the faces whose centroids lie within `radius_m` of the
//                     face's centroid (reached through shared vertices), weighted by area,
//                     exp(-d^2 / 2 sigma_s^2) (sigma_s = radius / 2) and exp(-|n_i - n_j|^2 / 2
//                     sigma_r^2); `normal_iterations` times; then `iterations` vertex updates
//                     x_i += 1/|F_i| sum_{f in F_i} n_f n_f^T (c_f - x_i) move every vertex towards
//                     the planes of its faces with the filtered normals. sigma_r small keeps sharp
//                     edges (a normal on the other side of an edge gets weight ~0).
// Same input, options and thread count: same output (no randomness; parallel loops write disjoint
// entries from the previous iterate).
#pragma once

#include <string>

#include "datasets/core/json_io.h"
#include "datasets/core/mesh.h"

namespace pong::surface {

enum class MeshSmoothing { kNone, kWindowedSinc, kCgalShape, kCgalAngleArea, kBilateralNormal };

std::string mesh_smoothing_name(MeshSmoothing m);  // none, windowed_sinc, cgal_shape, cgal_angle_area, bilateral_normal
MeshSmoothing parse_mesh_smoothing(const std::string& name);  // InputError listing the names

struct MeshSmoothingOptions {
  MeshSmoothing method = MeshSmoothing::kNone;
  int iterations = 20;               // sinc degree / CGAL iterations / bilateral vertex-update iterations
  double passband = 0.01;            // windowed sinc, in (0, 2)
  bool feature_edges = false;        // windowed sinc: FeatureEdgeSmoothing
  double feature_angle_deg = 45;     // windowed sinc feature edges, (0, 180)
  double time_step = 1e-4;           // cgal_shape: flow time per iteration, > 0
  int normal_iterations = 10;        // bilateral: normal filtering passes, >= 1
  double radius_m = 0;               // bilateral neighbourhood radius (m); 0: 2 x the mean edge length
  double sigma_r = 0.35;             // bilateral range width on |n_i - n_j| (in [0, 2]), > 0
  void validate() const;             // InputError naming the option (the CLI flag's name)
  Json to_json() const;              // the method and the fields it uses
};

// From a JSON object {"method": ..., "iterations": ..., "passband": ..., "feature_edges": ...,
// "feature_angle_deg": ..., "time_step": ..., "normal_iterations": ..., "radius_m": ..., "sigma_r": ...}
// (missing keys: `defaults`' values); unknown keys and bad values fail naming the field.
MeshSmoothingOptions mesh_smoothing_from_json(const JsonReader& j, const MeshSmoothingOptions& defaults = {});

struct MeshSmoothingStats {
  double seconds = 0;
  double max_displacement_m = 0, mean_displacement_m = 0;
  double radius_m = 0;               // bilateral: the radius used
};

// Smooths `mesh` in place (its vertices only). Throws InputError for bad options or a mesh without
// faces, NumericalError when a filter produces non-finite coordinates.
MeshSmoothingStats smooth_mesh(TriangleMesh& mesh, const MeshSmoothingOptions& options);

}  // namespace pong::surface
