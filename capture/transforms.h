// Reading and writing captures in the `transforms.json` convention (see capture/camera.h for the
// axes and pixel conventions, shared/design/pipeline.md for the file conventions).
//
// Three layouts are read unchanged:
//  - nerfstudio (`ns-process-data`, Polycam, Record3D exports): top-level `fl_x fl_y cx cy w h`,
//    `camera_model` (PINHOLE, SIMPLE_PINHOLE, OPENCV, OPENCV_FISHEYE), distortion `k1 k2 k3 k4 p1 p2`;
//    any of these may instead (or also) be given per frame, and a frame's own value wins.
//    Per frame: `file_path` (with extension), `transform_matrix`, optional `mask_path`,
//    `depth_file_path`; top-level `train_filenames` / `val_filenames` / `test_filenames` give splits.
//  - instant-ngp (colmap2nerf, e.g. data/nerf/fox): like nerfstudio but usually without
//    `camera_model` (non-zero distortion means OPENCV, `is_fisheye` means OPENCV_FISHEYE), with
//    `camera_angle_x/y` beside or instead of `fl_x/y`, `aabb_scale`, `scale`, `offset`, per-frame
//    `sharpness` and `depth_path`. Missing `w h` are taken from the image files (header only).
//  - Blender NeRF-synthetic: only `camera_angle_x` (fx = fy = 0.5 w / tan(0.5 camera_angle_x),
//    principal point at the image centre), `file_path` without extension (`./train/r_0`; the reader
//    tries .png, .jpg, .jpeg, .exr, ... in that order), image size from the image file, RGBA images
//    whose alpha is the object mask (`Frame::mask_in_alpha`). A folder holding
//    transforms_{train,val,test}.json is read as one capture with `Frame::split` set.
// A file_path without extension is resolved the same way in every layout.
//
// Every field we do not interpret is kept in `Capture::extra` / `Frame::extra` and written back.
// File paths in the JSON are relative to the JSON's folder (`Capture::root`); absolute ones are kept.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "capture/camera.h"

namespace pong::capture {

namespace fs = std::filesystem;

struct ReadOptions {
  // A transform_matrix is rigid when |R^T R - I| (Frobenius) <= this, det R > 0 and the last row
  // is [0 0 0 1]. Exporters write poses in float32 or with 6-8 digits, hence not 1e-12.
  double rigid_tolerance = 1e-3;
  // Check that every referenced image, mask, depth and normal file exists (a stat, no decoding),
  // so a capture with a missing file fails here with the frame named rather than deep in a later
  // stage. `check_capture` turns this off and inspects the files itself.
  bool require_files = true;
};

enum class Severity { kError, kWarning };

// One problem found in a capture.
struct CaptureProblem {
  Severity severity = Severity::kError;
  fs::path file;        // the file at fault: transforms.json, an image, a mask, a depth map
  int frame = -1;       // index into Capture::frames, -1 when not about one frame
  std::string message;  // one line that starts with the file and names the frame and field, e.g.
                        // "caps/a/transforms.json: frames[3].transform_matrix: not a rigid transform
                        //  (rotation not orthonormal, |R^T R - I| = 0.2)"
  bool io = false;      // a file could not be read (IoError) rather than wrong content (InputError)
};

// Reads a capture from a transforms.json file, a Blender split file, or a folder holding
// transforms.json (else transforms_train/val/test.json). Structure only: images are not decoded
// (their headers are read when the JSON does not give the image size).
//
// Throws, with one line naming the file and the frame / field:
//  - IoError: no transforms file in the folder, the JSON or a needed image header unreadable, a
//    referenced file missing (with `require_files`);
//  - InputError: malformed JSON, no or empty `frames`, a frame without file_path or
//    transform_matrix, a transform with NaN / infinite entries or that is not rigid, missing or
//    non-positive intrinsics, an unsupported camera_model, two frames of one split using the same
//    image or the same pose.
Capture read_capture(const fs::path& file_or_folder, const ReadOptions& options = {});

// What `check_capture` needs beyond the capture: every structural problem (instead of the first)
// and where each frame came from (which JSON file, which index in its `frames`).
struct ReadReport {
  std::vector<CaptureProblem> problems;
  std::vector<fs::path> json_files;     // the files read (one, or the Blender split files)
  std::vector<fs::path> frame_json;     // per frame: the JSON file it is listed in
  std::vector<int> frame_index_in_json; // per frame: its index in that file's `frames`
  bool has_metric_scale = false;        // pong_metres_per_unit was present
  bool parsed = false;                  // false: no JSON could be parsed (one problem says why)
};

// Lenient read for validation: records problems in `report` instead of throwing and keeps going
// with the remaining frames and fields (frames with bad fields are kept, so indices match the file).
// Never throws pong::Error; the capture is only meaningful where no error was recorded.
Capture read_capture_lenient(const fs::path& file_or_folder, const ReadOptions& options, ReadReport* report);

// Writes `capture` as a nerfstudio-layout transforms.json at `transforms_json_path` (atomically:
// temporary file + rename; parent folders created). Only the JSON is written: image, mask and depth
// files are neither copied nor checked. Layout of the output:
//  - intrinsics at the top level; a group (w, h, fl_x, fl_y, cx, cy, camera_model, the distortion
//    coefficients as one group) is written per frame instead when the frames differ in it;
//  - `file_path` verbatim (relative to the JSON's folder); if empty, image_path relative to root;
//  - mask / depth / normal paths written relative to `capture.root`;
//  - our fields: pong_metres_per_unit, depth_unit_scale_factor, pong_workspace_min/max (when set),
//    pong_source_layout (when the capture was not read as nerfstudio), per-frame
//    pong_mask_in_alpha (when set), {train,val,test}_filenames (when splits are set);
//  - the capture's and frames' `extra` fields.
// Round trip: read_capture(p) == c (see same_capture) for p = c.root / "transforms.json".
// Throws InputError for what cannot be written (a frame without path, an unknown split name,
// non-finite numbers), IoError when the file cannot be written (the old file is then untouched).
void write_capture(const Capture& capture, const fs::path& transforms_json_path);

// The JSON document write_capture writes.
Json capture_to_json(const Capture& capture);

// Field-by-field equality of two captures (Frame has no operator==); on a difference, describes the
// first one found in `difference` ("frames[2].c2w_gl differs").
bool same_capture(const Capture& a, const Capture& b, std::string* difference = nullptr);

// "PINHOLE", "OPENCV", "OPENCV_FISHEYE".
std::string camera_model_name(CameraModel model);

// The transforms file read_capture would read for `file_or_folder` (the first one for a Blender
// split folder). Throws IoError when there is none.
fs::path find_transforms_file(const fs::path& file_or_folder);

}  // namespace pong::capture
