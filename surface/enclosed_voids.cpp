#include "surface/enclosed_voids.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "datasets/core/error.h"

namespace pong::surface {
namespace {

using Mask = std::vector<uint8_t>;

// Separable box filter of a 0/1 mask, side 2r + 1 along `axis`: erosion (min) or dilation (max).
// Points beyond the border count as `outside_value` (1 for the empty set: the border is open).
void box_pass(const Eigen::Vector3i& n, Mask& m, int axis, int r, bool erode, uint8_t outside_value) {
  const int len = n[axis];
  const int64_t stride = axis == 2 ? 1 : axis == 1 ? n.z() : int64_t(n.y()) * n.z();
  const int a1 = axis == 0 ? 1 : 0, a2 = axis == 2 ? 1 : 2;
  tbb::parallel_for(tbb::blocked_range<int>(0, n[a1]), [&](const tbb::blocked_range<int>& rr) {
    std::vector<uint8_t> line(len), out(len);
    // A running count of ones in the window: O(1) per point whatever r.
    for (int p = rr.begin(); p != rr.end(); ++p)
      for (int q = 0; q < n[a2]; ++q) {
        Eigen::Vector3i start = Eigen::Vector3i::Zero();
        start[a1] = p;
        start[a2] = q;
        const int64_t base = (int64_t(start.x()) * n.y() + start.y()) * n.z() + start.z();
        for (int i = 0; i < len; ++i) line[i] = m[base + i * stride];
        auto at = [&](int i) { return i < 0 || i >= len ? outside_value : line[i]; };
        int ones = 0;
        for (int i = -r; i <= r; ++i) ones += at(i);
        for (int i = 0; i < len; ++i) {
          out[i] = erode ? uint8_t(ones == 2 * r + 1) : uint8_t(ones > 0);
          ones += at(i + r + 1) - at(i - r);
        }
        for (int i = 0; i < len; ++i) m[base + i * stride] = out[i];
      }
  });
}

void box_filter(const Eigen::Vector3i& n, Mask& m, int r, bool erode, uint8_t outside_value) {
  if (r == 0) return;
  for (int axis = 0; axis < 3; ++axis) box_pass(n, m, axis, r, erode, outside_value);
}

// Points of `m` connected (6-neighbours) to the grid border through `m`. Scanline flood fill along
// k (contiguous in memory): a seed grows to its whole run of unvisited points on its line, and the
// four neighbouring lines get one seed per run they share with it. The result is a set (the same
// for any visiting order); each point is read a bounded number of times, ~10x faster than a
// per-point queue at 256^3.
Mask reachable_from_border(const Eigen::Vector3i& n, const Mask& m) {
  Mask seen(m.size(), 0);
  const int nx = n.x(), ny = n.y(), nz = n.z();
  auto line = [&](int i, int j) { return (int64_t(i) * ny + j) * nz; };
  struct Seed {
    int i, j, k;
  };
  std::vector<Seed> stack;
  auto open = [&](int64_t base, int k) { return m[base + k] && !seen[base + k]; };
  // One seed per run of open points of line (i, j) within [k0, k1].
  auto seed_runs = [&](int i, int j, int k0, int k1) {
    const int64_t base = line(i, j);
    for (int k = k0; k <= k1; ++k)
      if (open(base, k) && (k == k0 || !open(base, k - 1))) stack.push_back({i, j, k});
  };
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j) {
      if (i == 0 || j == 0 || i == nx - 1 || j == ny - 1) {
        seed_runs(i, j, 0, nz - 1);  // a border line: every point is on the border
      } else {
        seed_runs(i, j, 0, 0);
        seed_runs(i, j, nz - 1, nz - 1);
      }
    }
  while (!stack.empty()) {
    const Seed s = stack.back();
    stack.pop_back();
    const int64_t base = line(s.i, s.j);
    if (!open(base, s.k)) continue;
    int k0 = s.k, k1 = s.k;
    while (k0 > 0 && open(base, k0 - 1)) --k0;
    while (k1 < nz - 1 && open(base, k1 + 1)) ++k1;
    for (int k = k0; k <= k1; ++k) seen[base + k] = 1;
    if (s.i > 0) seed_runs(s.i - 1, s.j, k0, k1);
    if (s.i < nx - 1) seed_runs(s.i + 1, s.j, k0, k1);
    if (s.j > 0) seed_runs(s.i, s.j - 1, k0, k1);
    if (s.j < ny - 1) seed_runs(s.i, s.j + 1, k0, k1);
  }
  return seen;
}

}  // namespace

