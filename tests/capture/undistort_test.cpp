// capture/undistort.{h,cpp}: accuracy against OpenCV's own projection, nearest-neighbour auxiliary
// maps, copies of undistorted captures, and failures that leave earlier outputs alone.
#include "capture/undistort.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <set>

#include "capture/image.h"
#include "capture/transforms.h"
#include "datasets/core/error.h"
#include "datasets/core/files.h"
#include "io_fixtures.h"

namespace pong::capture {
namespace {

using namespace testing;  // NOLINT: the fixtures
using ::testing::HasSubstr;

// 3-D points in OpenCV camera axes whose pinhole projections (with K) cover the image, 25 px apart.
std::vector<cv::Point3d> grid_points(const Intrinsics& k, double margin) {
  std::vector<cv::Point3d> pts;
  for (double v = margin; v <= k.height - margin; v += 25)
    for (double u = margin; u <= k.width - margin; u += 25) {
      const double z = 1.0 + 0.01 * u;  // depth varies: only the ray matters
      pts.emplace_back((u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z);
    }
  return pts;
}

cv::Matx33d opencv_K(const Intrinsics& k) { return {k.fx, 0, k.cx - 0.5, 0, k.fy, k.cy - 0.5, 0, 0, 1}; }

// Projects with OpenCV's own distortion model (cv::projectPoints / cv::fisheye::projectPoints);
// returns positions in our pixel convention (centre of the top-left pixel at 0.5, 0.5).
std::vector<Eigen::Vector2d> opencv_project(const Intrinsics& k, const std::vector<cv::Point3d>& pts) {
  std::vector<cv::Point2d> img;
  const cv::Vec3d rvec(0, 0, 0), tvec(0, 0, 0);
  if (k.model == CameraModel::kOpenCVFisheye)
    cv::fisheye::projectPoints(pts, img, rvec, tvec, opencv_K(k), cv::Vec4d(k.k1, k.k2, k.k3, k.k4));
  else
    cv::projectPoints(pts, rvec, tvec, opencv_K(k), std::vector<double>{k.k1, k.k2, k.p1, k.p2, k.k3}, img);
  std::vector<Eigen::Vector2d> out;
  for (const auto& p : img) out.emplace_back(p.x + 0.5, p.y + 0.5);
  return out;
}

Eigen::Vector2d pinhole(const Intrinsics& k, const cv::Point3d& p) {
  return {k.fx * p.x / p.z + k.cx, k.fy * p.y / p.z + k.cy};
}

// An RGB image with a small Gaussian blob at each position (our pixel convention).
ImageU8 blobs(int w, int h, const std::vector<Eigen::Vector2d>& at, double sigma = 1.0) {
  ImageU8 img(w, h, 3, 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double v = 0;
      for (const auto& c : at) {
        const double dx = x + 0.5 - c.x(), dy = y + 0.5 - c.y();
        if (dx * dx + dy * dy < 36) v += std::exp(-(dx * dx + dy * dy) / (2 * sigma * sigma));
      }
      const uint8_t b = uint8_t(std::min(255.0, std::round(250 * v)));
      for (int ch = 0; ch < 3; ++ch) img.at(x, y, ch) = b;
    }
  return img;
}

// Intensity-weighted centroid (our convention) of the blob near `guess`.
Eigen::Vector2d centroid(const ImageU8& img, const Eigen::Vector2d& guess, int radius = 5) {
  double sw = 0, sx = 0, sy = 0;
  const int gx = int(std::floor(guess.x())), gy = int(std::floor(guess.y()));
  for (int y = std::max(0, gy - radius); y <= std::min(img.height - 1, gy + radius); ++y)
    for (int x = std::max(0, gx - radius); x <= std::min(img.width - 1, gx + radius); ++x) {
      const double v = img.at(x, y, 0);
      sw += v, sx += v * (x + 0.5), sy += v * (y + 0.5);
    }
  return sw > 0 ? Eigen::Vector2d(sx / sw, sy / sw) : Eigen::Vector2d(-1e9, -1e9);
}

// A one-frame capture in `dir` with `image` and intrinsics `k` (written as transforms.json).
Capture one_frame_capture(const fs::path& dir, const Intrinsics& k, const ImageU8& image) {
  Capture c;
  c.root = dir;
  Frame f;
  f.file_path = "images/0000.png";
  f.image_path = dir / f.file_path;
  f.intrinsics = k;
  c.frames.push_back(f);
  write_image_atomic(f.image_path, image);
  write_capture(c, dir / "transforms.json");
  return read_capture(dir);
}

// Blobs at OpenCV's distorted projections of known points must land, after undistortion, where the
// pinhole model of the output K puts those points.
void expect_projection_matches(const Intrinsics& k, const UndistortOptions& options, const std::string& name) {
  const std::vector<cv::Point3d> pts = grid_points(k, 12);
  const auto distorted = opencv_project(k, pts);
  double shift = 0;
  for (size_t i = 0; i < pts.size(); ++i) shift = std::max(shift, (distorted[i] - pinhole(k, pts[i])).norm());
  ASSERT_GT(shift, 3.0) << "the distortion must move points visibly for the test to mean anything";

  const fs::path in = fresh_dir(name + "_in");
  const Capture c = one_frame_capture(in, k, blobs(k.width, k.height, distorted));
  UndistortReport report;
  const Capture u = undistort_capture(c, fresh_dir(name + "_out") / "u", options, &report);
  EXPECT_EQ(report.undistorted, 1);
  const Intrinsics& ko = u.frames[0].intrinsics;
  EXPECT_EQ(ko.model, CameraModel::kPinhole);
  EXPECT_FALSE(ko.distorted());
  EXPECT_EQ(ko.width, k.width);
  if (!options.optimal_new_k) {
    EXPECT_EQ(ko.fx, k.fx);
    EXPECT_EQ(ko.cx, k.cx);
  }
  const ImageU8 out = read_image(u.frames[0].image_path, 3);
  double worst = 0;
  int checked = 0;
  for (const auto& p : pts) {
    const Eigen::Vector2d expected = pinhole(ko, p);
    if (expected.x() < 8 || expected.y() < 8 || expected.x() > k.width - 8 || expected.y() > k.height - 8) continue;
    const Eigen::Vector2d got = centroid(out, expected);
    worst = std::max(worst, (got - expected).norm());
    EXPECT_LT((got - expected).norm(), 0.5) << "point (" << p.x << ", " << p.y << ", " << p.z << ") expected at "
                                            << expected.transpose() << ", blob at " << got.transpose();
    ++checked;
  }
  EXPECT_GE(checked, 12);
  ::testing::Test::RecordProperty("worst_error_px_" + name, std::to_string(worst));
  std::printf("[ %s ] %d points, worst error %.3f px (distortion moved points up to %.1f px)\n", name.c_str(), checked,
              worst, shift);
}

Intrinsics opencv_camera() {
  Intrinsics k{200, 150, 150.0, 148.0, 101.3, 74.2};
  k.model = CameraModel::kOpenCV;
  k.k1 = -0.28, k.k2 = 0.09, k.p1 = 0.0015, k.p2 = -0.001, k.k3 = -0.01;
  return k;
}

Intrinsics fisheye_camera() {
  Intrinsics k{200, 150, 120.0, 120.5, 99.6, 76.1};
  k.model = CameraModel::kOpenCVFisheye;
  k.k1 = 0.08, k.k2 = -0.03, k.k3 = 0.01, k.k4 = -0.002;
  return k;
}

TEST(Undistort, OpenCvModelMatchesProjectPoints) { expect_projection_matches(opencv_camera(), {}, "opencv"); }

TEST(Undistort, FisheyeModelMatchesProjectPoints) { expect_projection_matches(fisheye_camera(), {}, "fisheye"); }

TEST(Undistort, OptimalNewKMatchesProjectPoints) {
  UndistortOptions o;
  o.optimal_new_k = true;
  o.alpha = 0.0;
  expect_projection_matches(opencv_camera(), o, "opencv_newk");
  o.alpha = 0.5;
  expect_projection_matches(fisheye_camera(), o, "fisheye_newk");
}

TEST(Undistort, MasksAndDepthAreResampledNearest) {
  const fs::path in = fresh_dir("und_aux_in");
  const Intrinsics k = opencv_camera();
  Capture c = one_frame_capture(in, k, blobs(k.width, k.height, {}));
  ImageU8 mask(k.width, k.height, 1, 0);
  ImageU16 depth(k.width, k.height, 1, 0);
  for (int y = 0; y < k.height; ++y)
    for (int x = 0; x < k.width; ++x) {
      mask.at(x, y) = ((x / 7 + y / 5) % 2) ? 255 : 0;
      depth.at(x, y) = uint16_t(1000 * (1 + (x / 9 + y / 4) % 3));
    }
  write_image_atomic(in / "masks/0000.png", mask);
  write_image_atomic(in / "depth/0000.png", depth);
  c.frames[0].mask_path = in / "masks/0000.png";
  c.frames[0].depth_path = in / "depth/0000.png";
  const Capture u = undistort_capture(c, fresh_dir("und_aux_out") / "u");
  ASSERT_TRUE(u.frames[0].mask_path && u.frames[0].depth_path);
  const cv::Mat m = cv::imread(u.frames[0].mask_path->string(), cv::IMREAD_UNCHANGED);
  const cv::Mat d = cv::imread(u.frames[0].depth_path->string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(m.type(), CV_8UC1);
  ASSERT_EQ(d.type(), CV_16UC1);
  std::set<int> mask_values, depth_values;
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x) mask_values.insert(m.at<uint8_t>(y, x)), depth_values.insert(d.at<uint16_t>(y, x));
  EXPECT_EQ(mask_values, (std::set<int>{0, 255}));  // no interpolated values
  for (int v : depth_values) EXPECT_TRUE(v == 0 || v == 1000 || v == 2000 || v == 3000) << v;
  // And the result reads back as a pinhole capture with the same K.
  const Capture back = read_capture(u.root);
  EXPECT_EQ(back.frames[0].intrinsics.model, CameraModel::kPinhole);
  EXPECT_DOUBLE_EQ(back.frames[0].intrinsics.fx, k.fx);
  EXPECT_EQ(back.frames[0].file_path, "images/0000.png");
}

TEST(Undistort, UndistortedCaptureIsCopiedUnchanged) {
  const fs::path in = make_nerfstudio_capture("und_copy_in", 3);
  Capture c = read_capture(in);
  for (auto& f : c.frames) f.intrinsics.k1 = f.intrinsics.k2 = f.intrinsics.p1 = f.intrinsics.p2 = 0;
  UndistortReport report;
  const fs::path out = fresh_dir("und_copy_out") / "u";
  const Capture u = undistort_capture(c, out, {}, &report);
  EXPECT_EQ(report.copied, 3);
  EXPECT_EQ(report.undistorted, 0);
  EXPECT_THAT(report.note, HasSubstr("copied unchanged"));
  for (size_t i = 0; i < c.frames.size(); ++i) {
    EXPECT_EQ(read_file(u.frames[i].image_path), read_file(c.frames[i].image_path));
    EXPECT_EQ(read_file(*u.frames[i].mask_path), read_file(*c.frames[i].mask_path));
    EXPECT_EQ(read_file(*u.frames[i].depth_path), read_file(*c.frames[i].depth_path));
    EXPECT_TRUE(u.frames[i].intrinsics == c.frames[i].intrinsics);
  }
  EXPECT_TRUE(fs::exists(out / "sparse_pc.ply"));  // ply_file_path travels along
  std::string why;
  EXPECT_TRUE(same_capture(read_capture(out), u, &why)) << why;
}

// Everything in `dir` (names only).
std::set<std::string> listing(const fs::path& dir) {
  std::set<std::string> names;
  for (const auto& e : fs::recursive_directory_iterator(dir)) names.insert(fs::relative(e.path(), dir).string());
  return names;
}

TEST(Undistort, FailureLeavesTheEarlierOutputIntact) {
  const fs::path in = make_nerfstudio_capture("und_fail_in", 4);
  const fs::path parent = fresh_dir("und_fail_out");
  const fs::path out = parent / "u";
  write_text(out / "earlier.txt", "an earlier result");
  const auto before_parent = listing(parent);

  ReadOptions ro;
  ro.require_files = false;
  fs::remove(in / "images/frame_00003.png");
  const Capture c = read_capture(in, ro);
  try {
    undistort_capture(c, out);
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_THAT(e.what(), HasSubstr((in / "images/frame_00003.png").string() + ": frames[2]: image not found"));
  }
  EXPECT_EQ(listing(parent), before_parent);  // no staging folder left, nothing replaced
  EXPECT_EQ(read_file(out / "earlier.txt"), "an earlier result");

  // A size mismatch is found before anything is replaced, too.
  write_test_image(in / "images/frame_00003.png", 50, 10, 3);
  try {
    undistort_capture(read_capture(in), out);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr((in / "images/frame_00003.png").string() +
                                    ": frames[2]: image is 50x10 but the intrinsics say 32x24 (w x h)"));
  }
  EXPECT_EQ(listing(parent), before_parent);

  // A successful run replaces the folder as a whole.
  write_test_image(in / "images/frame_00003.png", 32, 24, 3);
  undistort_capture(read_capture(in), out);
  EXPECT_FALSE(fs::exists(out / "earlier.txt"));
  EXPECT_TRUE(fs::exists(out / "transforms.json"));
  EXPECT_TRUE(fs::exists(out / "images/frame_00003.png"));
}

TEST(Undistort, RefusesToReplaceItsInput) {
  const fs::path in = make_nerfstudio_capture("und_self", 2);
  const Capture c = read_capture(in);
  EXPECT_THROW(undistort_capture(c, in), InputError);
  EXPECT_THROW(undistort_capture(c, in.parent_path()), InputError);  // contains the input
  EXPECT_TRUE(fs::exists(in / "transforms.json"));
  UndistortOptions o;
  o.alpha = 2;
  EXPECT_THROW(undistort_capture(c, fresh_dir("und_self_out") / "u", o), InputError);
}

}  // namespace
}  // namespace pong::capture
