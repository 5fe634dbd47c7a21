#include "surface/density_surface.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <mutex>

#include "datasets/core/error.h"
#include "datasets/object.h"
#include "surface/marching_cubes.h"

namespace pong::surface {

namespace {

ScalarGrid grid_samples(const reconstruct::Grid& grid, double mpu, const char* what, bool activate) {
  const std::string w = what;
  if ((grid.dims.array() < 2).any() || grid.data.empty())
    throw InputError(w + ": empty grid (needs at least 2 points per axis)");
  if (int64_t(grid.data.size()) != grid.num_points() * reconstruct::kChannels)
    throw InputError(w + ": data size does not match the grid dimensions");
  if (!(grid.voxel > 0) || !(mpu > 0)) throw InputError(w + ": voxel size and metres_per_unit must be positive");
  ScalarGrid s;
  s.origin = grid.origin * mpu;
  s.spacing = grid.voxel * mpu;
  s.dims = grid.dims;
  s.values.resize(grid.num_points());
  int64_t bad = 0, first = -1;
  for (int64_t p = 0; p < grid.num_points(); ++p) {
    const double raw = grid.data[p * reconstruct::kChannels];
    if (!std::isfinite(raw)) {
      if (first < 0) first = p;
      ++bad;
      s.values[p] = 0;
      continue;
    }
    s.values[p] = activate ? grid.density_scale * reconstruct::softplus(raw) : raw;
  }
  if (bad > 0) {
    const int64_t k = first % s.dims.z(), j = (first / s.dims.z()) % s.dims.y(), i = first / (int64_t(s.dims.y()) * s.dims.z());
    throw InputError(w + ": " + std::to_string(bad) + " non-finite raw density values (NaN or infinite), first at point (" +
                     std::to_string(i) + ", " + std::to_string(j) + ", " + std::to_string(k) + ")");
  }
  return s;
}

}  // namespace

ScalarGrid density_samples(const reconstruct::Grid& grid, double mpu, const char* what) {
  return grid_samples(grid, mpu, what, true);
}

ScalarGrid raw_density_samples(const reconstruct::Grid& grid, double mpu, const char* what) {
  return grid_samples(grid, mpu, what, false);
}

std::string density_field_name(DensityField f) { return f == DensityField::kRaw ? "raw" : "activated"; }

DensityField parse_density_field(const std::string& s) {
  if (s == "raw") return DensityField::kRaw;
  if (s == "activated") return DensityField::kActivated;
  throw InputError("density field: '" + s + "' is neither 'raw' nor 'activated'");
}

ScalarGrid activated(const ScalarGrid& raw, double density_scale) {
  ScalarGrid a = raw;
  for (double& v : a.values) v = density_scale * reconstruct::softplus(v);
  return a;
}

double raw_level(double density_level, double density_scale) {
  if (!(density_level > 0) || !(density_scale > 0) || !std::isfinite(density_level / density_scale)) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "density level %.6g (density scale %.6g): a raw level needs both finite and > 0",
                  density_level, density_scale);
    throw InputError(buf);
  }
  return reconstruct::softplus_inverse(density_level / density_scale);
}

double resolve_smoothing(double smoothing_m, const ScalarGrid& samples) {
  return smoothing_m < 0 ? 1.5 * samples.spacing : smoothing_m;
}

double level_gradient_scale(const ScalarGrid& d, double level, int64_t* crossings) {
  const Eigen::Vector3i n = d.dims;
  std::vector<double> mags;
  int64_t count = 0;
  auto grad_mag = [&](int i, int j, int k) {
    auto c = [&](int a, int b, int cc) { return d.at(std::clamp(a, 0, n.x() - 1), std::clamp(b, 0, n.y() - 1), std::clamp(cc, 0, n.z() - 1)); };
    const double gx = (c(i + 1, j, k) - c(i - 1, j, k)) / (2 * d.spacing);
    const double gy = (c(i, j + 1, k) - c(i, j - 1, k)) / (2 * d.spacing);
    const double gz = (c(i, j, k + 1) - c(i, j, k - 1)) / (2 * d.spacing);
    return std::sqrt(gx * gx + gy * gy + gz * gz);
  };
  for (int i = 0; i < n.x(); ++i)
    for (int j = 0; j < n.y(); ++j)
      for (int k = 0; k < n.z(); ++k) {
        const bool in = d.at(i, j, k) > level;
        bool cross = false;
        if (i + 1 < n.x() && (d.at(i + 1, j, k) > level) != in) cross = true, ++count;
        if (j + 1 < n.y() && (d.at(i, j + 1, k) > level) != in) cross = true, ++count;
        if (k + 1 < n.z() && (d.at(i, j, k + 1) > level) != in) cross = true, ++count;
        if (cross) mags.push_back(grad_mag(i, j, k));
      }
  if (crossings) *crossings = count;
  if (mags.empty()) return 0;
  std::nth_element(mags.begin(), mags.begin() + mags.size() / 2, mags.end());
  return mags[mags.size() / 2];
}

