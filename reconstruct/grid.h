// The density + diffuse colour voxel grid of the reconstruct stage.
//
// Layout (also the layout of the .npy file, see grid_io.h):
//  - values live on grid *points* (cell corners); point (i, j, k) sits at world position
//    origin + voxel * (i, j, k), i along world x, j along y, k along z; voxels are cubes;
//  - `data` is C-ordered with shape (nx, ny, nz, 4): index ((i * ny + j) * nz + k) * 4 + c, channels
//    c = 0 raw density, 1..3 raw red, green, blue;
//  - world-to-grid: index coordinates g = (p - origin) / voxel (a uniform scale and a translation).
// Post-activation (DVGO): raw values are interpolated trilinearly first, then activated:
//    sigma = density_scale * softplus(raw_density)   [1 / world unit]
//    colour = sigmoid(raw_colour)                    [sRGB, 0..1]
// Interpolating before the non-linearity lets a cell hold a sharp surface (the softplus of a linear
// ramp is a near step), which is why low resolutions already give crisp geometry.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <vector>

namespace pong::reconstruct {

constexpr int kChannels = 4;

inline double softplus(double x) { return x > 20 ? x : std::log1p(std::exp(x)); }
inline double sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }
// Inverse of softplus for y > 0.
inline double softplus_inverse(double y) { return y > 20 ? y : std::log(std::expm1(y)); }

struct Grid {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // world position of point (0, 0, 0)
  double voxel = 0;                                  // point spacing (world units)
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();    // points per axis (cells = dims - 1)
  double density_scale = 1;                          // sigma = density_scale * softplus(raw) (1/unit)
  std::vector<float> data;                           // dims.prod() * kChannels

  // A grid covering `box` with `cells` cells along its longest side (cubic voxels; the box is
  // grown to a whole number of cells, centred). All points set to `raw_density` and colour raw 0.
  static Grid covering(const Eigen::AlignedBox3d& box, int cells, double density_scale, float raw_density);

  int64_t num_points() const { return int64_t(dims.x()) * dims.y() * dims.z(); }
  Eigen::Vector3i cells() const { return dims - Eigen::Vector3i::Ones(); }
  int64_t num_cells() const { return int64_t(dims.x() - 1) * (dims.y() - 1) * (dims.z() - 1); }
  Eigen::Vector3d max_corner() const { return origin + voxel * (dims - Eigen::Vector3i::Ones()).cast<double>(); }
  Eigen::AlignedBox3d box() const { return {origin, max_corner()}; }
  int64_t point_index(int i, int j, int k) const { return (int64_t(i) * dims.y() + j) * dims.z() + k; }
  int64_t cell_index(int i, int j, int k) const { return (int64_t(i) * (dims.y() - 1) + j) * (dims.z() - 1) + k; }
  float* at(int i, int j, int k) { return data.data() + point_index(i, j, k) * kChannels; }
  const float* at(int i, int j, int k) const { return data.data() + point_index(i, j, k) * kChannels; }
  Eigen::Matrix4d world_to_grid() const;  // homogeneous: index coordinates from world
  Eigen::Vector3d point_position(int i, int j, int k) const { return origin + voxel * Eigen::Vector3d(i, j, k); }

  // Trilinear interpolation of the raw channels at world point p (clamped to the box).
  Eigen::Vector4d raw_at(const Eigen::Vector3d& p) const;
  double sigma_at(const Eigen::Vector3d& p) const { return density_scale * softplus(raw_at(p)[0]); }

  // The same field on a grid with `factor` times finer spacing over the same box (dims - 1 scaled):
  // trilinear interpolation of the raw values, so the rendered field is unchanged up to the
  // interpolation of the non-linearity between old points.
  Grid upsampled(int factor) const;
};

// Which cells a ray marcher visits (1) or skips (0), and which points are free parameters.
struct Occupancy {
  Eigen::Vector3i cell_dims = Eigen::Vector3i::Zero();
  std::vector<uint8_t> cells;            // (i * cy + j) * cz + k
  Eigen::AlignedBox3d occupied_box;      // world box of the occupied cells (empty box if none)
  int64_t num_occupied = 0;

  bool empty() const { return num_occupied == 0; }
  // Recomputes occupied_box and num_occupied from `cells`.
  void finish(const Grid& grid);
};

// Cells where some corner has opacity per step above `alpha_threshold` at step `step`, dilated by
// `dilate` cells, and restricted to `allowed` when given (same cell dims).
Occupancy occupancy_from_density(const Grid& grid, double step, double alpha_threshold, int dilate,
                                 const Occupancy* allowed = nullptr);

// Free parameters: the corners of occupied cells. `param_of_point[p]` is the parameter index (the
// parameter vector holds kChannels values per active point) or -1 for points held fixed.
struct ParameterMap {
  std::vector<int32_t> param_of_point;
  std::vector<int64_t> point_of_param;
  int64_t num_active() const { return int64_t(point_of_param.size()); }
};
ParameterMap make_parameter_map(const Grid& grid, const Occupancy& occ);

}  // namespace pong::reconstruct