std::optional<double> solid_median(const std::vector<double>& values, double level) {
  std::vector<double> solid;
  for (double v : values)
    if (v > level) solid.push_back(v);
  if (solid.empty()) return std::nullopt;
  std::nth_element(solid.begin(), solid.begin() + long(solid.size() / 2), solid.end());
  return solid[solid.size() / 2];
}

VoidFilling fill_enclosed_voids(ScalarGrid& d, double level, int radius) {
  check_scalar_grid(d, "void filling");
  if (radius < 0) throw InputError("void filling: radius must be >= 0 voxels, got " + std::to_string(radius));
  VoidFilling st;
  st.radius_voxels = radius;
  const Eigen::Vector3i n = d.dims;
  Mask empty(d.values.size());
  for (size_t i = 0; i < empty.size(); ++i) empty[i] = d.values[i] <= level;
  st.empty_points = std::count(empty.begin(), empty.end(), uint8_t(1));
  Mask outside = empty;
  box_filter(n, outside, radius, true, 1);  // where a ball of radius R fits (the border is open)
  outside = reachable_from_border(n, outside);
  box_filter(n, outside, radius, false, 0);  // the space that ball sweeps
  const std::optional<double> fill = solid_median(d.values, level);
  if (!fill) return st;  // nothing solid: nothing encloses anything
  st.fill_value = *fill;
  for (size_t i = 0; i < empty.size(); ++i)
    if (empty[i] && !outside[i]) {
      d.values[i] = st.fill_value;
      ++st.filled_points;
    }
  return st;
}

void CavityFillOptions::validate() const {
  auto in_range = [](const char* name, auto v) {  // auto: ints print as ints
    if (!std::isfinite(v) || v < 0 || v > 16)
      throw InputError(std::string("cavity filling: ") + name + " must be in [0, 16], got " + std::to_string(v));
  };
  in_range("guide_sigma_voxels", guide_sigma_voxels);
  in_range("guide_opening_voxels", guide_opening_voxels);
  in_range("margin_voxels", margin_voxels);
  in_range("table_margin_voxels", table_margin_voxels);
}

Json CavityFillOptions::to_json() const {
  return {{"enabled", enabled}, {"guide_sigma_voxels", guide_sigma_voxels}, {"guide_opening_voxels", guide_opening_voxels},
          {"margin_voxels", margin_voxels},
          {"table_margin_voxels", table_margin_voxels}};
}

CavityFillOptions cavity_fill_from_json(const JsonReader& j, const CavityFillOptions& defaults) {
  CavityFillOptions o = defaults;
  const Json known = CavityFillOptions{}.to_json();  // the option keys, in one place
  for (const std::string& k : j.keys())
    if (!known.contains(k))
      j.at(k).fail("unknown cavity filling option (enabled, guide_sigma_voxels, guide_opening_voxels, margin_voxels, "
                   "table_margin_voxels)");
  if (auto v = j.find("enabled")) o.enabled = v->boolean();
  if (auto v = j.find("guide_sigma_voxels")) o.guide_sigma_voxels = v->number();
  if (auto v = j.find("guide_opening_voxels")) o.guide_opening_voxels = int(v->integer());
  if (auto v = j.find("margin_voxels")) o.margin_voxels = int(v->integer());
  if (auto v = j.find("table_margin_voxels")) o.table_margin_voxels = int(v->integer());
  try {
    o.validate();
  } catch (const InputError& e) {
    j.fail(e.what());
  }
  return o;
}