DensitySurface::DensitySurface(ScalarGrid smoothed, double level, double smoothing_m, bool normalise)
    : samples_(std::move(smoothed)), level_(level), smoothing_m_(smoothing_m) {
  check_scalar_grid(samples_, "density surface");
  if (!std::isfinite(level)) throw InputError("density surface: the level is not finite");
  const auto [lo, hi] = std::minmax_element(samples_.values.begin(), samples_.values.end());
  int64_t crossings = 0;
  const double g = level_gradient_scale(samples_, level, &crossings);
  if (crossings == 0) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "no surface at density level %.6g: the smoothed density spans [%.6g, %.6g]", level,
                  *lo, *hi);
    throw InputError(buf);
  }
  g_ref_ = normalise && g > 0 ? g : 1.0;
  spline_ = BSplineGrid(samples_);
  // Bounds: grid points inside, grown by one spacing.
  Eigen::AlignedBox3d b;
  for (int i = 0; i < samples_.dims.x(); ++i)
    for (int j = 0; j < samples_.dims.y(); ++j)
      for (int k = 0; k < samples_.dims.z(); ++k)
        if (samples_.at(i, j, k) > level) b.extend(samples_.position(i, j, k));
  if (b.isEmpty()) b = samples_.box();
  bounds_ = Eigen::AlignedBox3d(b.min().array() - samples_.spacing, b.max().array() + samples_.spacing);
  level_set_ = std::make_shared<LevelSetMesh>();
}

DensitySurface::DensitySurface(const reconstruct::Grid& grid, double mpu, double level, const DensitySurfaceOptions& o)
    : DensitySurface(
          [&] {
            ScalarGrid s = density_samples(grid, mpu);
            return gaussian_smoothed(s, resolve_smoothing(o.smoothing_m, s));
          }(),
          level, o.smoothing_m < 0 ? 1.5 * grid.voxel * mpu : o.smoothing_m, o.normalise) {}

struct DensitySurface::LevelSetMesh {
  std::once_flag built;
  std::unique_ptr<datasets::GroundTruthSurface> distance;
};

Eigen::Vector3d DensitySurface::project(const Eigen::Vector3d& x, double tolerance_m, int max_iterations) const {
  if (!x.allFinite()) throw NumericalError("surface projection: the point is not finite");
  LevelSetMesh& m = *level_set_;
  std::call_once(m.built, [&] {
    MeshOptions o;
    o.check = false;
    m.distance = std::make_unique<datasets::GroundTruthSurface>(extract_mesh(samples_, level_, true, o, this));
  });
  return newton_project(m.distance->closest_point(x), tolerance_m, max_iterations);
}

void DensitySurface::evaluate(const Eigen::Vector3d& x, double* v, Eigen::Vector3d* g, Eigen::Matrix3d* h) const {
  double rho;
  spline_.evaluate(x, v ? &rho : nullptr, g, h);
  const double inv = 1.0 / g_ref_;
  if (v) *v = (level_ - rho) * inv;
  if (g) *g *= -inv;
  if (h) *h *= -inv;
}

std::string DensitySurface::description() const {
  char buf[256];
  std::snprintf(buf, sizeof buf, "density grid %dx%dx%d (voxel %.3g mm) at level %.6g, smoothing %.3g mm, g_ref %.4g",
                samples_.dims.x(), samples_.dims.y(), samples_.dims.z(), 1e3 * samples_.spacing, level_,
                1e3 * smoothing_m_, g_ref_);
  return buf;
}

}  // namespace pong::surface
