#include "surface/enclosed_voids.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <deque>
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

// Points of `m` connected (6-neighbours) to the grid border through `m`.
Mask reachable_from_border(const Eigen::Vector3i& n, const Mask& m) {
  Mask seen(m.size(), 0);
  std::deque<Eigen::Vector3i> queue;
  auto idx = [&](const Eigen::Vector3i& p) { return (int64_t(p.x()) * n.y() + p.y()) * n.z() + p.z(); };
  auto push = [&](const Eigen::Vector3i& p) {
    const int64_t i = idx(p);
    if (m[i] && !seen[i]) {
      seen[i] = 1;
      queue.push_back(p);
    }
  };
  for (int i = 0; i < n.x(); ++i)
    for (int j = 0; j < n.y(); ++j)
      for (int k = 0; k < n.z(); ++k)
        if (i == 0 || j == 0 || k == 0 || i == n.x() - 1 || j == n.y() - 1 || k == n.z() - 1) push({i, j, k});
  while (!queue.empty()) {
    const Eigen::Vector3i p = queue.front();
    queue.pop_front();
    for (int a = 0; a < 3; ++a)
      for (int s : {-1, 1}) {
        Eigen::Vector3i q = p;
        q[a] += s;
        if (q[a] >= 0 && q[a] < n[a]) push(q);
      }
  }
  return seen;
}

}  // namespace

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
  // The fill value: the median of the solid's values, a typical inside value (the maximum would
  // put a steep step into the spline where a filled void meets the outside: ringing, bad normals).
  std::vector<double> solid;
  for (size_t i = 0; i < empty.size(); ++i)
    if (!empty[i]) solid.push_back(d.values[i]);
  if (solid.empty()) return st;  // nothing solid: nothing encloses anything
  std::nth_element(solid.begin(), solid.begin() + long(solid.size() / 2), solid.end());
  st.fill_value = solid[solid.size() / 2];
  for (size_t i = 0; i < empty.size(); ++i)
    if (empty[i] && !outside[i]) {
      d.values[i] = st.fill_value;
      ++st.filled_points;
    }
  return st;
}

}  // namespace pong::surface
