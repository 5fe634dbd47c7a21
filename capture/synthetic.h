// Synthetic captures: a dataset object rendered from planned viewpoints, written as a capture
// folder that reads like a real one (plus ground truth a real capture lacks):
//
//   <out>/transforms.json        nerfstudio layout; poses are the (optionally noisy) "measured" ones
//   <out>/images/frame_0000.png  sRGB colour
//   <out>/masks/frame_0000.png   object mask (255 = object)
//   <out>/depth/frame_0000.png   16-bit depth along the optical axis, count x depth_unit_scale_factor m
//                                (exact; with depth noise: pong_true_depth_file_path, for evaluation)
//   <out>/sensor_depth/frame_0000.png  with depth noise only: the simulated depth camera's map (same
//                                encoding, 0 = invalid), the frames' depth_file_path (DepthNoise below)
//   <out>/normals/frame_0000.png world-frame normals as (n + 1) / 2 in 8-bit RGB
//   <out>/plan.json              the viewpoint plan (capture/plan.h)
//   <out>/synthetic.json         object, options, seed, timings; true poses when pose noise is on
//
// The world frame is the object frame (z up, the table is the plane z = 0). The whole folder is
// written through a StagingDir: a failure leaves an earlier <out> untouched.
#pragma once

#include <filesystem>

#include "capture/camera.h"
#include "capture/plan.h"
#include "capture/renderer.h"
#include "datasets/object.h"

namespace pong::capture {

// A stereo depth camera's errors (the PONG rig's wrist camera is a ZED 2i, robot.md), applied to the
// exact depth z of each pixel; seeded and deterministic (keyed by seed, view and pixel):
//  - Gaussian noise, sigma(z) = sigma_ref_m (z / ref_depth_m)^2: stereo depth is z = f b / disparity,
//    so a disparity error sigma_d gives sigma_z = z^2 sigma_d / (f b). The ZED 2i (b = 0.12 m,
//    f ~ 530 px at HD720) gives 0.14 mm at 0.3 m for sigma_d = 0.1 px (a well-textured match) and
//    0.7 mm for 0.5 px; the default 1 mm at 0.3 m (its minimum range) is the weakly textured end,
//    which is what the one-colour faces are (the datasheet's "< 1% up to 3 m" scales to 0.3 mm).
//  - invalid (0) pixels within edge_px pixels of a depth discontinuity (a neighbour with no hit, or
//    whose depth differs by more than jump_m): stereo matching fails at occlusion boundaries;
//  - a random dropout fraction of the remaining pixels set to 0 (specular or unmatched spots).
struct DepthNoise {
  bool enabled = false;
  double sigma_ref_m = 1e-3;
  double ref_depth_m = 0.3;
  int edge_px = 1;
  double jump_m = 0.01;
  double dropout = 0.01;

  void check() const;  // InputError naming the field
};

// The sensor map of view `view` from its exact depth (metres, 0 = no hit), as DepthNoise says.
ImageF noisy_depth(const ImageF& exact, const DepthNoise& noise, uint64_t seed, int view);

struct SyntheticOptions {
  PlanOptions plan;                 // views, rings, image size, field of view
  bool auto_target = true;          // look at the centre of the object's bounding box
  bool auto_radius = true;          // choose plan.radius_m so the object fills `fill` of the image
  double fill = 0.75;
  RenderOptions render;             // lighting, table, samples, image noise (render.seed is set from seed)
  // Pose noise: the written transform_matrix is the true pose perturbed by a rotation of
  // N(0, rot_deg^2) about each axis and a translation of N(0, trans_m^2) along each axis.
  double pose_noise_rot_deg = 0.0;
  double pose_noise_trans_m = 0.0;
  bool write_depth = true, write_normals = true, write_masks = true;
  DepthNoise depth_noise;           // enabled: depth_file_path is the noisy sensor map (needs write_depth)
  uint64_t seed = 0;                // every random choice (image and pose noise) derives from it
  bool quiet = false;               // no progress output

  void check() const;
};

struct SyntheticSummary {
  fs::path folder;
  int views = 0;
  double render_seconds = 0, write_seconds = 0;
  Eigen::AlignedBox3d workspace;    // the object's bounding box, padded
};

// Options from a JSON object with the fields (all optional)
//   views, size [w, h], elevations_deg [...], fov_deg, top_view, fill, spp, table, shadows, depth,
//   normals, image_noise, pose_noise_rot_deg, pose_noise_trans_m, depth_noise (bool),
//   depth_noise_sigma_m, depth_noise_ref_m, depth_noise_edge_px, depth_noise_jump_m, depth_noise_dropout
// on top of `defaults`. Unknown fields are refused (InputError naming the field) except `allowed`.
SyntheticOptions synthetic_options_from_json(const JsonReader& r, const SyntheticOptions& defaults = {},
                                             const std::vector<std::string>& allowed = {});

// The plan actually used for `object` (auto target and radius resolved).
Plan synthetic_plan(const datasets::Object& object, const SyntheticOptions& options);

// Renders and writes the capture. Throws InputError for bad options, IoError if it cannot write.
SyntheticSummary render_synthetic_capture(const datasets::Object& object, const SyntheticOptions& options,
                                          const fs::path& out_folder);

}  // namespace pong::capture
