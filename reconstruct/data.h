// Training and held-out views of a capture, decoded and checked for what would make a fit
// meaningless (too few views, all-black or saturated images, masks that do not match).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "capture/camera.h"

namespace pong::reconstruct {

namespace fs = std::filesystem;

struct View {
  int frame = -1;                       // index into Capture::frames
  fs::path image_path;
  int width = 0, height = 0;
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  Eigen::Matrix4d c2w_gl = Eigen::Matrix4d::Identity();
  // Target colour, sRGB in [0, 1], height * width * 3. With masks the image is composited over the
  // background colour (object pixels kept, the rest replaced), which is what the field must render.
  std::vector<float> rgb;
  std::vector<float> mask;              // height * width, 1 object / 0 background; empty without masks
  // Held-out views of synthetic captures: ground-truth depth along the optical axis (world units,
  // 0 = no hit), height * width; empty when the capture has no depth maps. From the frame's
  // pong_true_depth_file_path when it has one (a synthetic capture with depth noise), else its
  // depth_file_path.
  std::vector<float> depth;
  // Training views, with LoadOptions::train_depth: the frame's depth_file_path map (what the depth
  // camera gives; never the exact map of pong_true_depth_file_path), along the optical axis, world
  // units, 0 = invalid; height * width, empty when the frame has none.
  std::vector<float> sensor_depth;
};

struct LoadOptions {
  int holdout_every = 8;                // frames i with i % holdout_every == 0 are held out; 0 = none
  int min_train_views = 8;              // fewer training views than this is refused
  bool use_masks = true;                // use the capture's masks when it has them
  Eigen::Vector3d background = Eigen::Vector3d::Ones();  // compositing colour with masks (sRGB)
  bool load_test = true;                // decode the held-out images too
  bool load_train = true;
  bool train_depth = false;             // decode the training views' depth maps (depth supervision)
};

struct Dataset {
  std::vector<View> train, test;
  bool has_masks = false;
  int train_depth_views = 0;            // training views with a sensor_depth map
  Eigen::Vector3d background = Eigen::Vector3d::Ones();
  double metres_per_unit = 1;
  std::optional<Eigen::AlignedBox3d> workspace;
  fs::path capture_root;
};

// Whether frame i is held out under `holdout_every` (the one rule fit and eval share).
inline bool is_held_out(int frame, int holdout_every) { return holdout_every > 0 && frame % holdout_every == 0; }

// Decodes the capture's images (and masks). Throws InputError naming the file and frame for: too
// few training views, a distorted camera model (undistort first), an all-black or saturated image,
// some frames with masks and others without, a mask whose size differs from its image, an empty
// mask, a training depth map (with train_depth) whose size differs from its image; IoError for
// unreadable files.
Dataset load_dataset(const capture::Capture& capture, const LoadOptions& options);

// Number of rays (pixels) in a set of views.
int64_t count_pixels(const std::vector<View>& views);

}  // namespace pong::reconstruct
