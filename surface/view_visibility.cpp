#include "surface/view_visibility.h"

#include <algorithm>
#include <string>

#include "capture/renderer.h"
#include "capture/transforms.h"
#include "datasets/core/error.h"
#include "surface/support_plane.h"

namespace pong::surface {

void VisibilityOptions::validate() const {
  if (!(tolerance_m >= 0) || !std::isfinite(tolerance_m))
    throw InputError("seen tolerance (--seen-tolerance): must be finite and >= 0 m, got " + std::to_string(tolerance_m));
  if (!(slack_pixels >= 0) || !std::isfinite(slack_pixels))
    throw InputError("seen slack_pixels: must be finite and >= 0, got " + std::to_string(slack_pixels));
  if (min_views < 1) throw InputError("seen views (--seen-views): must be >= 1, got " + std::to_string(min_views));
  if (std::isinf(table_z_m)) throw InputError("seen table_z_m: must be finite (or NaN for no table)");
}

ViewVisibility::ViewVisibility(const TriangleMesh& reference, std::vector<ViewCamera> views, const VisibilityOptions& options)
    : views_(std::move(views)), options_(options) {
  options_.validate();
  if (views_.empty()) throw InputError("visibility: no pinhole views to see the reference from");
  for (size_t i = 0; i < views_.size(); ++i) check_view(views_[i], i, "visibility");
  if (options_.min_views > static_cast<int>(views_.size()))
    throw InputError("seen views (--seen-views): " + std::to_string(options_.min_views) + " asked for, but there are only " +
                     std::to_string(views_.size()) + " views");
  if (reference.num_faces() == 0) throw InputError("visibility: the reference mesh has no triangles");
  // Depth only: one pixel-centre ray, no shadow rays, no table (views_seeing handles the table).
  capture::RenderOptions ro;
  ro.samples_per_pixel = 1;
  ro.shadows = false;
  ro.table = false;
  const capture::Renderer renderer(reference, ro);
  depth_.reserve(views_.size());
  for (size_t i = 0; i < views_.size(); ++i) {
    const ViewCamera& v = views_[i];
    capture::Intrinsics k;
    k.width = v.width, k.height = v.height, k.fx = v.fx, k.fy = v.fy, k.cx = v.cx, k.cy = v.cy;
    frames_.push_back(frame_of(v));
    // With a table, a view from under it sees nothing (and needs no depth map).
    above_table_.push_back(!std::isfinite(options_.table_z_m) || frames_.back().eye.z() > options_.table_z_m);
    depth_.push_back(above_table_.back() ? renderer.render(k, capture::gl_from_cv(v.c2w_cv), static_cast<int>(i)).depth
                                         : capture::ImageF{});
  }
}

int ViewVisibility::views_seeing(const Eigen::Vector3d& p, const Eigen::Vector3d& normal) const {
  if (std::isfinite(options_.table_z_m) && p.z() < options_.table_z_m - options_.tolerance_m) return 0;  // under the table
  int n = 0;
  for (size_t i = 0; i < views_.size(); ++i) {
    const ViewCamera& v = views_[i];
    if (!above_table_[i]) continue;
    if (!(normal.dot(frames_[i].eye - p) > 0)) continue;  // turned away from this view
    double u = 0, w = 0, z = 0;
    if (!project(v, frames_[i], p, &u, &w, &z)) continue;
    const double d = depth_[i].at(static_cast<int>(u), static_cast<int>(w));  // u, w in [0, size): the pixel
    const double tol = options_.tolerance_m + options_.slack_pixels * z / std::min(v.fx, v.fy);
    if (!(d > 0) || z <= d + tol) ++n;  // d = 0: the pixel's ray misses the mesh, nothing hides p
  }
  return n;
}

std::function<bool(const Eigen::Vector3d&, const Eigen::Vector3d&)> ViewVisibility::seen_test() const {
  return [this](const Eigen::Vector3d& p, const Eigen::Vector3d& n) { return seen(p, n); };
}

ViewVisibility capture_visibility(const TriangleMesh& reference, const std::string& capture_dir, VisibilityOptions options) {
  std::vector<ViewCamera> views = capture_views(capture::read_capture(capture_dir));
  if (views.empty()) throw InputError(capture_dir + ": no undistorted (pinhole) frames to judge visibility from");
  if (std::isnan(options.table_z_m))
    if (const std::optional<double> z = capture_support_z(capture_dir)) options.table_z_m = *z;
  return ViewVisibility(reference, std::move(views), options);
}

}  // namespace pong::surface
