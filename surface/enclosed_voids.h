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

#include "surface/bspline_grid.h"

namespace pong::surface {

struct VoidFilling {
  int radius_voxels = 0;
  int64_t filled_points = 0;     // empty points made solid
  int64_t empty_points = 0;      // {rho <= level} before
  double fill_value = 0;         // the value given to them (median of {rho > level})
};

// Fills `density` in place (density: larger = more solid; `level` the surface level). radius 0:
// only voids with no empty path at all to the border. Throws InputError for radius < 0 or a bad
// grid (check_scalar_grid).
VoidFilling fill_enclosed_voids(ScalarGrid& density, double level, int radius_voxels);

}  // namespace pong::surface
