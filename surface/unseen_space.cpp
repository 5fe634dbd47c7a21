#include "surface/unseen_space.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include "datasets/core/error.h"
#include "surface/enclosed_voids.h"

namespace pong::surface {

namespace {

using Clock = std::chrono::steady_clock;
constexpr float kNoHit = std::numeric_limits<float>::infinity();

// The view's first-hit distances (along each ray, metres; kNoHit: the ray leaves the grid without
// crossing the level) at the centres of depth_stride x depth_stride pixel blocks.
struct FirstHits {
  int w = 0, h = 0, stride = 1;
  std::vector<float> t;  // metres; floats: a view's map stays small whatever the image size
  ViewFrame frame;  // for the projections
  double at(int a, int b) const { return t[size_t(b) * w + a]; }
};

Eigen::Vector3d ray_direction(const ViewCamera& v, double u, double px) {
  const Eigen::Vector3d d_cv((u - v.cx) / v.fx, (px - v.cy) / v.fy, 1.0);
  return (v.c2w_cv.topLeftCorner<3, 3>() * d_cv).normalized();
}

FirstHits first_hits(const ScalarGrid& f, double level, const ViewCamera& v, int stride) {
  FirstHits m;
  m.stride = stride;
  m.w = (v.width + stride - 1) / stride;
  m.h = (v.height + stride - 1) / stride;
  m.t.assign(size_t(m.w) * m.h, kNoHit);
  m.frame = frame_of(v);
  const Eigen::Vector3d& eye = m.frame.eye;
  const Eigen::AlignedBox3d box = f.box();
  const double step = 0.5 * f.spacing;  // as the level selection's silhouettes march
  tbb::parallel_for(tbb::blocked_range<size_t>(0, m.t.size()), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) {
      const int a = int(i % size_t(m.w)), b = int(i / size_t(m.w));
      const Eigen::Vector3d dir = ray_direction(v, (a + 0.5) * stride, (b + 0.5) * stride);
      double t0 = 0, t1 = 0;
      ray_box_interval(eye, dir, box, &t0, &t1);
      for (double t = t0; t <= t1; t += step)
        if (trilinear(f, eye + t * dir) > level) {
          m.t[i] = float(t);
          break;
        }
    }
  });
  return m;
}

}  // namespace

ViewFrame frame_of(const ViewCamera& v) {
  return {v.c2w_cv.topLeftCorner<3, 3>().transpose(), v.c2w_cv.block<3, 1>(0, 3)};
}

bool project(const ViewCamera& v, const ViewFrame& frame, const Eigen::Vector3d& x, double* u, double* w, double* z) {
  const Eigen::Vector3d c = frame.world_to_camera * (x - frame.eye);
  if (!(c.z() > 0)) return false;
  *u = v.fx * c.x() / c.z() + v.cx;
  *w = v.fy * c.y() / c.z() + v.cy;
  *z = c.z();
  return *u >= 0 && *u < v.width && *w >= 0 && *w < v.height;  // false for NaN too
}

void check_view(const ViewCamera& v, size_t i, const std::string& what) {
  if (v.width < 1 || v.height < 1 || !(v.fx > 0) || !(v.fy > 0) || !std::isfinite(v.cx) || !std::isfinite(v.cy) ||
      !v.c2w_cv.allFinite())
    throw InputError(what + ": view " + std::to_string(i) + ": needs a positive image size and focal lengths and a finite pose");
}

int depth_stride_of(const ViewCamera& v, const UnseenFillOptions& o) {
  int s = std::max(1, o.depth_stride);
  const auto blocks = [&](int st) { return int64_t((v.width + st - 1) / st) * ((v.height + st - 1) / st); };
  while (blocks(s) > std::max(1, o.max_depth_samples)) ++s;
  return s;
}

std::vector<ViewCamera> capture_views(const capture::Capture& cap) {
  std::vector<ViewCamera> views;
  for (const auto& f : cap.frames) {
    if (f.intrinsics.distorted()) continue;
    ViewCamera v;
    v.width = f.intrinsics.width, v.height = f.intrinsics.height;
    v.fx = f.intrinsics.fx, v.fy = f.intrinsics.fy, v.cx = f.intrinsics.cx, v.cy = f.intrinsics.cy;
    v.c2w_cv = f.c2w_cv();
    v.c2w_cv.block<3, 1>(0, 3) *= cap.metres_per_unit;
    views.push_back(v);
  }
  return views;
}

Json views_to_json(const std::vector<ViewCamera>& views) {
  Json a = Json::array();
  for (const auto& v : views) {
    Json m = Json::array();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) m.push_back(v.c2w_cv(r, c));
    a.push_back({{"size", {v.width, v.height}}, {"f", {v.fx, v.fy}}, {"c", {v.cx, v.cy}}, {"c2w_cv_3x4", m}});
  }
  return a;
}

