// The implicit surface of a reconstructed density grid at a density level.
//
//   rho(x)   the grid's activated density (reconstruct/grid.h: density_scale * softplus(raw) at the
//            grid points; 1 / world unit), smoothed by a Gaussian of std `smoothing_m`, then
//            interpolated by the C2 tricubic spline of bspline_grid.h (so the field is smooth even
//            though the reconstruct stage's own renderer interpolates raw values trilinearly);
//   s(x)   = (level - rho(x)) / g_ref                                       [metres near the surface]
//            negative inside (rho > level), positive outside; g_ref is the median |grad rho| over the
//            level set (estimated at the grid points next to a level crossing), so |grad s| ~ 1 on the
//            surface and s is ~ a signed distance there; the curvature (curvature.h) does not depend
//            on the normalisation. Far from the object rho is ~ constant, so s tends to the constant
//            level / g_ref with a vanishing gradient: an optimiser far outside gets little direction
//            from a density (inherent to densities; use the mesh's SDF for that).
// Positions are metres in the object frame: world (grid) units times metres_per_unit.
#pragma once

#include <memory>
#include <string>

#include "reconstruct/grid.h"
#include "surface/bspline_grid.h"
#include "surface/implicit_surface.h"

namespace pong::surface {

// The activated density at the grid points, positions in metres (density unchanged: 1 / world unit).
// Throws InputError "<what>: N non-finite raw density values, first at point (i, j, k)" for NaN/inf,
// and for an empty grid.
ScalarGrid density_samples(const reconstruct::Grid& grid, double metres_per_unit, const char* what = "density grid");

// Which field of the grid a surface is a level set of.
//  kActivated  sigma = density_scale softplus(raw) at the grid points, smoothed and splined.
//  kRaw        the raw (pre-activation) density at the grid points, smoothed and splined. The
//              reconstruct renderer interpolates raw values and activates afterwards (grid.h, DVGO's
//              post-activation), so a surface sits *inside* a cell where raw crosses the threshold
//              along a near-linear ramp; the activated samples are a near step at the points and lose
//              that sub-voxel position (aliasing: bumps of up to half a voxel). softplus is monotone,
//              so a density level L is the raw level softplus^-1(L / density_scale).
enum class DensityField { kActivated, kRaw };
std::string density_field_name(DensityField f);         // "activated", "raw"
DensityField parse_density_field(const std::string& s);  // InputError naming the choices

// The raw density at the grid points (same checks and layout as density_samples).
ScalarGrid raw_density_samples(const reconstruct::Grid& grid, double metres_per_unit, const char* what = "density grid");
// density_scale softplus(raw) of every sample.
ScalarGrid activated(const ScalarGrid& raw, double density_scale);
// The raw level of density level L: softplus^-1(L / density_scale); InputError unless L > 0.
double raw_level(double density_level, double density_scale);

struct DensitySurfaceOptions {
  double smoothing_m = -1;  // Gaussian std (m); < 0: 1.5 voxels (see resolve_smoothing); 0: none
  bool normalise = true;    // divide by g_ref (else s = level - rho, in density units)
};

// Resolves smoothing_m < 0 to the default, 1.5 voxels of `samples`. Measured on a sphere of 20 voxels
// radius whose density edge is sharper than a voxel (tests/surface): 1 voxel gives 20% curvature
// errors (aliasing), 1.5 voxels 7% with the level set 0.3 mm (0.11 voxel) inside, 2 voxels 4% and 0.5 mm.
double resolve_smoothing(double smoothing_m, const ScalarGrid& samples);

class DensitySurface : public ImplicitSurface {
 public:
  // `smoothed`: density samples already smoothed (see density_samples + gaussian_smoothed).
  // Throws InputError when the level is not finite or the smoothed density never crosses it
  // ("no surface at density level L: the smoothed density spans [a, b]").
  DensitySurface(ScalarGrid smoothed, double level, double smoothing_m, bool normalise = true);
  // From a grid: samples, smoothing, spline.
  DensitySurface(const reconstruct::Grid& grid, double metres_per_unit, double level, const DensitySurfaceOptions& options = {});

  void evaluate(const Eigen::Vector3d& x, double* v, Eigen::Vector3d* g, Eigen::Matrix3d* h) const override;
  Eigen::AlignedBox3d bounds() const override { return bounds_; }
  // Newton from the closest point of the level set's marching-cubes mesh (largest component), not
  // from x: far from the object the density is flat and Newton from x has no direction (or jumps).
  // The mesh is built on the first call (thread-safe) and kept.
  Eigen::Vector3d project(const Eigen::Vector3d& x, double tolerance_m = 1e-9, int max_iterations = 50) const override;
  std::string description() const override;

  double level() const { return level_; }
  double gradient_scale() const { return g_ref_; }  // g_ref (density per metre), 1 when not normalised
  double smoothing_m() const { return smoothing_m_; }
  const ScalarGrid& smoothed_density() const { return samples_; }
  const BSplineGrid& density_spline() const { return spline_; }

 private:
  struct LevelSetMesh;  // the lazily built mesh and its distance queries (density_surface.cpp)
  ScalarGrid samples_;
  BSplineGrid spline_;
  double level_ = 0, g_ref_ = 1, smoothing_m_ = 0;
  Eigen::AlignedBox3d bounds_;
  std::shared_ptr<LevelSetMesh> level_set_;
};

// Median |grad rho| (central differences) at grid points next to a crossing of `level`, and the
// number of crossing edges; 0 crossings means no surface at that level.
double level_gradient_scale(const ScalarGrid& density, double level, int64_t* crossings = nullptr);

}  // namespace pong::surface
