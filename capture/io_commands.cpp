// `pong capture check | info | undistort`: thin wrappers over capture/check.h, transforms.h and
// undistort.h. Errors derived from pong::Error reach tools/pong_main.cpp, which prints them as one
// line with the exit code of their kind.
#include <algorithm>
#include <cstdio>
#include <map>
#include <memory>
#include <string>

#include "capture/check.h"
#include "capture/commands.h"
#include "capture/transforms.h"
#include "capture/undistort.h"
#include "datasets/core/error.h"

namespace pong::capture {
namespace {

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string vec3(const Eigen::Vector3d& v) { return "[" + num(v.x()) + ", " + num(v.y()) + ", " + num(v.z()) + "]"; }

std::string describe(const Intrinsics& k) {
  std::string s = std::to_string(k.width) + "x" + std::to_string(k.height) + ", fl_x " + num(k.fx) + ", fl_y " +
                  num(k.fy) + ", cx " + num(k.cx) + ", cy " + num(k.cy) + ", " + camera_model_name(k.model);
  if (k.distorted()) {
    s += " (";
    if (k.model == CameraModel::kOpenCVFisheye)
      s += "k1 " + num(k.k1) + ", k2 " + num(k.k2) + ", k3 " + num(k.k3) + ", k4 " + num(k.k4);
    else
      s += "k1 " + num(k.k1) + ", k2 " + num(k.k2) + ", k3 " + num(k.k3) + ", p1 " + num(k.p1) + ", p2 " + num(k.p2);
    s += ")";
  } else {
    s += ", no distortion";
  }
  return s;
}

void add_check(CLI::App& group) {
  struct Args {
    std::string capture;
    CheckOptions options;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = group.add_subcommand(
      "check",
      "Inspect a capture and report every problem: missing or unreadable images, sizes that differ from the "
      "intrinsics, NaN or non-rigid transforms, missing intrinsics, empty or duplicate frames, bad masks and depth "
      "maps. One line per problem, then a summary; exit code 0 without errors, 2 with errors.");
  cmd->add_option("capture", args->capture, "Capture folder or transforms.json (Blender split folders too)")->required();
  cmd->add_option("--min-frames", args->options.min_frames, "Warn below this many (training) frames")
      ->capture_default_str();
  cmd->add_option("--rigid-tolerance", args->options.rigid_tolerance,
                  "Largest |R^T R - I| accepted for a transform_matrix rotation")
      ->capture_default_str();
  cmd->callback([args] {
    const CheckReport report = check_capture(args->capture, args->options);
    for (const auto& p : report.problems) std::printf("%s\n", CheckReport::format(p).c_str());
    std::printf("%s\n", report.summary().c_str());
    std::fflush(stdout);
    if (!report.ok()) throw CLI::RuntimeError(2);  // exit code 2, nothing more printed
  });
}

void add_info(CLI::App& group) {
  auto path = std::make_shared<std::string>();
  auto* cmd = group.add_subcommand(
      "info",
      "Describe a capture: layout, frames, image sizes, intrinsics and distortion, world scale, splits, workspace. "
      "Reads the JSON only (run `pong capture check` to inspect the images).");
  cmd->add_option("capture", *path, "Capture folder or transforms.json")->required();
  cmd->callback([path] {
    ReadOptions ro;
    ro.require_files = false;
    ReadReport rr;
    const Capture c = read_capture_lenient(*path, ro, &rr);
    for (const auto& p : rr.problems)
      if (p.severity == Severity::kError) {
        if (p.io) throw IoError(p.message);
        throw InputError(p.message);
      }
    std::printf("capture:     %s\n", (c.root.empty() ? std::string(".") : c.root.string()).c_str());
    std::string files;
    for (const auto& f : rr.json_files) files += (files.empty() ? "" : ", ") + f.filename().string();
    std::printf("files:       %s\n", files.c_str());
    std::printf("layout:      %s\n", c.layout.c_str());
    std::map<std::string, int> splits;
    for (const auto& f : c.frames) ++splits[f.split.empty() ? "(none)" : f.split];
    std::string split_text;
    for (const auto& [name, n] : splits) split_text += (split_text.empty() ? "" : ", ") + name + " " + std::to_string(n);
    if (splits.size() == 1 && splits.count("(none)"))
      std::printf("frames:      %zu (no split recorded)\n", c.frames.size());
    else
      std::printf("frames:      %zu (split: %s)\n", c.frames.size(), split_text.c_str());
    std::vector<std::pair<Intrinsics, int>> cams;
    for (const auto& f : c.frames) {
      auto it = std::find_if(cams.begin(), cams.end(), [&](const auto& e) { return e.first == f.intrinsics; });
      if (it == cams.end()) cams.push_back({f.intrinsics, 1});
      else ++it->second;
    }
    if (cams.size() == 1) {
      std::printf("intrinsics:  %s (all frames)\n", describe(cams.front().first).c_str());
    } else {
      std::printf("intrinsics:  %zu different (per frame)\n", cams.size());
      for (size_t i = 0; i < cams.size() && i < 8; ++i)
        std::printf("             %d frame(s): %s\n", cams[i].second, describe(cams[i].first).c_str());
      if (cams.size() > 8) std::printf("             ...\n");
    }
    int masks = 0, alpha = 0, depth = 0, normals = 0, distorted = 0;
    for (const auto& f : c.frames) {
      masks += f.mask_path.has_value();
      alpha += f.mask_in_alpha;
      depth += f.depth_path.has_value();
      normals += f.normal_path.has_value();
      distorted += f.intrinsics.distorted();
    }
    std::printf("distortion:  %d of %zu frames%s\n", distorted, c.frames.size(),
                distorted ? " (run `pong capture undistort`)" : "");
    std::printf("masks:       %d mask files, %d alpha masks\n", masks, alpha);
    std::printf("depth:       %d depth maps (%s per count), %d normal maps\n", depth, num(c.depth_unit_scale).c_str(),
                normals);
    std::printf("scale:       %s metres per unit%s\n", num(c.metres_per_unit).c_str(),
                rr.has_metric_scale ? "" : " (not recorded: assumed)");
    if (c.workspace)
      std::printf("workspace:   %s .. %s\n", vec3(c.workspace->min()).c_str(), vec3(c.workspace->max()).c_str());
    else
      std::printf("workspace:   not set\n");
    Eigen::AlignedBox3d centres;
    for (const auto& f : c.frames) centres.extend(f.camera_centre());
    std::printf("cameras:     centres within %s .. %s\n", vec3(centres.min()).c_str(), vec3(centres.max()).c_str());
    if (!c.extra.empty()) {
      std::string keys;
      for (auto it = c.extra.begin(); it != c.extra.end(); ++it) keys += (keys.empty() ? "" : ", ") + it.key();
      std::printf("other:       %s\n", keys.c_str());
    }
  });
}

void add_undistort(CLI::App& group) {
  struct Args {
    std::string capture, out;
    UndistortOptions options;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = group.add_subcommand(
      "undistort",
      "Undistort a capture with OpenCV (OPENCV and OPENCV_FISHEYE cameras) into a new capture folder of pinhole "
      "cameras: images bilinear, masks and depth maps nearest-neighbour. An undistorted capture is copied unchanged. "
      "The output folder is written completely or not at all.");
  cmd->add_option("capture", args->capture, "Capture folder or transforms.json")->required();
  cmd->add_option("--out,-o", args->out, "Output folder (replaced as a whole on success)")->required();
  cmd->add_flag("--new-k", args->options.optimal_new_k,
                "Use OpenCV's optimal new camera matrix instead of keeping each frame's K");
  cmd->add_option("--alpha", args->options.alpha,
                  "With --new-k: 0 keeps only valid pixels (no black borders), 1 keeps every source pixel")
      ->capture_default_str();
  cmd->add_option("--format", args->options.image_format, "Re-encode images as png or jpg (default: keep)");
  cmd->callback([args] {
    args->options.check();
    const Capture in = read_capture(args->capture);
    UndistortReport report;
    const Capture out = undistort_capture(in, args->out, args->options, &report);
    std::printf("%s\n", report.note.c_str());
    std::printf("wrote %s (%zu frames)\n", (out.root / "transforms.json").string().c_str(), out.frames.size());
  });
}

}  // namespace

void add_io_commands(CLI::App& capture_group) {
  add_check(capture_group);
  add_info(capture_group);
  add_undistort(capture_group);
}

}  // namespace pong::capture
