// Small captures generated on the fly for the capture I/O tests (no data files are stored): each
// fixture writes tiny images with pong::capture::write_image_atomic and a transforms.json whose
// field set follows a real exporter (nerfstudio ns-process-data, instant-ngp colmap2nerf, Blender
// NeRF-synthetic), with numbers of our own.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <string>
#include <vector>

#include "datasets/core/json_io.h"

namespace pong::capture::testing {

namespace fs = std::filesystem;

// A fresh, empty folder under the system temp folder, unique to this process and `name`.
fs::path fresh_dir(const std::string& name);

void write_text(const fs::path& path, const std::string& text);
// A w x h image with `channels` (1, 3, 4) and a pattern that differs per `seed`; PNG or JPEG by extension.
void write_test_image(const fs::path& path, int w, int h, int channels, int seed = 0);
void write_test_depth(const fs::path& path, int w, int h, int channels = 1, bool sixteen_bit = true);

// Camera-to-world (OpenGL axes) of a camera at `eye` looking at `target`, world +z up.
Eigen::Matrix4d look_at_gl(const Eigen::Vector3d& eye, const Eigen::Vector3d& target);
// n cameras on a ring of radius r at height z around the origin, looking at the origin.
std::vector<Eigen::Matrix4d> ring_poses(int n, double r = 1.0, double z = 0.5);

Json matrix_json(const Eigen::Matrix4d& m);

// A nerfstudio-style capture (camera_model OPENCV, k1 k2 p1 p2, applied_transform, masks, depth,
// one frame with its own intrinsics) with `n` frames of w x h; returns the folder.
fs::path make_nerfstudio_capture(const std::string& name, int n = 10, int w = 32, int h = 24);
// The same with pong_metres_per_unit and depth_unit_scale_factor set, so that a check finds nothing.
fs::path make_clean_capture(const std::string& name, int n = 12);
// The JSON of make_nerfstudio_capture (so tests can break one field and rewrite it).
Json nerfstudio_json(int n, int w, int h);

// Runs a shell command; returns its exit status and fills `output` with stdout + stderr.
int run_command(const std::string& command, std::string* output);

}  // namespace pong::capture::testing
