// Tricubic B-spline interpolation of a scalar field sampled on a regular grid: a C2 function of
// R^3 with exact (analytic) gradient and Hessian everywhere, including far off the grid.
//
// Construction (per axis, separable): natural cubic spline interpolation. The B-spline
// coefficients c solve (c[i-1] + 4 c[i] + c[i+1]) / 6 = f[i] for the interior samples and
// c[0] = f[0], c[n-1] = f[n-1] at the ends; outside [0, n-1] the coefficients continue linearly
// (c[-j] = c[0] - j (c[1] - c[0]), likewise past the end). With that extension the spline is
//   - an interpolant: s(grid point) = sample value (to rounding);
//   - C2 on all of R^3 (it is one B-spline with an infinite coefficient array), with zero second
//     derivative across each boundary face (natural end condition);
//   - exactly linear along an axis once a query is more than two spacings outside the grid on
//     that axis, so an optimiser evaluating infeasible iterates sees finite values and gradients
//     that keep pointing the way they did at the boundary.
// Evaluation reads 4 x 4 x 4 coefficients; value + gradient + Hessian cost ~100 ns.
// Non-finite query points give NaN outputs (no throw: optimisers probe anything).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

namespace pong::surface {

// Point samples on a regular grid with cubic cells. Point (i, j, k) is at origin + spacing (i, j, k);
// values are C-ordered with k fastest: index (i * ny + j) * nz + k (the reconstruct grid's order).
struct ScalarGrid {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // metres
  double spacing = 0;                                // metres
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();    // points per axis
  std::vector<double> values;

  int64_t num_points() const { return int64_t(dims.x()) * dims.y() * dims.z(); }
  int64_t index(int i, int j, int k) const { return (int64_t(i) * dims.y() + j) * dims.z() + k; }
  double at(int i, int j, int k) const { return values[index(i, j, k)]; }
  Eigen::Vector3d position(int i, int j, int k) const { return origin + spacing * Eigen::Vector3d(i, j, k); }
  Eigen::AlignedBox3d box() const {
    return {origin, origin + spacing * (dims - Eigen::Vector3i::Ones()).cast<double>()};
  }
};

// Throws InputError unless dims >= 2 on every axis, spacing > 0, values.size() == num_points() and
// every value is finite (the message names `what`, the count and the first bad point).
void check_scalar_grid(const ScalarGrid& grid, const char* what);

// Trilinear value of the grid's samples at x (metres; clamped to the grid's box).
double trilinear(const ScalarGrid& grid, const Eigen::Vector3d& x);

// The part [*t0, *t1] (t0 >= 0) of the ray eye + t dir inside `box` (slab test); empty when *t0 > *t1.
void ray_box_interval(const Eigen::Vector3d& eye, const Eigen::Vector3d& dir, const Eigen::AlignedBox3d& box,
                      double* t0, double* t1);

// Separable Gaussian smoothing with standard deviation `sigma_m` (metres; <= 0: a copy), kernel
// truncated at 3 sigma, the grid's border values repeated beyond the border. Parallel, deterministic.
ScalarGrid gaussian_smoothed(const ScalarGrid& grid, double sigma_m);

class BSplineGrid {
 public:
  BSplineGrid() = default;
  // Interpolating natural spline of `samples` (see the top of the file). Throws InputError for a
  // bad grid (check_scalar_grid). Parallel over grid lines with TBB, deterministic.
  explicit BSplineGrid(const ScalarGrid& samples);

  // Any of the outputs may be null. Gradient in units of value per metre, Hessian per metre^2.
  void evaluate(const Eigen::Vector3d& x, double* value, Eigen::Vector3d* gradient, Eigen::Matrix3d* hessian) const;
  double value(const Eigen::Vector3d& x) const;

  const Eigen::AlignedBox3d& box() const { return box_; }  // the sample points' box (metres)
  double spacing() const { return spacing_; }
  const Eigen::Vector3i& dims() const { return dims_; }
  bool empty() const { return coef_.empty(); }

 private:
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  double spacing_ = 0;
  Eigen::Vector3i dims_ = Eigen::Vector3i::Zero();
  Eigen::AlignedBox3d box_;
  std::vector<double> coef_;  // B-spline coefficients, same layout as the samples
};

}  // namespace pong::surface
