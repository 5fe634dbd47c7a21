// The surface stage as a whole: from a density grid folder (reconstruct/grid_io.h) or a dataset
// object (a builtin name or an object folder) to the run directory's surface/ folder
// (shared/design/pipeline.md):
//   surface.json    format "pong.surface" v1: the source, the level and how it was chosen
//                   (LevelChoice::to_json), the smoothing, the normalisation g_ref, the sign
//                   convention, the mesh statistics and the eq. 12 options used for curvature.ply
//   mesh.ply        the cleaned, watertight, outward mesh (marching cubes; for an object: its own mesh,
//                   decimated to --faces when asked)
//   curvature.ply   the same mesh with per-vertex kappa1, kappa2, mean/gaussian curvature,
//                   sigma1, sigma2, s (marching_cubes.h)
// The folder is written through a StagingDir: on any error nothing (or the earlier folder) remains.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "datasets/core/json_io.h"
#include "capture/camera.h"
#include "surface/curvature_sigma.h"
#include "surface/density_surface.h"
#include "surface/enclosed_voids.h"
#include "surface/implicit_surface.h"
#include "surface/level_selection.h"
#include "surface/marching_cubes.h"
#include "surface/mesh_smoothing.h"
#include "surface/support_plane.h"
#include "surface/unseen_space.h"

