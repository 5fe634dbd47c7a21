// Filling the parts of a fitted density that no camera can have seen empty.
//
// A radiance-field fit constrains the density only where rays terminate: the inside of an object
// is never observed, and the fit leaves it partly empty (the shell is a few voxels thick with
// holes). The level set then has inner sheets: cavities joined to the outer surface through holes
// in the shell, which the marching-cubes mesh follows deep into the object (measured on the
// reconstructed builtin objects: 5% of the mesh more than 5-19 mm inside the true surface, median
// normal errors of 30-45 degrees; tools/bench/surface_accuracy.cpp).
//
// The outside is what a ball of radius R can reach from the grid's border through empty space
// ({rho <= level}): the morphological opening of empty space (erosion by R, flood fill from the
// border, dilation by R; cube structuring elements of side 2R + 1 grid points, separable). Every
// other empty point (enclosed voids, and cavities reached only through openings narrower than
// about 2R) is set to the median of the solid's values, so it joins the solid. Concavities narrower than 2R
// are filled too: R must stay below the object's real openings (a cup's mouth, a handle's hole).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "datasets/core/json_io.h"
#include "surface/bspline_grid.h"

namespace pong::surface {

struct VoidFilling {
  int radius_voxels = 0;
  int64_t filled_points = 0;     // empty points made solid
  int64_t empty_points = 0;      // {rho <= level} before
  double fill_value = 0;         // the value given to them (median of {rho > level})
};

// The median of the values above `level`: the value filled points take (a typical inside value; the
// maximum would put a steep step into the spline where a filled void meets the outside: ringing, bad
// normals). nullopt when nothing is solid.
std::optional<double> solid_median(const std::vector<double>& values, double level);

// Fills `density` in place (density: larger = more solid; `level` the surface level). radius 0:
// only voids with no empty path at all to the border. Throws InputError for radius < 0 or a bad
// grid (check_scalar_grid).
VoidFilling fill_enclosed_voids(ScalarGrid& density, double level, int radius_voxels);

// Cavity filling guided by a more strongly smoothed copy, closed below by the support plane (issue 5).
//
// Some fits' level sets enclose cavities joined to the outside through openings far wider than the
// opening above can close without also filling every concavity of that width. Measured on the nine
// reconstructed builtin objects (README Surface): the Rubik's cube's fit is a hollow box open at the
// bottom (the face on the table, which no camera sees: 21-50% of its footprint is solid in the first
// 3 mm above the table), so its mesh follows the inner walls and encloses 57% of the true volume.
// Two things make such cavities enclosed, and then they are filled:
//   the support plane: nothing is below the table, and the object rests on it, so the half-space
//            below the table is not a way out: the outside is only what connects to the grid border
//            above the slab z < z_table + table_margin voxels (the fit is unreliable within a few
//            voxels of the table, seen only at grazing angles: the cube's walls have 6-voxel gaps in
//            the first voxel above it, none from the third);
//   a guide: the density smoothed further, to a total Gaussian std of guide_sigma_voxels (Gaussians
//            compose: the extra std is sqrt(guide^2 - density_sigma^2)), which closes holes a few
//            voxels wide in a dense shell; it only decides *where* the inside is, the density keeps
//            its own surface (meshing the smoothed copy itself rounds every real edge: on the truth
//            as a density it breaks the 3-degree normal target).
// Then:
//   outside  = the guide's empty points {guide <= level} above the slab connected to the border
//              (6-neighbours) through such points, dilated by margin_voxels (a cube of side 2 margin + 1);
//              with guide_opening_voxels R > 0 the guide's empty space is opened first, as in
//              fill_enclosed_voids: only where a cube of side 2R + 1 passes (erosion by R, flood fill,
//              dilation by R + margin), which closes holes narrower than ~2R + 1 voxels whatever the
//              density around them (the camera's fit: a cavity behind a hole the 2.5-voxel Gaussian
//              leaves open, closed by R = 2);
//   filled   = the density's empty points above the slab not in that outside, and, column by column,
//              the slab's empty points from z_table up when the column's first point above the slab is
//              filled (the cavity reaches down to the table); set to the median of the density's solid
//              values (as fill_enclosed_voids).
// The margin keeps the density's own surface wherever it lies within `margin` voxels of the guide's
// outside: convex edges (where the guide's level set lies inside the density's), concave corners and
// grooves up to that depth, and the mouths of closed holes (capped `margin` voxels in). Openings the
// guide does not close (a cup's mouth, facing up: wider than a few guide sigmas) leave the cavity
// connected to the border: not filled. A cavity that opens only onto the table (an upturned cup, a
// foot ring's hollow) is filled: no camera can see into it.
struct CavityFillOptions {
  bool enabled = false;
  double guide_sigma_voxels = 2.5;  // total Gaussian std of the guide, voxels; <= the density's: the density itself
  int guide_opening_voxels = 0;     // R: open the guide's empty space by a cube of side 2R + 1 first; 0: no opening
  int margin_voxels = 2;            // empty points within this Chebyshev distance of the guide's outside stay empty
  int table_margin_voxels = 2;      // the slab above the support plane that does not connect to the outside

  // InputError naming the option for a guide sigma outside [0, 16] or not finite, an opening, margin or
  // table margin outside [0, 16].
  void validate() const;
  Json to_json() const;  // {"enabled", "guide_sigma_voxels", "guide_opening_voxels", "margin_voxels", "table_margin_voxels"}
};
// Reads the keys of to_json (any may be absent: `defaults`), validated; unknown keys and bad values
// fail naming the field.
CavityFillOptions cavity_fill_from_json(const JsonReader& j, const CavityFillOptions& defaults);

struct CavityFilling {
  CavityFillOptions options;
  std::optional<double> table_z_m;   // the support plane used to close the outside, if any
  double guide_extra_sigma_m = 0;    // the extra smoothing applied to make the guide (m)
  int64_t empty_points = 0;          // {density <= level} before
  int64_t guide_outside_points = 0;  // the guide's border-connected empty points, before the margin
  int64_t filled_points = 0;         // empty points made solid (slab points included)
  int64_t filled_table_points = 0;   // of which in the slab above the table
  double fill_value = 0;
  double seconds = 0;
  Json to_json() const;  // the options and the figures above, for surface.json
};

// Fills `density` (already smoothed by a Gaussian of density_sigma_m; larger = more solid, surface
// at `level`) in place; table_z_m: the support plane (support_plane.h), nullopt: the outside may
// come from any side. Throws InputError for bad options (validate), a non-finite level or table, or
// a bad grid (check_scalar_grid). Deterministic (the smoothing is, and the outside is a set).
CavityFilling fill_cavities_guided(ScalarGrid& density, double level, double density_sigma_m,
                                   const CavityFillOptions& options, std::optional<double> table_z_m = std::nullopt);

}  // namespace pong::surface
