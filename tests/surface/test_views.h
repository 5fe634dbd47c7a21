// Test cameras for the surface stage's view-based code (unseen_space.h, view_visibility.h): 64 x 64
// pinhole views, 40 deg field of view, in metres.
#pragma once

#include <cmath>
#include <vector>

#include "capture/camera.h"
#include "capture/plan.h"
#include "surface/unseen_space.h"

namespace pong::surface::test_views {

// A view from `eye` looking at `target` (look_at's image up is +y when looking straight down).
inline ViewCamera view_from(const Eigen::Vector3d& eye, const Eigen::Vector3d& target = Eigen::Vector3d::Zero()) {
  ViewCamera v;
  v.width = v.height = 64;
  v.fx = v.fy = 32 / std::tan(20 * M_PI / 180);
  v.cx = v.cy = 32;
  v.c2w_cv = capture::cv_from_gl(capture::look_at(eye, target));
  return v;
}

// n views on a ring at `elevation_deg`, 0.3 m from `target`, looking at it.
inline std::vector<ViewCamera> ring(int n, double elevation_deg, const Eigen::Vector3d& target = Eigen::Vector3d::Zero()) {
  std::vector<ViewCamera> vs;
  const double el = elevation_deg * M_PI / 180;
  for (int i = 0; i < n; ++i) {
    const double az = 2 * M_PI * (i + 0.5) / n;
    vs.push_back(view_from(target + 0.3 * Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)), target));
  }
  return vs;
}

}  // namespace pong::surface::test_views
