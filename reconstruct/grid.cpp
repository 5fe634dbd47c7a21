#include "reconstruct/grid.h"

#include <algorithm>

#include "datasets/core/error.h"

namespace pong::reconstruct {

Grid Grid::covering(const Eigen::AlignedBox3d& box, int cells, double density_scale, float raw_density) {
  if (cells < 2) throw InputError("grid resolution must be at least 2 cells, got " + std::to_string(cells));
  if (box.isEmpty() || !(box.sizes().minCoeff() > 0)) throw InputError("grid bounds are empty or degenerate");
  Grid g;
  const Eigen::Vector3d size = box.sizes();
  g.voxel = size.maxCoeff() / cells;
  for (int a = 0; a < 3; ++a) g.dims[a] = std::max(2, int(std::ceil(size[a] / g.voxel - 1e-9))) + 1;
  // Centre the (possibly slightly larger) grid on the box.
  const Eigen::Vector3d extent = g.voxel * (g.dims - Eigen::Vector3i::Ones()).cast<double>();
  g.origin = box.center() - 0.5 * extent;
  g.density_scale = density_scale;
  g.data.assign(size_t(g.num_points()) * kChannels, 0.0f);
  for (int64_t p = 0; p < g.num_points(); ++p) g.data[p * kChannels] = raw_density;
  return g;
}

Eigen::Matrix4d Grid::world_to_grid() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() *= 1.0 / voxel;
  m.block<3, 1>(0, 3) = -origin / voxel;
  return m;
}

Eigen::Vector4d Grid::raw_at(const Eigen::Vector3d& p) const {
  Eigen::Vector3d g = (p - origin) / voxel;
  int c[3];
  double f[3];
  for (int a = 0; a < 3; ++a) {
    g[a] = std::clamp(g[a], 0.0, double(dims[a] - 1));
    c[a] = std::min(int(g[a]), dims[a] - 2);
    f[a] = g[a] - c[a];
  }
  Eigen::Vector4d v = Eigen::Vector4d::Zero();
  for (int corner = 0; corner < 8; ++corner) {
    const int dx = corner >> 2 & 1, dy = corner >> 1 & 1, dz = corner & 1;
    const double w = (dx ? f[0] : 1 - f[0]) * (dy ? f[1] : 1 - f[1]) * (dz ? f[2] : 1 - f[2]);
    const float* q = at(c[0] + dx, c[1] + dy, c[2] + dz);
    for (int ch = 0; ch < kChannels; ++ch) v[ch] += w * q[ch];
  }
  return v;
}

Grid Grid::upsampled(int factor) const {
  Grid g;
  g.voxel = voxel / factor;
  g.dims = (dims - Eigen::Vector3i::Ones()) * factor + Eigen::Vector3i::Ones();
  g.origin = origin;
  g.density_scale = density_scale;
  g.data.resize(size_t(g.num_points()) * kChannels);
  for (int i = 0; i < g.dims.x(); ++i)
    for (int j = 0; j < g.dims.y(); ++j)
      for (int k = 0; k < g.dims.z(); ++k) {
        const Eigen::Vector4d v = raw_at(g.point_position(i, j, k));
        float* q = g.at(i, j, k);
        for (int ch = 0; ch < kChannels; ++ch) q[ch] = float(v[ch]);
      }
  return g;
}

void Occupancy::finish(const Grid& grid) {
  num_occupied = 0;
  Eigen::Vector3i lo = cell_dims, hi = Eigen::Vector3i::Constant(-1);
  for (int i = 0; i < cell_dims.x(); ++i)
    for (int j = 0; j < cell_dims.y(); ++j)
      for (int k = 0; k < cell_dims.z(); ++k)
        if (cells[(int64_t(i) * cell_dims.y() + j) * cell_dims.z() + k]) {
          ++num_occupied;
          lo = lo.cwiseMin(Eigen::Vector3i(i, j, k));
          hi = hi.cwiseMax(Eigen::Vector3i(i, j, k));
        }
  occupied_box = Eigen::AlignedBox3d();
  if (num_occupied)
    occupied_box = Eigen::AlignedBox3d(grid.origin + grid.voxel * lo.cast<double>(),
                                       grid.origin + grid.voxel * (hi + Eigen::Vector3i::Ones()).cast<double>());
}

Occupancy occupancy_from_density(const Grid& grid, double step, double alpha_threshold, int dilate,
                                 const Occupancy* allowed) {
  // Point opacities first, then cells (max over corners), then a box dilation.
  const int64_t np = grid.num_points();
  std::vector<uint8_t> point_on(np);
  const double tau_min = -std::log1p(-alpha_threshold);
  for (int64_t p = 0; p < np; ++p)
    point_on[p] = grid.density_scale * softplus(grid.data[p * kChannels]) * step > tau_min;
  Occupancy occ;
  occ.cell_dims = grid.cells();
  const Eigen::Vector3i cd = occ.cell_dims;
  std::vector<uint8_t> base(grid.num_cells(), 0);
  for (int i = 0; i < cd.x(); ++i)
    for (int j = 0; j < cd.y(); ++j)
      for (int k = 0; k < cd.z(); ++k) {
        bool on = false;
        for (int c = 0; c < 8 && !on; ++c) on = point_on[grid.point_index(i + (c >> 2 & 1), j + (c >> 1 & 1), k + (c & 1))];
        base[grid.cell_index(i, j, k)] = on;
      }
  occ.cells = base;
  if (dilate > 0) {
    // Separable max filter (box dilation) along each axis.
    std::vector<uint8_t> tmp(base.size());
    for (int axis = 0; axis < 3; ++axis) {
      tmp = occ.cells;
      for (int i = 0; i < cd.x(); ++i)
        for (int j = 0; j < cd.y(); ++j)
          for (int k = 0; k < cd.z(); ++k) {
            Eigen::Vector3i c(i, j, k);
            uint8_t v = 0;
            for (int d = -dilate; d <= dilate && !v; ++d) {
              Eigen::Vector3i q = c;
              q[axis] += d;
              if (q[axis] < 0 || q[axis] >= cd[axis]) continue;
              v = tmp[grid.cell_index(q.x(), q.y(), q.z())];
            }
            occ.cells[grid.cell_index(i, j, k)] = v;
          }
    }
  }
  if (allowed) {
    if (allowed->cell_dims != cd) throw NumericalError("occupancy: mismatched cell dimensions");
    for (size_t c = 0; c < occ.cells.size(); ++c) occ.cells[c] &= allowed->cells[c];
  }
  occ.finish(grid);
  return occ;
}

ParameterMap make_parameter_map(const Grid& grid, const Occupancy& occ) {
  ParameterMap m;
  m.param_of_point.assign(grid.num_points(), -1);
  const Eigen::Vector3i cd = occ.cell_dims;
  for (int i = 0; i < cd.x(); ++i)
    for (int j = 0; j < cd.y(); ++j)
      for (int k = 0; k < cd.z(); ++k)
        if (occ.cells[grid.cell_index(i, j, k)])
          for (int c = 0; c < 8; ++c) m.param_of_point[grid.point_index(i + (c >> 2 & 1), j + (c >> 1 & 1), k + (c & 1))] = 0;
  // Number in point order, so the parameter layout is independent of threads.
  for (int64_t p = 0; p < grid.num_points(); ++p)
    if (m.param_of_point[p] == 0) {
      m.param_of_point[p] = int32_t(m.point_of_param.size());
      m.point_of_param.push_back(p);
    }
  return m;
}

}  // namespace pong::reconstruct
