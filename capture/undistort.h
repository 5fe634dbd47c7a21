// Undistortion of captures whose cameras have lens distortion (OPENCV, OPENCV_FISHEYE), so that
// later stages can assume pinhole cameras.
//
// Each distorted frame's image is resampled with OpenCV (cv::initUndistortRectifyMap + cv::remap for
// OPENCV, cv::fisheye::initUndistortRectifyMap for OPENCV_FISHEYE): colour images bilinearly, masks,
// depth and normal maps with nearest-neighbour (interpolating them would invent values across edges).
// Output pixels whose source lies outside the distorted image are 0 (black, mask 0, no depth).
// The output frames are pinhole with zero distortion, the same image size and, by default, the same
// K (fx, fy, cx, cy); `optimal_new_k` asks OpenCV for a new K instead.
// Frames without distortion are copied unchanged (byte for byte unless `image_format` converts).
// Resampled images keep their format; JPEG is re-encoded at quality 95 (choose png to avoid loss).
//
// Pixel convention: ours puts the centre of the top-left pixel at (0.5, 0.5) (camera.h), OpenCV's at
// (0, 0); K is shifted by half a pixel on the way into and out of OpenCV.
#pragma once

#include <filesystem>
#include <string>

#include "capture/camera.h"

namespace pong::capture {

struct UndistortOptions {
  // false: keep each frame's K. true: OpenCV's optimal new K (getOptimalNewCameraMatrix, or
  // fisheye::estimateNewCameraMatrixForUndistortRectify) with `alpha` below.
  bool optimal_new_k = false;
  // With optimal_new_k: 0 keeps only pixels that have a source (zooms in, nothing black),
  // 1 keeps every source pixel (zooms out, black corners). For fisheye this is OpenCV's `balance`.
  double alpha = 0.0;
  // "" keeps each image's format; "png" or "jpg" re-encodes every image (masks and depth stay PNG).
  std::string image_format;

  void check() const;  // throws InputError naming the option
};

struct UndistortReport {
  int undistorted = 0;  // frames resampled
  int copied = 0;       // frames without distortion, copied
  std::string note;     // e.g. "no frame has distortion: copied unchanged"
};

// Writes the undistorted capture (images, masks, depth and normal maps, transforms.json) into
// `out_folder` and returns it (root = out_folder). Written through a staging folder: on any failure
// nothing is left behind and an existing `out_folder` is untouched; on success an existing
// `out_folder` is replaced as a whole.
// Throws InputError for an `out_folder` that is (or contains) the input capture, for frames whose
// image size differs from their intrinsics or with unusable intrinsics; IoError for files that
// cannot be read or written. The message names the file and the frame.
Capture undistort_capture(const Capture& capture, const std::filesystem::path& out_folder,
                          const UndistortOptions& options = {}, UndistortReport* report = nullptr);

}  // namespace pong::capture
