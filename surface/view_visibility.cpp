#include "surface/view_visibility.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "capture/renderer.h"
#include "capture/transforms.h"
#include "datasets/core/error.h"

namespace pong::surface {

void VisibilityOptions::validate() const {
  if (!(tolerance_m >= 0) || !std::isfinite(tolerance_m))
    throw InputError("visibility tolerance_m: must be finite and >= 0, got " + std::to_string(tolerance_m));
  if (!(slack_pixels >= 0) || !std::isfinite(slack_pixels))
    throw InputError("visibility slack_pixels: must be finite and >= 0, got " + std::to_string(slack_pixels));
  if (min_views < 1) throw InputError("visibility min_views: must be >= 1, got " + std::to_string(min_views));
}

ViewVisibility::ViewVisibility(const TriangleMesh& reference, std::vector<ViewCamera> views, const VisibilityOptions& options)
    : views_(std::move(views)), options_(options) {
  options_.validate();
  if (views_.empty()) throw InputError("visibility: no pinhole views to see the reference from");
  if (reference.num_faces() == 0) throw InputError("visibility: the reference mesh has no triangles");
  // Depth only: one pixel-centre ray, no table, no shadow rays.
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
    depth_.push_back(renderer.render(k, capture::gl_from_cv(v.c2w_cv), static_cast<int>(i)).depth);
  }
}

int ViewVisibility::views_seeing(const Eigen::Vector3d& p, const Eigen::Vector3d& normal) const {
  int n = 0;
  for (size_t i = 0; i < views_.size(); ++i) {
    const ViewCamera& v = views_[i];
    const Eigen::Vector3d eye = v.c2w_cv.block<3, 1>(0, 3);
    if (!(normal.dot(eye - p) > 0)) continue;  // turned away from this view
    // OpenCV camera axes: x right, y down, z forward (the depth maps' axis).
    const Eigen::Vector3d pc = v.c2w_cv.block<3, 3>(0, 0).transpose() * (p - eye);
    if (!(pc.z() > 0)) continue;
    const double u = v.fx * pc.x() / pc.z() + v.cx, w = v.fy * pc.y() / pc.z() + v.cy;
    const int x = static_cast<int>(std::floor(u)), y = static_cast<int>(std::floor(w));
    if (x < 0 || y < 0 || x >= v.width || y >= v.height) continue;
    const double d = depth_[i].at(x, y);
    const double tol = options_.tolerance_m + options_.slack_pixels * pc.z() / std::min(v.fx, v.fy);
    if (!(d > 0) || pc.z() <= d + tol) ++n;  // d = 0: the pixel's ray misses the mesh, nothing hides p
  }
  return n;
}

ViewVisibility capture_visibility(const TriangleMesh& reference, const std::string& capture_dir, const VisibilityOptions& options) {
  std::vector<ViewCamera> views = capture_views(capture::read_capture(capture_dir));
  if (views.empty()) throw InputError(capture_dir + ": no undistorted (pinhole) frames to judge visibility from");
  return ViewVisibility(reference, std::move(views), options);
}

}  // namespace pong::surface