std::vector<ViewCamera> views_from_json(const JsonReader& a) {
  std::vector<ViewCamera> views;
  const std::vector<JsonReader> items = a.items();
  for (size_t i = 0; i < items.size(); ++i) {
    const JsonReader& e = items[i];
    ViewCamera v;
    const std::vector<JsonReader> size = e.at("size").items();
    if (size.size() != 2) e.at("size").fail("expected [width, height]");
    const Eigen::VectorXd f = e.at("f").vector(2), c = e.at("c").vector(2);
    const Eigen::VectorXd m = e.at("c2w_cv_3x4").vector(12);
    v.width = int(size[0].integer()), v.height = int(size[1].integer());
    v.fx = f[0], v.fy = f[1], v.cx = c[0], v.cy = c[1];
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 4; ++k) v.c2w_cv(r, k) = m[r * 4 + k];
    try {
      check_view(v, i, "unseen-space fill");
    } catch (const InputError& err) {
      e.fail(err.what());
    }
    views.push_back(v);
  }
  return views;
}

Json UnseenFill::to_json() const {
  return {{"enabled", options.enabled},         {"depth_stride", options.depth_stride},
          {"max_depth_samples", options.max_depth_samples},
          {"margin_voxels", options.margin_voxels}, {"views", views},
          {"empty_points", empty_points},       {"unseen_points", unseen_points},
          {"filled_points", filled_points},     {"fill_value", fill_value},
          {"seconds", seconds}};
}

UnseenFill fill_unseen_space(ScalarGrid& f, double level, const std::vector<ViewCamera>& views,
                             const UnseenFillOptions& o) {
  const auto start = Clock::now();
  check_scalar_grid(f, "unseen-space fill");
  if (o.depth_stride < 1) throw InputError("unseen-space fill: depth stride must be >= 1, got " + std::to_string(o.depth_stride));
  if (o.max_depth_samples < 1)
    throw InputError("unseen-space fill: max depth samples must be >= 1, got " + std::to_string(o.max_depth_samples));
  if (!(o.margin_voxels >= 0) || !std::isfinite(o.margin_voxels))
    throw InputError("unseen-space fill: margin must be finite and >= 0 voxels");
  if (!std::isfinite(level)) throw InputError("unseen-space fill: the level must be finite");
  for (size_t i = 0; i < views.size(); ++i) check_view(views[i], i, "unseen-space fill");
  UnseenFill st;
  st.options = o;
  st.views = int(views.size());
  if (!o.enabled || views.empty()) return st;
  std::vector<FirstHits> hits;
  for (const auto& v : views) hits.push_back(first_hits(f, level, v, depth_stride_of(v, o)));
  const double margin = o.margin_voxels * f.spacing;
  // 0: solid, 1: seen empty (or outside every image: left alone), 2: empty and unseen.
  std::vector<uint8_t> state(f.values.size(), 0);
  tbb::parallel_for(tbb::blocked_range<int64_t>(0, f.num_points()), [&](const tbb::blocked_range<int64_t>& r) {
    for (int64_t p = r.begin(); p != r.end(); ++p) {
      if (f.values[size_t(p)] > level) continue;
      const int k = int(p % f.dims.z()), j = int((p / f.dims.z()) % f.dims.y()), i = int(p / (int64_t(f.dims.z()) * f.dims.y()));
      const Eigen::Vector3d x = f.position(i, j, k);
      bool covered = false, seen = false;
      for (size_t vi = 0; vi < views.size() && !seen; ++vi) {
        const ViewCamera& v = views[vi];
        const FirstHits& h = hits[vi];
        double u = 0, w = 0, z = 0;
        if (!project(v, h.frame, x, &u, &w, &z)) continue;
        covered = true;
        // The largest first hit of the 2 x 2 depth samples around the projection.
        const int fa = int(std::floor(u / h.stride - 0.5)), fb = int(std::floor(w / h.stride - 0.5));
        const int a0 = std::clamp(fa, 0, h.w - 1), a1 = std::clamp(fa + 1, 0, h.w - 1);
        const int b0 = std::clamp(fb, 0, h.h - 1), b1 = std::clamp(fb + 1, 0, h.h - 1);
        const double t = std::max({h.at(a0, b0), h.at(a1, b0), h.at(a0, b1), h.at(a1, b1)});
        seen = (x - h.frame.eye).norm() < t - margin;
      }
      state[size_t(p)] = covered && !seen ? 2 : 1;
    }
  });
  for (size_t p = 0; p < state.size(); ++p) {
    st.empty_points += state[p] != 0;
    st.unseen_points += state[p] == 2;
  }
  if (st.unseen_points > 0) {
    const std::optional<double> fill = solid_median(f.values, level);
    if (fill) {
      st.fill_value = *fill;
      for (size_t p = 0; p < state.size(); ++p)
        if (state[p] == 2) f.values[p] = st.fill_value, ++st.filled_points;
    }
  }
  st.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return st;
}

}  // namespace pong::surface
