// capture/transforms.{h,cpp}: the three layouts, round trips, axes, and read_capture's bad inputs.
#include "capture/transforms.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <functional>
#include <map>

#include <cmath>

#include "datasets/core/error.h"
#include "datasets/core/files.h"
#include "io_fixtures.h"

namespace pong::capture {
namespace {

using namespace testing;  // NOLINT: the fixtures
using ::testing::HasSubstr;

// Runs read_capture expecting exception E; returns its message.
template <typename E>
std::string read_error(const fs::path& p, const ReadOptions& o = {}) {
  try {
    read_capture(p, o);
  } catch (const E& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "not one line: " << msg;
    return msg;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no exception reading " << p;
  return "";
}

// ---------- Layouts ----------

TEST(ReadCapture, NerfstudioWithDistortionPerFrameIntrinsicsMasksAndDepth) {
  const fs::path d = make_nerfstudio_capture("ns", 10, 32, 24);
  const Capture c = read_capture(d);
  EXPECT_EQ(c.layout, "nerfstudio");
  EXPECT_EQ(c.root, d.lexically_normal());
  ASSERT_EQ(c.frames.size(), 10u);
  const Intrinsics& k = c.frames[0].intrinsics;
  EXPECT_EQ(k.width, 32);
  EXPECT_EQ(k.height, 24);
  EXPECT_DOUBLE_EQ(k.fx, 30.5);
  EXPECT_DOUBLE_EQ(k.fy, 30.25);
  EXPECT_DOUBLE_EQ(k.cx, 16.3);
  EXPECT_DOUBLE_EQ(k.cy, 11.8);
  EXPECT_EQ(k.model, CameraModel::kOpenCV);
  EXPECT_DOUBLE_EQ(k.k1, -0.05);
  EXPECT_DOUBLE_EQ(k.k2, 0.01);
  EXPECT_DOUBLE_EQ(k.p1, 0.001);
  EXPECT_DOUBLE_EQ(k.p2, -0.0005);
  EXPECT_TRUE(k.distorted());
  // The last frame's own focal length overrides the top-level one; the rest is inherited.
  const Intrinsics& k9 = c.frames[9].intrinsics;
  EXPECT_DOUBLE_EQ(k9.fx, 28.0);
  EXPECT_DOUBLE_EQ(k9.fy, 28.0);
  EXPECT_DOUBLE_EQ(k9.cx, 16.3);
  EXPECT_DOUBLE_EQ(k9.k1, -0.05);
  // Paths resolve relative to the JSON's folder.
  EXPECT_EQ(c.frames[3].file_path, "images/frame_00004.png");
  EXPECT_EQ(c.frames[3].image_path, d / "images/frame_00004.png");
  ASSERT_TRUE(c.frames[3].mask_path);
  EXPECT_EQ(*c.frames[3].mask_path, d / "masks/frame_00004.png");
  ASSERT_TRUE(c.frames[3].depth_path);
  EXPECT_EQ(*c.frames[3].depth_path, d / "depth/frame_00004.png");
  // nerfstudio's depth default (millimetres) when the file does not say.
  EXPECT_DOUBLE_EQ(c.depth_unit_scale, 1e-3);
  // Fields we do not interpret are kept.
  EXPECT_TRUE(c.extra.contains("applied_transform"));
  EXPECT_EQ(c.extra["ply_file_path"], "sparse_pc.ply");
  EXPECT_EQ(c.frames[3].extra["colmap_im_id"], 4);
  EXPECT_FALSE(c.frames[3].extra.contains("file_path"));
  EXPECT_EQ(c.frames[3].c2w_gl, look_at_gl(c.frames[3].camera_centre(), Eigen::Vector3d::Zero()));
}

TEST(ReadCapture, NerfstudioMultiCameraExportWithAllIntrinsicsPerFrame) {
  // ns-process-data without single-camera mode writes no top-level intrinsics at all.
  const fs::path d = fresh_dir("ns_multi");
  Json j;
  j["camera_model"] = "OPENCV_FISHEYE";
  const auto poses = ring_poses(2);
  for (int i = 0; i < 2; ++i) {
    const int w = 20 + 4 * i, h = 16 + 2 * i;
    write_test_image(d / ("images/" + std::to_string(i) + ".jpg"), w, h, 3, i);
    j["frames"].push_back({{"file_path", "./images/" + std::to_string(i) + ".jpg"}, {"transform_matrix", matrix_json(poses[i])},
                           {"w", w}, {"h", h}, {"fl_x", 15.0 + i}, {"fl_y", 15.5 + i}, {"cx", w / 2.0}, {"cy", h / 2.0},
                           {"k1", 0.01 * (i + 1)}, {"k2", 0.0}, {"k3", 0.0}, {"k4", 0.001}});
  }
  write_json_atomic(d / "transforms.json", j);
  const Capture c = read_capture(d / "transforms.json");
  ASSERT_EQ(c.frames.size(), 2u);
  EXPECT_EQ(c.frames[1].intrinsics.width, 24);
  EXPECT_EQ(c.frames[1].intrinsics.height, 18);
  EXPECT_DOUBLE_EQ(c.frames[1].intrinsics.fx, 16.0);
  EXPECT_DOUBLE_EQ(c.frames[1].intrinsics.k1, 0.02);
  EXPECT_DOUBLE_EQ(c.frames[1].intrinsics.k4, 0.001);
  EXPECT_EQ(c.frames[1].intrinsics.model, CameraModel::kOpenCVFisheye);
  EXPECT_EQ(c.frames[1].image_path, d / "images/1.jpg");
}

// The field set of instant-ngp's data/nerf/fox/transforms.json (colmap2nerf output), scaled down:
// both camera_angle_x/y and fl_x/y, OpenCV distortion without camera_model, w/h as floats,
// aabb_scale, per-frame sharpness, file paths "images/0001.jpg".
Json fox_shaped_json(int n, double w, double h) {
  Json j;
  j["camera_angle_x"] = 0.7481849417937728;
  j["camera_angle_y"] = 1.2193576119562444;
  j["fl_x"] = 137.552;
  j["fl_y"] = 137.449;
  j["k1"] = 0.0578421;
  j["k2"] = -0.0805099;
  j["p1"] = -0.000980296;
  j["p2"] = 0.00015575;
  j["cx"] = 55.4558;
  j["cy"] = 96.5268;
  j["w"] = w;
  j["h"] = h;
  j["aabb_scale"] = 4;
  const auto poses = ring_poses(n, 4.0, 1.0);
  for (int i = 0; i < n; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "images/%04d.jpg", i + 1);
    j["frames"].push_back({{"file_path", name}, {"sharpness", 30.0 + i}, {"transform_matrix", matrix_json(poses[i])}});
  }
  return j;
}

TEST(ReadCapture, InstantNgpFoxShaped) {
  const fs::path d = fresh_dir("fox");
  const Json j = fox_shaped_json(6, 108.0, 192.0);
  for (int i = 0; i < 6; ++i) write_test_image(d / j["frames"][i]["file_path"].get<std::string>(), 108, 192, 3, i);
  write_text(d / "transforms.json", j.dump(2));
  const Capture c = read_capture(d);
  EXPECT_EQ(c.layout, "instant-ngp");
  ASSERT_EQ(c.frames.size(), 6u);
  const Intrinsics& k = c.frames[0].intrinsics;
  EXPECT_EQ(k.width, 108);
  EXPECT_EQ(k.height, 192);
  EXPECT_DOUBLE_EQ(k.fx, 137.552);  // fl_x wins over camera_angle_x (as in instant-ngp)
  EXPECT_DOUBLE_EQ(k.fy, 137.449);
  EXPECT_DOUBLE_EQ(k.cx, 55.4558);
  EXPECT_EQ(k.model, CameraModel::kOpenCV);  // distortion without camera_model
  EXPECT_DOUBLE_EQ(k.p2, 0.00015575);
  EXPECT_EQ(c.extra["aabb_scale"], 4);
  EXPECT_FALSE(c.extra.contains("camera_angle_x"));  // interpreted
  EXPECT_DOUBLE_EQ(c.frames[2].extra["sharpness"].get<double>(), 32.0);
  EXPECT_EQ(c.frames[2].image_path, d / "images/0003.jpg");
}

TEST(ReadCapture, InstantNgpWithoutSizeOrFocalTakesThemFromImagesAndAngles) {
  // instant-ngp needs neither w/h (image size) nor fl_x (camera_angle_x); "./images/..." paths.
  const fs::path d = fresh_dir("ngp_min");
  Json j;
  j["camera_angle_x"] = 0.9;
  j["aabb_scale"] = 16;
  j["scale"] = 0.33;
  j["offset"] = {0.5, 0.5, 0.5};
  const auto poses = ring_poses(3);
  for (int i = 0; i < 3; ++i) {
    write_test_image(d / ("images/000" + std::to_string(i) + ".jpg"), 40, 30, 3, i);
    j["frames"].push_back({{"file_path", "./images/000" + std::to_string(i) + ".jpg"}, {"transform_matrix", matrix_json(poses[i])}});
  }
  write_json_atomic(d / "transforms.json", j);
  const Capture c = read_capture(d);
  EXPECT_EQ(c.layout, "instant-ngp");
  const Intrinsics& k = c.frames[1].intrinsics;
  EXPECT_EQ(k.width, 40);  // from the JPEG header
  EXPECT_EQ(k.height, 30);
  EXPECT_NEAR(k.fx, 0.5 * 40 / std::tan(0.45), 1e-12);
  EXPECT_DOUBLE_EQ(k.fy, k.fx);
  EXPECT_DOUBLE_EQ(k.cx, 20.0);
  EXPECT_DOUBLE_EQ(k.cy, 15.0);
  EXPECT_EQ(k.model, CameraModel::kPinhole);
  EXPECT_DOUBLE_EQ(c.extra["scale"].get<double>(), 0.33);
  EXPECT_EQ(c.frames[1].file_path, "./images/0001.jpg");
  EXPECT_EQ(c.frames[1].image_path, d / "images/0001.jpg");
}

TEST(ReadCapture, InstantNgpIsFisheye) {
  const fs::path d = fresh_dir("ngp_fish");
  Json j = fox_shaped_json(2, 20, 20);
  j["is_fisheye"] = true;
  j["k3"] = 0.001;
  j["k4"] = 0.0002;
  j.erase("p1");
  j.erase("p2");
  for (int i = 0; i < 2; ++i) write_test_image(d / j["frames"][i]["file_path"].get<std::string>(), 20, 20, 3, i);
  write_json_atomic(d / "transforms.json", j);
  const Capture c = read_capture(d);
  EXPECT_EQ(c.frames[0].intrinsics.model, CameraModel::kOpenCVFisheye);
  EXPECT_DOUBLE_EQ(c.frames[0].intrinsics.k4, 0.0002);
}

// Blender NeRF-synthetic: transforms_{train,val,test}.json with only camera_angle_x, extension-less
// paths, RGBA PNG images whose alpha is the mask, a per-frame "rotation".
fs::path make_blender_folder(const std::string& name, int w = 40, int h = 30) {
  const fs::path d = fresh_dir(name);
  const std::map<std::string, int> counts = {{"train", 3}, {"val", 1}, {"test", 2}};
  int k = 0;
  for (const auto& [split, n] : counts) {
    Json j;
    j["camera_angle_x"] = 0.6911112070083618;
    const auto poses = ring_poses(n, 4.0, 1.0 + k);
    for (int i = 0; i < n; ++i) {
      const std::string stem = "./" + split + "/r_" + std::to_string(i);
      write_test_image(d / (split + "/r_" + std::to_string(i) + ".png"), w, h, 4, k + i);
      j["frames"].push_back({{"file_path", stem}, {"rotation", 0.012566370614359171}, {"transform_matrix", matrix_json(poses[i])}});
    }
    write_text(d / ("transforms_" + split + ".json"), j.dump(4));
    ++k;
  }
  return d;
}

TEST(ReadCapture, BlenderSplitFolder) {
  const fs::path d = make_blender_folder("blender");
  const Capture c = read_capture(d);
  EXPECT_EQ(c.layout, "blender");
  ASSERT_EQ(c.frames.size(), 6u);
  // train, val, test in that order.
  EXPECT_EQ(c.frames[0].split, "train");
  EXPECT_EQ(c.frames[2].split, "train");
  EXPECT_EQ(c.frames[3].split, "val");
  EXPECT_EQ(c.frames[5].split, "test");
  EXPECT_EQ(c.frames[5].file_path, "./test/r_1");
  EXPECT_EQ(c.frames[5].image_path, d / "test/r_1.png");  // extension found on disk
  const Intrinsics& k = c.frames[4].intrinsics;
  EXPECT_EQ(k.width, 40);  // from the PNG header
  EXPECT_EQ(k.height, 30);
  EXPECT_NEAR(k.fx, 0.5 * 40 / std::tan(0.5 * 0.6911112070083618), 1e-12);
  EXPECT_DOUBLE_EQ(k.fy, k.fx);
  EXPECT_DOUBLE_EQ(k.cx, 20.0);
  EXPECT_DOUBLE_EQ(k.cy, 15.0);
  EXPECT_EQ(k.model, CameraModel::kPinhole);
  EXPECT_TRUE(c.frames[4].mask_in_alpha);  // RGBA
  EXPECT_FALSE(c.frames[4].mask_path);
  EXPECT_DOUBLE_EQ(c.frames[4].extra["rotation"].get<double>(), 0.012566370614359171);

  // One split file alone.
  const Capture t = read_capture(d / "transforms_test.json");
  ASSERT_EQ(t.frames.size(), 2u);
  EXPECT_EQ(t.frames[0].split, "test");
  EXPECT_EQ(t.layout, "blender");
}

TEST(ReadCapture, BlenderRgbImagesHaveNoAlphaMask) {
  const fs::path d = fresh_dir("blender_rgb");
  Json j;
  j["camera_angle_x"] = 0.5;
  const auto poses = ring_poses(2);
  for (int i = 0; i < 2; ++i) {
    write_test_image(d / ("r_" + std::to_string(i) + ".png"), 16, 12, 3, i);
    j["frames"].push_back({{"file_path", "./r_" + std::to_string(i)}, {"transform_matrix", matrix_json(poses[i])}});
  }
  write_json_atomic(d / "transforms.json", j);
  const Capture c = read_capture(d);
  EXPECT_EQ(c.layout, "blender");
  EXPECT_FALSE(c.frames[0].mask_in_alpha);
  EXPECT_EQ(c.frames[1].intrinsics.width, 16);
}

TEST(ReadCapture, NerfstudioSplitLists) {
  const fs::path d = make_nerfstudio_capture("ns_split", 4);
  Json j = nerfstudio_json(4, 32, 24);
  j["train_filenames"] = {"images/frame_00001.png", "images/frame_00002.png", "./images/frame_00003.png"};
  j["test_filenames"] = {"images/frame_00004.png"};
  write_json_atomic(d / "transforms.json", j);
  const Capture c = read_capture(d);
  EXPECT_EQ(c.frames[2].split, "train");
  EXPECT_EQ(c.frames[3].split, "test");
  EXPECT_FALSE(c.extra.contains("train_filenames"));  // became per-frame splits
}

// ---------- Round trips ----------

void expect_round_trip(const Capture& c, const fs::path& json) {
  write_capture(c, json);
  const std::string first = read_file(json);
  const Capture back = read_capture(json);
  std::string why;
  EXPECT_TRUE(same_capture(c, back, &why)) << why;
  // And writing again gives the same bytes (a fixed point).
  write_capture(back, json);
  EXPECT_EQ(read_file(json), first);
}

TEST(WriteCapture, RoundTripNerfstudio) {
  const fs::path d = make_nerfstudio_capture("rt_ns", 6);
  const Capture c = read_capture(d);
  expect_round_trip(c, d / "transforms.json");
  // Per-frame intrinsics only for the group that differs (the focal lengths).
  const Json j = Json::parse(read_file(d / "transforms.json"));
  EXPECT_FALSE(j.contains("fl_x"));
  EXPECT_TRUE(j["frames"][0].contains("fl_x"));
  EXPECT_TRUE(j.contains("cx"));
  EXPECT_FALSE(j["frames"][0].contains("cx"));
  EXPECT_EQ(j["camera_model"], "OPENCV");
  EXPECT_TRUE(j.contains("k1"));
  EXPECT_FALSE(j["frames"][0].contains("k1"));
  EXPECT_DOUBLE_EQ(j["depth_unit_scale_factor"].get<double>(), 1e-3);
  EXPECT_DOUBLE_EQ(j["pong_metres_per_unit"].get<double>(), 1.0);
  EXPECT_EQ(j["frames"][1]["mask_path"], "masks/frame_00002.png");
  EXPECT_EQ(j["frames"][1]["depth_file_path"], "depth/frame_00002.png");
  EXPECT_TRUE(j.contains("applied_transform"));
  EXPECT_EQ(j["frames"][1]["colmap_im_id"], 2);
}

TEST(WriteCapture, SharedIntrinsicsAreWrittenOnceAtTheTop) {
  const fs::path d = make_nerfstudio_capture("rt_shared", 3);
  Capture c = read_capture(d);
  c.frames[2].intrinsics = c.frames[0].intrinsics;
  write_capture(c, d / "transforms.json");
  const Json j = Json::parse(read_file(d / "transforms.json"));
  for (const char* key : {"w", "h", "fl_x", "fl_y", "cx", "cy", "camera_model", "k1", "k2", "p1", "p2"}) {
    EXPECT_TRUE(j.contains(key)) << key;
    for (const auto& f : j["frames"]) EXPECT_FALSE(f.contains(key)) << key;
  }
}

TEST(WriteCapture, RoundTripInstantNgpFox) {
  const fs::path d = fresh_dir("rt_fox");
  const Json j = fox_shaped_json(4, 108.0, 192.0);
  for (int i = 0; i < 4; ++i) write_test_image(d / j["frames"][i]["file_path"].get<std::string>(), 108, 192, 3, i);
  write_text(d / "transforms.json", j.dump(2));
  const Capture c = read_capture(d);
  expect_round_trip(c, d / "transforms.json");
  const Json out = Json::parse(read_file(d / "transforms.json"));
  EXPECT_EQ(out["pong_source_layout"], "instant-ngp");
  EXPECT_EQ(out["aabb_scale"], 4);
  EXPECT_EQ(read_capture(d).layout, "instant-ngp");
}

TEST(WriteCapture, RoundTripBlenderSplits) {
  const fs::path d = make_blender_folder("rt_blender");
  const Capture c = read_capture(d);
  // Written as one transforms.json beside the split files (which read_capture then prefers).
  expect_round_trip(c, d / "transforms.json");
  const Json out = Json::parse(read_file(d / "transforms.json"));
  EXPECT_EQ(out["train_filenames"].size(), 3u);
  EXPECT_EQ(out["test_filenames"][1], "./test/r_1");
  EXPECT_EQ(out["frames"][0]["pong_mask_in_alpha"], true);
  EXPECT_EQ(out["w"], 40);
}

TEST(WriteCapture, RoundTripOfABuiltCapture) {
  // What a synthetic capture writes: metric scale, workspace, depth, normals, our depth unit.
  const fs::path d = fresh_dir("rt_built");
  Capture c;
  c.root = d;
  c.metres_per_unit = 1.0;
  c.depth_unit_scale = 1e-4;
  c.workspace = Eigen::AlignedBox3d(Eigen::Vector3d(-0.1, -0.1, 0), Eigen::Vector3d(0.1, 0.1, 0.15));
  c.extra["pong_generator"] = {{"seed", 7}};
  const auto poses = ring_poses(3, 0.3, 0.2);
  for (int i = 0; i < 3; ++i) {
    Frame f;
    f.file_path = "images/" + std::to_string(i) + ".png";
    f.image_path = d / f.file_path;
    f.intrinsics = {64, 48, 60.123456789012345, 60.1, 32, 24};
    f.c2w_gl = poses[i];
    f.mask_path = d / ("masks/" + std::to_string(i) + ".png");
    f.depth_path = d / ("depth/" + std::to_string(i) + ".png");
    f.normal_path = d / ("normals/" + std::to_string(i) + ".png");
    f.split = i == 2 ? "val" : "train";
    c.frames.push_back(f);
  }
  write_capture(c, d / "transforms.json");
  ReadOptions o;
  o.require_files = false;  // only the JSON was written
  const Capture back = read_capture(d, o);
  std::string why;
  EXPECT_TRUE(same_capture(c, back, &why)) << why;
  EXPECT_EQ(back.frames[0].intrinsics.model, CameraModel::kPinhole);
}

TEST(WriteCapture, FailedWriteLeavesTheOldFile) {
  const fs::path d = make_nerfstudio_capture("w_fail", 3);
  const std::string before = read_file(d / "transforms.json");
  Capture c = read_capture(d);
  c.frames[1].c2w_gl(0, 0) = std::nan("");
  EXPECT_THROW(write_capture(c, d / "transforms.json"), InputError);
  c = read_capture(d);
  c.frames[1].split = "holdout";
  EXPECT_THROW(write_capture(c, d / "transforms.json"), InputError);
  EXPECT_EQ(read_file(d / "transforms.json"), before);
}

// ---------- Axes ----------

TEST(Axes, OpenGlAndOpenCvCameraFrames) {
  // A camera at (0, 0, 2) looking at the origin with world +y up in the image.
  Eigen::Matrix4d c2w_gl = Eigen::Matrix4d::Identity();
  c2w_gl(2, 3) = 2.0;
  Frame f;
  f.c2w_gl = c2w_gl;
  f.intrinsics = {100, 80, 50, 50, 50, 40};
  const Eigen::Matrix4d c2w_cv = f.c2w_cv();
  EXPECT_TRUE(c2w_cv.isApprox(c2w_gl * Eigen::Vector4d(1, -1, -1, 1).asDiagonal().toDenseMatrix()));
  EXPECT_TRUE(gl_from_cv(c2w_cv).isApprox(c2w_gl));
  auto project = [&](const Eigen::Vector3d& p_W) {
    const Eigen::Vector4d p_C = c2w_cv.inverse() * p_W.homogeneous();  // OpenCV camera axes
    EXPECT_GT(p_C.z(), 0) << "point must be in front of the camera";
    const Intrinsics& k = f.intrinsics;
    return Eigen::Vector2d(k.fx * p_C.x() / p_C.z() + k.cx, k.fy * p_C.y() / p_C.z() + k.cy);
  };
  EXPECT_TRUE(project({0, 0, 0}).isApprox(Eigen::Vector2d(50, 40)));  // the look-at point: principal point
  EXPECT_GT(project({0.2, 0, 0}).x(), 50);   // world +x is image right
  EXPECT_LT(project({0, 0.2, 0}).y(), 40);   // world +y is image up (smaller v)
  // The OpenGL camera looks down its -z: the origin is at -2 along camera z.
  const Eigen::Vector4d p_gl = c2w_gl.inverse() * Eigen::Vector4d(0, 0, 0, 1);
  EXPECT_DOUBLE_EQ(p_gl.z(), -2.0);
}

TEST(Axes, ReadKeepsTheFileConvention) {
  // transform_matrix in the file is OpenGL camera-to-world: read unchanged, no hidden conversion.
  const fs::path d = make_nerfstudio_capture("axes", 2);
  const Json j = Json::parse(read_file(d / "transforms.json"));
  const Capture c = read_capture(d);
  for (int r = 0; r < 4; ++r)
    for (int k = 0; k < 4; ++k) EXPECT_EQ(c.frames[1].c2w_gl(r, k), j["frames"][1]["transform_matrix"][r][k].get<double>());
  // The look-at fixture puts the origin in front of every camera, on the optical axis.
  const Eigen::Vector4d o_cv = c.frames[1].c2w_cv().inverse() * Eigen::Vector4d(0, 0, 0, 1);
  EXPECT_GT(o_cv.z(), 0);
  EXPECT_NEAR(o_cv.x(), 0, 1e-12);
  EXPECT_NEAR(o_cv.y(), 0, 1e-12);
}

// ---------- Bad input: one line naming file and frame ----------

// Rewrites the fixture's transforms.json after `edit`.
fs::path broken(const std::string& name, const std::function<void(Json&)>& edit, int n = 4) {
  const fs::path d = make_nerfstudio_capture(name, n);
  Json j = Json::parse(read_file(d / "transforms.json"));
  edit(j);
  write_json_atomic(d / "transforms.json", j);
  return d;
}

TEST(BadInput, MissingImageNamesFileAndFrame) {
  const fs::path d = make_nerfstudio_capture("bad_missing", 4);
  fs::remove(d / "images/frame_00003.png");
  const std::string msg = read_error<IoError>(d);
  EXPECT_THAT(msg, HasSubstr((d / "images/frame_00003.png").string()));
  EXPECT_THAT(msg, HasSubstr("frames[2]"));
  EXPECT_THAT(msg, HasSubstr("image not found"));
}

TEST(BadInput, MissingMaskNamesFileAndFrame) {
  const fs::path d = make_nerfstudio_capture("bad_mask", 4);
  fs::remove(d / "masks/frame_00002.png");
  const std::string msg = read_error<IoError>(d);
  EXPECT_THAT(msg, HasSubstr("masks/frame_00002.png: frames[1]: mask not found"));
}

TEST(BadInput, NanTransformWrittenByPython) {
  // Python's json.dump writes NaN as a bare token, which is not JSON.
  const fs::path d = make_nerfstudio_capture("bad_nan", 4);
  Json j = Json::parse(read_file(d / "transforms.json"));
  j["frames"][2]["transform_matrix"][1][3] = "@NAN@";
  std::string text = j.dump(4);
  text.replace(text.find("\"@NAN@\""), 7, "NaN");
  write_text(d / "transforms.json", text);
  const std::string msg = read_error<InputError>(d);
  EXPECT_THAT(msg, HasSubstr((d / "transforms.json").string() + ": frames[2].transform_matrix: contains NaN (row 1, column 3)"));
}

TEST(BadInput, NullInTransform) {
  const fs::path d = broken("bad_null", [](Json& j) { j["frames"][1]["transform_matrix"][0][0] = nullptr; });
  EXPECT_THAT(read_error<InputError>(d), HasSubstr("frames[1].transform_matrix: contains null (row 0, column 0)"));
}

TEST(BadInput, NonRigidTransform) {
  const fs::path d = broken("bad_scale", [](Json& j) {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) j["frames"][3]["transform_matrix"][r][c] = j["frames"][3]["transform_matrix"][r][c].get<double>() * 1.1;
  });
  const std::string msg = read_error<InputError>(d);
  EXPECT_THAT(msg, HasSubstr((d / "transforms.json").string() + ": frames[3].transform_matrix: not a rigid transform "
                             "(rotation not orthonormal, |R^T R - I| = 0.364)"));
}

TEST(BadInput, ReflectionAndBadLastRowAndShape) {
  const fs::path a = broken("bad_reflect", [](Json& j) {
    for (int r = 0; r < 3; ++r) j["frames"][0]["transform_matrix"][r][0] = -j["frames"][0]["transform_matrix"][r][0].get<double>();
  });
  EXPECT_THAT(read_error<InputError>(a), HasSubstr("frames[0].transform_matrix: not a rigid transform (rotation is a reflection, det R = -1)"));
  const fs::path b = broken("bad_row", [](Json& j) { j["frames"][1]["transform_matrix"][3] = {0, 0, 0.5, 1}; });
  EXPECT_THAT(read_error<InputError>(b), HasSubstr("frames[1].transform_matrix: not a rigid transform (last row is [0, 0, 0.5, 1]"));
  const fs::path c = broken("bad_shape", [](Json& j) { j["frames"][2]["transform_matrix"].erase(0); j["frames"][2]["transform_matrix"].erase(0); });
  EXPECT_THAT(read_error<InputError>(c), HasSubstr("frames[2].transform_matrix: expected a 4x4 matrix, got 2 rows"));
}

TEST(BadInput, MissingIntrinsics) {
  const fs::path d = broken("bad_intr", [](Json& j) {
    j.erase("fl_x");
    j.erase("fl_y");
    for (auto& f : j["frames"]) f.erase("fl_x"), f.erase("fl_y");
  });
  EXPECT_THAT(read_error<InputError>(d),
              HasSubstr((d / "transforms.json").string() + ": missing intrinsics: no fl_x, fl_y or camera_angle_x"));
  // Missing in one frame only (no top-level value to fall back on).
  const fs::path e = broken("bad_intr1", [](Json& j) {
    j.erase("fl_x");
    j.erase("fl_y");
    for (auto& f : j["frames"]) f["fl_x"] = 30.0;
    j["frames"][2].erase("fl_x");
  });
  EXPECT_THAT(read_error<InputError>(e), HasSubstr("frames[2]: missing intrinsics"));
}

TEST(BadInput, NonPositiveIntrinsics) {
  const fs::path d = broken("bad_fx", [](Json& j) { j["frames"][1]["fl_x"] = -3.0; });
  EXPECT_THAT(read_error<InputError>(d), HasSubstr("frames[1].fl_x: focal length must be positive (got -3)"));
  const fs::path e = broken("bad_w", [](Json& j) { j["w"] = 0; });
  EXPECT_THAT(read_error<InputError>(e), HasSubstr("transforms.json: w: must be positive (got 0)"));
}

TEST(BadInput, UnsupportedCameraModel) {
  const fs::path d = broken("bad_model", [](Json& j) { j["camera_model"] = "EQUIRECTANGULAR"; });
  EXPECT_THAT(read_error<InputError>(d), HasSubstr("camera_model: unsupported camera model 'EQUIRECTANGULAR'"));
}

TEST(BadInput, EmptyAndMissingFrames) {
  const fs::path d = broken("bad_empty", [](Json& j) { j["frames"] = Json::array(); });
  EXPECT_THAT(read_error<InputError>(d), HasSubstr((d / "transforms.json").string() + ": frames: empty frame list"));
  const fs::path e = broken("bad_noframes", [](Json& j) { j.erase("frames"); });
  EXPECT_THAT(read_error<InputError>(e), HasSubstr("transforms.json: frames: missing"));
  const fs::path f = broken("bad_nopath", [](Json& j) { j["frames"][1].erase("file_path"); });
  EXPECT_THAT(read_error<InputError>(f), HasSubstr("frames[1].file_path: missing"));
}

TEST(BadInput, DuplicateFrames) {
  const fs::path d = broken("bad_dup_file", [](Json& j) { j["frames"][3]["file_path"] = "./images/frame_00001.png"; });
  EXPECT_THAT(read_error<InputError>(d),
              HasSubstr("frames[3].file_path: same image as frames[0] (./images/frame_00001.png): duplicate frame"));
  const fs::path e = broken("bad_dup_pose", [](Json& j) { j["frames"][2]["transform_matrix"] = j["frames"][1]["transform_matrix"]; });
  EXPECT_THAT(read_error<InputError>(e), HasSubstr("frames[2].transform_matrix: same pose as frames[1]: duplicate frame"));
}

TEST(BadInput, MalformedJson) {
  const fs::path d = make_nerfstudio_capture("bad_json", 2);
  std::string text = read_file(d / "transforms.json");
  text.erase(text.rfind(']'));  // truncated file
  write_text(d / "transforms.json", text);
  const std::string msg = read_error<InputError>(d);
  EXPECT_THAT(msg, HasSubstr((d / "transforms.json").string() + ": malformed JSON: parse error at line"));
}

TEST(BadInput, FolderWithoutTransforms) {
  const fs::path d = fresh_dir("bad_nofile");
  EXPECT_THAT(read_error<IoError>(d), HasSubstr(d.string() + ": no transforms.json"));
  EXPECT_THAT(read_error<IoError>(d / "nothing_here"), HasSubstr("nothing_here: not found"));
}

TEST(BadInput, BlenderImageSizeUnknown) {
  // Blender files carry no size: with no image readable the size cannot be known.
  const fs::path d = fresh_dir("bad_blender_size");
  Json j;
  j["camera_angle_x"] = 0.5;
  j["frames"].push_back({{"file_path", "./train/r_0"}, {"transform_matrix", matrix_json(Eigen::Matrix4d::Identity())}});
  write_json_atomic(d / "transforms_train.json", j);
  ReadOptions o;
  o.require_files = false;
  const std::string msg = read_error<IoError>(d, o);
  EXPECT_THAT(msg, HasSubstr((d / "train/r_0.png").string() + ": frames[0]: image size unknown"));
}

TEST(BadInput, LenientReadReportsEveryStructuralProblem) {
  const fs::path d = broken("lenient", [](Json& j) {
    j["frames"][0]["transform_matrix"][0][0] = 5.0;
    j["frames"][1]["fl_x"] = -1.0;
    j["frames"][2].erase("file_path");
    j["frames"][3]["transform_matrix"] = j["frames"][4]["transform_matrix"];
  }, 5);
  ReadReport r;
  const Capture c = read_capture_lenient(d, {}, &r);
  EXPECT_EQ(c.frames.size(), 5u);  // bad frames are kept so indices match the file
  int errors = 0;
  for (const auto& p : r.problems) errors += p.severity == Severity::kError;
  EXPECT_EQ(errors, 4);
  std::string all;
  for (const auto& p : r.problems) all += p.message + "\n";
  EXPECT_THAT(all, HasSubstr("frames[0].transform_matrix: not a rigid transform"));
  EXPECT_THAT(all, HasSubstr("frames[1].fl_x: focal length must be positive"));
  EXPECT_THAT(all, HasSubstr("frames[2].file_path: missing"));
  EXPECT_THAT(all, HasSubstr("frames[4].transform_matrix: same pose as frames[3]"));
}

}  // namespace
}  // namespace pong::capture
