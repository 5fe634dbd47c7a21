// Cameras and captures: the data the capture stage hands to reconstruction.
//
// Frames and axes (the nerfstudio / instant-ngp `transforms.json` convention):
//  - `c2w_gl` is camera-to-world with OpenGL camera axes: +x right, +y up, the camera looks down -z.
//  - OpenCV camera axes (+x right, +y down, looking down +z) are `c2w_cv = c2w_gl * diag(1, -1, -1, 1)`.
//  - Pixel (u, v) has its origin at the top-left corner of the image; the centre of the top-left
//    pixel is (0.5, 0.5). A point p_C in OpenCV camera axes projects to u = fx x/z + cx, v = fy y/z + cy.
//  - World units are the capture's own; `metres_per_unit` says how they relate to metres (1 for
//    synthetic captures and robot-posed captures, whose world frame is the robot base / object frame).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "datasets/core/json_io.h"

namespace pong::capture {

namespace fs = std::filesystem;

enum class CameraModel { kPinhole, kOpenCV, kOpenCVFisheye };

struct Intrinsics {
  int width = 0, height = 0;       // pixels
  double fx = 0, fy = 0;           // pixels
  double cx = 0, cy = 0;           // pixels
  CameraModel model = CameraModel::kPinhole;
  // OpenCV: k1 k2 p1 p2 k3 (k4 unused); OPENCV_FISHEYE: k1 k2 k3 k4.
  double k1 = 0, k2 = 0, k3 = 0, k4 = 0, p1 = 0, p2 = 0;

  bool distorted() const { return k1 != 0 || k2 != 0 || k3 != 0 || k4 != 0 || p1 != 0 || p2 != 0; }
  Eigen::Matrix3d K() const {
    Eigen::Matrix3d k;
    k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
    return k;
  }
  bool operator==(const Intrinsics&) const = default;
};

struct Frame {
  std::string file_path;            // as written in transforms.json (may lack an extension: Blender)
  fs::path image_path;              // resolved on disk (absolute, or relative to the working folder)
  Intrinsics intrinsics;            // this frame's (the capture's shared ones unless overridden)
  Eigen::Matrix4d c2w_gl = Eigen::Matrix4d::Identity();  // camera-to-world, OpenGL axes
  std::optional<fs::path> mask_path;    // 8-bit, nonzero = object
  std::optional<fs::path> depth_path;   // 16-bit PNG, depth along the optical axis x depth_unit_scale
                                        // (nerfstudio's depth_file_path: what the depth camera gives;
                                        // in synthetic captures with depth noise, the noisy map)
  std::optional<fs::path> true_depth_path;  // pong_true_depth_file_path: exact depth, same encoding;
                                            // synthetic captures with depth noise only (evaluation)
  std::optional<fs::path> normal_path;  // 8-bit RGB, world-frame normal n mapped to (n + 1) / 2
  bool mask_in_alpha = false;           // the image is RGBA and its alpha is the object mask (Blender)
  std::string split;                    // "train", "val", "test" or empty (no split recorded)
  Json extra = Json::object();          // fields we do not interpret, kept when re-writing

  Eigen::Matrix4d c2w_cv() const {
    Eigen::Matrix4d flip = Eigen::Vector4d(1, -1, -1, 1).asDiagonal();
    return c2w_gl * flip;
  }
  Eigen::Vector3d camera_centre() const { return c2w_gl.block<3, 1>(0, 3); }
};

struct Capture {
  fs::path root;                        // folder holding transforms.json; file paths are relative to it
  std::string layout = "nerfstudio";    // as read: "nerfstudio", "instant-ngp", "blender"
  std::vector<Frame> frames;
  double metres_per_unit = 1.0;         // world units -> metres (pong_metres_per_unit in the file)
  double depth_unit_scale = 1e-4;       // metres (world units) per depth-PNG count (nerfstudio's
                                        // depth_unit_scale_factor; ours is 0.1 mm)
  std::optional<Eigen::AlignedBox3d> workspace;  // region of interest (world units), if known
  Json extra = Json::object();          // top-level fields we do not interpret (aabb_scale, ...)
};

// Converts between camera axes conventions (see the top of this file).
inline Eigen::Matrix4d gl_from_cv(const Eigen::Matrix4d& c2w_cv) {
  Eigen::Matrix4d flip = Eigen::Vector4d(1, -1, -1, 1).asDiagonal();
  return c2w_cv * flip;
}

// OpenGL-axes camera-to-world -> OpenCV axes (the flip is its own inverse).
inline Eigen::Matrix4d cv_from_gl(const Eigen::Matrix4d& c2w_gl) { return gl_from_cv(c2w_gl); }

}  // namespace pong::capture