Json CavityFilling::to_json() const {
  Json j = options.to_json();
  if (!options.enabled) return j;
  j.update({{"table_z_m", table_z_m ? Json(*table_z_m) : Json(nullptr)}, {"guide_extra_sigma_m", guide_extra_sigma_m},
            {"empty_points", empty_points}, {"guide_outside_points", guide_outside_points},
            {"filled_points", filled_points}, {"filled_table_points", filled_table_points},
            {"fill_value", fill_value}, {"seconds", seconds}});
  return j;
}

CavityFilling fill_cavities_guided(ScalarGrid& d, double level, double density_sigma_m, const CavityFillOptions& o,
                                   std::optional<double> table_z_m) {
  const auto t0 = std::chrono::steady_clock::now();
  o.validate();
  check_scalar_grid(d, "cavity filling");
  if (!std::isfinite(level)) throw InputError("cavity filling: the level is not finite");
  if (table_z_m && !std::isfinite(*table_z_m)) throw InputError("cavity filling: the support plane height is not finite");
  CavityFilling st;
  st.options = o;
  st.table_z_m = table_z_m;
  if (!o.enabled) return st;
  const Eigen::Vector3i n = d.dims;
  // The slab above the table: grid layers k < k_open are closed (neither outside nor a path to it).
  int k_table = 0, k_open = 0;
  if (table_z_m) {
    k_table = std::clamp(int(std::ceil((*table_z_m - d.origin.z()) / d.spacing - 1e-9)), 0, n.z());
    k_open = std::clamp(k_table + o.table_margin_voxels, 0, n.z());
  }
  // The guide: the same density smoothed further (Gaussians compose: variances add).
  const double guide_sigma_m = o.guide_sigma_voxels * d.spacing, base = std::max(0.0, density_sigma_m);
  st.guide_extra_sigma_m = std::sqrt(std::max(0.0, guide_sigma_m * guide_sigma_m - base * base));
  Mask outside(d.values.size());
  {
    const ScalarGrid guide = st.guide_extra_sigma_m > 0 ? gaussian_smoothed(d, st.guide_extra_sigma_m) : ScalarGrid{};
    const std::vector<double>& gv = st.guide_extra_sigma_m > 0 ? guide.values : d.values;
    for (size_t i = 0; i < outside.size(); ++i) outside[i] = gv[i] <= level && int(i % n.z()) >= k_open;
  }
  // The opening (R > 0): where the cube fits (the grid border is open, the slab is not), then what it
  // sweeps, plus the margin.
  box_filter(n, outside, o.guide_opening_voxels, true, 1);
  outside = reachable_from_border(n, outside);
  st.guide_outside_points = std::count(outside.begin(), outside.end(), uint8_t(1));
  box_filter(n, outside, o.guide_opening_voxels + o.margin_voxels, false, 0);
  for (double v : d.values) st.empty_points += v <= level;
  const std::optional<double> fill = solid_median(d.values, level);
  if (!fill) return st;  // nothing solid: nothing encloses anything
  st.fill_value = *fill;
  for (int i = 0; i < n.x(); ++i)
    for (int j = 0; j < n.y(); ++j) {
      const int64_t base_index = d.index(i, j, 0);
      bool reaches_slab = false;  // the column's first point above the slab was filled
      for (int k = k_open; k < n.z(); ++k)
        if (d.values[base_index + k] <= level && !outside[base_index + k]) {
          d.values[base_index + k] = st.fill_value;
          ++st.filled_points;
          reaches_slab = reaches_slab || k == k_open;
        }
      // The slab: filled down to the table where the cavity above it reaches it.
      if (!reaches_slab) continue;
      for (int k = k_open - 1; k >= k_table; --k)
        if (d.values[base_index + k] <= level) {
          d.values[base_index + k] = st.fill_value;
          ++st.filled_points;
          ++st.filled_table_points;
        }
    }
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return st;
}

}  // namespace pong::surface
