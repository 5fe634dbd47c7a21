// Capture planning: where the wrist camera looks from.
//
// Viewpoints lie on rings of constant elevation on a sphere (or the upper hemisphere, above the
// table) centred on a target point in the world frame (the object's workspace centre); each camera
// looks at the target with the world +z axis as "up" in the image. Views are spread over the rings
// in proportion to each ring's circumference (cos elevation), and successive rings are staggered in
// azimuth so that no two rings line up. Angles in radians in the API, degrees only in options and
// files meant for people (suffix _deg).
//
// A plan is written as a pose list (plan.json):
//   {"format": "pong-plan", "version": 1, "target": [x,y,z], "radius_m": r,
//    "camera": {"w","h","fl_x","fl_y","cx","cy"},
//    "views": [{"name": "frame_0000", "ring": 0, "elevation_rad", "azimuth_rad",
//               "transform_matrix": 4x4 camera-to-world, OpenGL axes (as in transforms.json)}]}
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "capture/camera.h"

namespace pong::capture {

struct PlanOptions {
  Eigen::Vector3d target = Eigen::Vector3d(0, 0, 0.04);  // look-at point, world frame (m)
  double radius_m = 0.30;            // camera distance from the target; <= 0: automatic (see fit_radius)
  int views = 64;                    // total number of viewpoints
  // Ring elevations above the target's horizontal plane. Negative values look from below the
  // target (only with hemisphere = false; a table blocks them in a real capture).
  std::vector<double> elevations_deg = {10, 30, 50, 70};
  bool hemisphere = true;            // refuse elevations below 0 (cameras under the table)
  double azimuth_offset_deg = 0;     // azimuth of the first view of the first ring
  bool top_view = false;             // add one view straight down (counted in `views`)
  // Camera model shared by all views (pinhole, square pixels, principal point at the centre).
  int width = 256, height = 256;
  double vertical_fov_deg = 35.0;

  void check() const;  // throws InputError naming the option
};

struct PlannedView {
  std::string name;                  // frame_0000, ...
  int ring = 0;                      // index into elevations (-1 for the top view)
  double elevation_rad = 0, azimuth_rad = 0;
  Eigen::Matrix4d c2w_gl;            // camera-to-world, OpenGL axes
};

struct Plan {
  PlanOptions options;
  Intrinsics intrinsics;
  std::vector<PlannedView> views;
};

// Intrinsics of the plan's camera (pinhole from the vertical field of view).
Intrinsics plan_intrinsics(const PlanOptions& options);

// Camera-to-world (OpenGL axes) of a camera at `eye` looking at `target` with world `up` as image up.
// Throws NumericalError when the view direction is parallel to `up` (then `up` is replaced by the
// world +y axis, so a straight-down view is valid: this function only throws for eye == target).
Eigen::Matrix4d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                        const Eigen::Vector3d& up = Eigen::Vector3d::UnitZ());

// The plan; deterministic (no randomness).
Plan make_plan(const PlanOptions& options);

// The camera distance at which a sphere of `bounding_radius_m` around the target fills `fill`
// (0..1) of the smaller image side.
double fit_radius(double bounding_radius_m, const PlanOptions& options, double fill = 0.7);

void write_plan(const Plan& plan, const std::filesystem::path& path);  // atomic
Plan read_plan(const std::filesystem::path& path);                     // InputError names the field

}  // namespace pong::capture