namespace pong::surface {

namespace fs = std::filesystem;

struct ExtractOptions {
  std::optional<double> level;     // unset: automatic (silhouettes when a capture with masks is found)
  double smoothing_m = -1;         // density smoothing (m); < 0: 1.5 voxels
  DensityField field = DensityField::kRaw;  // grids: which field the level set is of (density_surface.h)
  // grids: fill enclosed voids with this ball radius (enclosed_voids.h); < 0: no filling. 0: only voids
  // with no empty path to the border. 0, not 2: on the fits of the current reconstruct defaults
  // (distortion loss 0.1) radius 2 only filled narrow concavities and holes (1-3k grid points) and made
  // the median normal error 0.2-3.6 deg worse on all five sim5 objects (Chamfer equal or +0.01%); radius
  // 0 gave the same meshes as no filling there (README Surface) and still closes truly enclosed voids.
  int void_radius_voxels = 0;
  // grids: cavity filling closed below by the support plane when there is one (enclosed_voids.h
  // fill_cavities_guided), after the void filling. On, with the density itself as the guide (sigma 0,
  // no opening), margin 2, table margin 2: on the 9 reconstructed objects (README Surface) the table
  // closure takes the Rubik's cube from 1.82 to 0.35% Chamfer (its fit is a box open at the unseen
  // bottom), the tape dispenser 0.79 -> 0.65%, the rounded box 0.63 -> 0.56%, the teacup 1.29 -> 1.36%
  // (its foot ring's hollow, which no camera sees, is filled), the other five unchanged, the floor
  // unchanged on all 9. A 2.5-voxel Gaussian guide filled the same points on all 9 fits and made the
  // tape's floor worse (0.23 -> 0.25%); an opening of 2 voxels fixes the camera (1.17 -> 0.75%) but
  // fills the real gap under its lens barrel on the floor (0.21 -> 0.51%).
  CavityFillOptions cavity_fill = [] {
    CavityFillOptions c;
    c.enabled = true;
    c.guide_sigma_voxels = 0;
    c.guide_opening_voxels = 0;
    c.margin_voxels = 2;
    c.table_margin_voxels = 2;
    return c;
  }();
  int64_t target_faces = 0;        // mesh simplification; 0: keep the marching-cubes resolution
  // grids: denoising of the marching-cubes mesh (mesh_smoothing.h), after the Newton projection and
  // before simplification; objects' meshes are the truth and are never smoothed. Windowed sinc, 10
  // iterations, pass band 0.01: screened on the 9 reconstructed objects and on the truth as a density
  // through the same path (README Surface), 20 iterations lowered the fits' normal errors a little
  // more but took the Rubik's cube's and the tape dispenser's floor over the 3 degree target (1.8 ->
  // 3.8, 2.5 -> 3.3 deg: the grooves and edges get rounded); bilateral normal filtering was no better
  // and 5-50x slower; CGAL smooth_shape collapsed thin parts.
  MeshSmoothingOptions mesh_smoothing = [] {
    MeshSmoothingOptions m;
    m.method = MeshSmoothing::kWindowedSinc;
    m.iterations = 10;
    m.passband = 0.01;
    return m;
  }();
  // grids: cut the field below the support plane z = support_z_m (support_plane.h). Unset and
  // support_from_capture: the table height the capture records (synthetic.json), if it has one
  // (real captures record none: no cut).
  std::optional<double> support_z_m;
  bool support_from_capture = true;
  // grids, with a support plane: fill the unseen gap under the solid down to the plane in the columns
  // where it starts within this many voxels above it (support_plane.h fill_to_support_plane); 0: off.
  // 2: on the sim5 fits with depth (README Surface, "Session 14") the median normal error drops on the
  // Rubik's cube 5.73 -> 4.97 deg and the tape dispenser 7.57 -> 6.00 deg (Chamfer 0.31 -> 0.29%, 0.50 ->
  // 0.44%), the camera is unchanged, teacup and teddy move by <= 0.1 deg and 0.017%; on four held-out
  // builtins and on fits without depth it helps or is neutral. 4 fills the real gap under the camera's
  // body, which stands 2-5 mm up on small feet (0.39 -> 0.44%, 5.7 -> 6.7 deg).
  double support_fill_voxels = 2;
  // grids, with the capture's cameras and a support plane: fill the empty points no view can have seen
  // (unseen_space.h), after the support fill and before the void and cavity filling. On: on the 9 reconstructed objects
  // of the depth-spread sweep (README Surface, "Session 15") it alone lowers Chamfer on 5 (camera 0.386
  // -> 0.312%, Rubik's cube 0.286 -> 0.263%) and the median normal error on 5, the teacup +0.007% /
  // -0.10 deg, the rest unchanged; with the spread term at W 10-20 it is what keeps the sphere's
  // hollow, unseen inside solid (1.80 -> 0.32%). 0.1-0.3 s per extraction at 96^3.
  UnseenFillOptions unseen_fill;
  // The cameras of the unseen fill when not taken from a capture (load_surface: the ones recorded).
  std::vector<ViewCamera> unseen_views;
  fs::path capture;                // capture for silhouettes; empty: <grid dir>/../capture if present
  bool use_capture = true;         // false: never use silhouettes
  double object_spacing_m = 0;     // objects: SDF grid spacing (0: diagonal / 160)
  SigmaOptions sigma;
};

struct ExtractResult {
  Json summary;                    // the surface.json content
  std::unique_ptr<ImplicitSurface> surface;
};

// The density path of extract_surface without files: smoothing (options.smoothing_m), level choice
// (options.level, else silhouettes of `capture` when given and options.use_capture, else the
// gradient criterion) and the implicit surface. Silhouettes that cannot be used fall back to the
// gradient criterion with a note, unless `capture_required` (then the InputError propagates).
// `samples` are the activated density (density_samples) or, for options.field kRaw, the raw density
// (raw_density_samples) of a grid with `density_scale`. Levels are chosen and reported as densities
// (LevelChoice, 1 / world unit) for both fields; the surface's own level is in its field's units.
struct DensityChoice {
  std::unique_ptr<DensitySurface> surface;
  LevelChoice level;               // density units
  DensityField field = DensityField::kActivated;
  double field_level = 0;          // the surface's level: = level.level, or its raw level
  VoidFilling voids;               // radius_voxels -1: not filled
  CavityFilling cavities;          // options.enabled false: not filled
  std::optional<SupportCut> support;  // when options.support_z_m was set
  std::optional<SupportFill> support_fill;  // when options.support_fill_voxels > 0 and there is a plane
  std::optional<UnseenFill> unseen;        // when options.unseen_fill.enabled
  std::vector<ViewCamera> unseen_views;     // the cameras it used
  std::string note;                // why the capture was not used, if it was not
};
DensityChoice choose_density_surface(ScalarGrid samples, double density_scale, const ExtractOptions& options,
                                     const capture::Capture* capture, bool capture_required = false);

// Throws InputError / IoError naming the input for a missing or bad grid / object, no surface at
// the level, NaNs; NumericalError when the mesh cannot be made watertight.
ExtractResult extract_surface(const std::string& input, const fs::path& out_dir, const ExtractOptions& options);

// An implicit surface from: a surface folder (or its surface.json; rebuilt from its source with its
// recorded level and smoothing), a density grid folder (automatic level unless `level`), or an
// object (builtin name or folder; ground-truth SDF). `summary` receives what was chosen.
std::unique_ptr<ImplicitSurface> load_surface(const std::string& spec, const ExtractOptions& options = {},
                                              Json* summary = nullptr);

}  // namespace pong::surface
