// Validation of a capture: `pong capture check`.
//
// check_capture inspects a capture folder (or transforms file) and reports every problem it finds,
// not just the first: each with a severity, the file at fault, the frame and a one-line message
// that names both, e.g.
//   error: caps/a/images/0003.png: frames[3]: image is 640x480 but the intrinsics say 320x240 (w x h)
//   error: caps/a/transforms.json: frames[5].transform_matrix: not a rigid transform (...)
//   warning: caps/a/transforms.json: only 4 frames: reconstruction needs at least 8 views
//
// Errors (the capture cannot be used as it is):
//  - the JSON cannot be found or parsed (then this is the only problem reported);
//  - no or empty `frames`; a frame without file_path or transform_matrix;
//  - transforms with NaN / infinite entries or that are not rigid;
//  - missing or non-positive intrinsics; an unsupported camera model;
//  - duplicate frames (two frames of one split with the same image file, or the same pose);
//  - images missing, undecodable, or of a size other than the intrinsics' w x h;
//  - masks missing, undecodable or of the wrong size; depth maps missing, undecodable, of the wrong
//    size or not 16-bit single-channel; normal maps missing, undecodable, wrong size or not RGB.
// Warnings (usable, but probably not what was meant):
//  - principal point outside the image, very unequal fl_x / fl_y;
//  - camera centres that coincide (views that differ only by rotation give no parallax);
//  - fewer than `min_frames` frames; masks with no object pixels; an alpha mask without alpha;
//  - no metric scale recorded (pong_metres_per_unit), depth maps without depth_unit_scale_factor.
//
// Every image, mask and depth map is decoded once (so corrupt files are found); nothing is written.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "capture/transforms.h"

namespace pong::capture {

struct CheckOptions {
  int min_frames = 8;              // fewer frames (train + unsplit) is a warning
  double rigid_tolerance = 1e-3;   // see ReadOptions::rigid_tolerance
  double max_focal_ratio = 3.0;    // fl_x / fl_y (or its inverse) above this is a warning
};

struct CheckReport {
  fs::path input;                        // what was checked
  std::vector<CaptureProblem> problems;  // in the order found: the JSON first, then frame by frame
  int num_frames = 0;

  int errors() const;
  int warnings() const;
  bool ok() const { return errors() == 0; }
  // "caps/a: 24 frames, 2 errors, 1 warning"
  std::string summary() const;
  // "error: <message>" / "warning: <message>"
  static std::string format(const CaptureProblem& problem);
};

// Never throws for problems in the capture (they are the report); throws only for internal failures.
CheckReport check_capture(const fs::path& file_or_folder, const CheckOptions& options = {});

}  // namespace pong::capture
