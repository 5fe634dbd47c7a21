// capture/check.{h,cpp}: every problem reported, one line each, naming file and frame.
#include "capture/check.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "capture/image.h"
#include "datasets/core/files.h"
#include "io_fixtures.h"

namespace pong::capture {
namespace {

using namespace testing;  // NOLINT: the fixtures
using ::testing::HasSubstr;
using ::testing::Not;

std::string all_lines(const CheckReport& r) {
  std::string s;
  for (const auto& p : r.problems) s += CheckReport::format(p) + "\n";
  return s;
}

// Problems of one severity that mention `needle`.
int count(const CheckReport& r, Severity s, const std::string& needle) {
  int n = 0;
  for (const auto& p : r.problems) n += p.severity == s && p.message.find(needle) != std::string::npos;
  return n;
}

TEST(Check, CleanCaptureHasNoProblems) {
  const fs::path d = make_clean_capture("chk_clean");
  const CheckReport r = check_capture(d);
  EXPECT_TRUE(r.ok()) << all_lines(r);
  EXPECT_EQ(r.problems.size(), 0u) << all_lines(r);
  EXPECT_EQ(r.num_frames, 12);
  EXPECT_EQ(r.summary(), d.string() + ": 12 frames, 0 errors, 0 warnings");
}

TEST(Check, InspectsTheTrueDepthMapsToo) {
  // Synthetic captures with depth noise keep the exact maps as pong_true_depth_file_path: checked
  // like depth_file_path (capture/synthetic.h).
  const fs::path d = make_clean_capture("chk_true_depth", 12);
  Json j = Json::parse(read_file(d / "transforms.json"));
  write_test_depth(d / "true_depth_2.png", 32, 26);
  j["frames"][2]["pong_true_depth_file_path"] = "true_depth_2.png";  // wrong size
  j["frames"][3]["pong_true_depth_file_path"] = "true_depth_3.png";  // missing
  write_test_depth(d / "true_depth_4.png", 32, 24);
  j["frames"][4]["pong_true_depth_file_path"] = "true_depth_4.png";  // fine
  write_json_atomic(d / "transforms.json", j);
  const CheckReport r = check_capture(d);
  const std::string lines = all_lines(r);
  EXPECT_EQ(r.errors(), 2) << lines;
  EXPECT_THAT(lines, HasSubstr((d / "true_depth_2.png").string() +
                               ": frames[2]: true depth map is 32x26 but the intrinsics say 32x24"));
  EXPECT_THAT(lines, HasSubstr((d / "true_depth_3.png").string() + ": frames[3]: true depth map not found"));
}

TEST(Check, ReportsEveryProblemWithFileAndFrame) {
  const fs::path d = make_clean_capture("chk_all", 12);
  const int w = 32, h = 24;
  Json j = Json::parse(read_file(d / "transforms.json"));
  fs::remove(d / "images/frame_00002.png");                                   // frame 1: missing image
  write_text(d / "images/frame_00003.png", "this is not a png");              // frame 2: unreadable
  write_test_image(d / "images/frame_00004.png", w + 8, h, 3);                // frame 3: wrong size
  j["frames"][4]["transform_matrix"][0][1] = "NaN";                           // frame 4: NaN (as quoted token)
  j["frames"][5]["transform_matrix"][0][0] = 2.0;                             // frame 5: not rigid
  write_test_image(d / "masks/frame_00007.png", w / 2, h / 2, 1);             // frame 6: mask wrong size
  fs::remove(d / "masks/frame_00008.png");                                    // frame 7: mask missing
  write_test_image(d / "depth/frame_00009.png", w, h, 1);                     // frame 8: 8-bit depth
  j["frames"][9]["file_path"] = "images/frame_00001.png";                     // frame 9: same image as frame 0
  j["frames"][10]["transform_matrix"] = j["frames"][0]["transform_matrix"];   // frame 10: same pose as frame 0
  write_test_depth(d / "depth/frame_00012.png", w, h + 2);                    // frame 11: depth wrong size
  write_json_atomic(d / "transforms.json", j);

  const CheckReport r = check_capture(d);
  const std::string lines = all_lines(r);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.errors(), 11) << lines;
  const std::string json = (d / "transforms.json").string();
  auto has = [&](const std::string& s) { EXPECT_THAT(lines, HasSubstr(s)); };
  has("error: " + (d / "images/frame_00002.png").string() + ": frames[1]: image not found");
  has("error: " + (d / "images/frame_00003.png").string() + ": frames[2]: cannot decode image");
  has("error: " + (d / "images/frame_00004.png").string() + ": frames[3]: image is 40x24 but the intrinsics say 32x24 (w x h)");
  has("error: " + json + ": frames[4].transform_matrix: contains NaN (row 0, column 1)");
  has("error: " + json + ": frames[5].transform_matrix: not a rigid transform (rotation not orthonormal");
  has("error: " + (d / "masks/frame_00007.png").string() + ": frames[6]: mask is 16x12 but the intrinsics say 32x24");
  has("error: " + (d / "masks/frame_00008.png").string() + ": frames[7]: mask not found");
  has("error: " + (d / "depth/frame_00009.png").string() +
      ": frames[8]: depth map must be a 16-bit single-channel image (got 8-bit, 1 channel(s))");
  has("error: " + json + ": frames[9].file_path: same image as frames[0]");
  has("error: " + json + ": frames[10].transform_matrix: same pose as frames[0]: duplicate frame");
  has("error: " + (d / "depth/frame_00012.png").string() + ": frames[11]: depth map is 32x26 but the intrinsics say 32x24");
  // Every problem is one line and names its frame.
  for (const auto& p : r.problems) {
    EXPECT_EQ(p.message.find('\n'), std::string::npos);
    if (p.severity == Severity::kError) {
      EXPECT_GE(p.frame, 0) << p.message;
    }
  }
  EXPECT_EQ(r.summary(), d.string() + ": 12 frames, 11 errors, " + std::to_string(r.warnings()) + " warning" +
                             (r.warnings() == 1 ? "" : "s"));
}

TEST(Check, MalformedJsonIsOneError) {
  const fs::path d = fresh_dir("chk_json");
  write_text(d / "transforms.json", "{\"frames\": [ {\"file_path\": \"a.png\", }\n");
  const CheckReport r = check_capture(d);
  ASSERT_EQ(r.problems.size(), 1u) << all_lines(r);
  EXPECT_EQ(r.errors(), 1);
  EXPECT_THAT(r.problems[0].message, HasSubstr((d / "transforms.json").string() + ": malformed JSON: parse error at line 1"));
}

TEST(Check, MissingFolderIsOneError) {
  const CheckReport r = check_capture("/nonexistent/pong/capture");
  ASSERT_EQ(r.problems.size(), 1u);
  EXPECT_THAT(r.problems[0].message, HasSubstr("/nonexistent/pong/capture: not found"));
}

TEST(Check, EmptyFramesAndMissingIntrinsics) {
  const fs::path a = make_clean_capture("chk_empty", 2);
  Json j = Json::parse(read_file(a / "transforms.json"));
  j["frames"] = Json::array();
  write_json_atomic(a / "transforms.json", j);
  const CheckReport ra = check_capture(a);
  EXPECT_EQ(ra.errors(), 1) << all_lines(ra);
  EXPECT_THAT(all_lines(ra), HasSubstr("frames: empty frame list"));

  const fs::path b = make_clean_capture("chk_nointr", 9);
  j = Json::parse(read_file(b / "transforms.json"));
  j.erase("fl_x");
  j.erase("fl_y");
  for (auto& f : j["frames"]) f.erase("fl_x"), f.erase("fl_y");
  write_json_atomic(b / "transforms.json", j);
  const CheckReport rb = check_capture(b);
  // One error for the file, not one per frame.
  EXPECT_EQ(count(rb, Severity::kError, "missing intrinsics"), 1) << all_lines(rb);
}

TEST(Check, Warnings) {
  const fs::path d = make_nerfstudio_capture("chk_warn", 4);
  Json j = Json::parse(read_file(d / "transforms.json"));
  j["cx"] = 100.0;  // outside the 32-pixel-wide image
  // Frame 2 at frame 1's centre, rotated: no parallax between them.
  Eigen::Matrix4d m = look_at_gl(Eigen::Vector3d(j["frames"][1]["transform_matrix"][0][3].get<double>(),
                                                 j["frames"][1]["transform_matrix"][1][3].get<double>(),
                                                 j["frames"][1]["transform_matrix"][2][3].get<double>()),
                                 Eigen::Vector3d(0.3, 0.2, 0.0));
  j["frames"][2]["transform_matrix"] = matrix_json(m);
  write_json_atomic(d / "transforms.json", j);
  const CheckReport r = check_capture(d);
  const std::string lines = all_lines(r);
  EXPECT_TRUE(r.ok()) << lines;
  EXPECT_THAT(lines, HasSubstr("warning: " + (d / "transforms.json").string() +
                               ": cx, cy: principal point (100, 11.8) lies outside the 32x24 image"));
  EXPECT_THAT(lines, HasSubstr("frames[2].transform_matrix: camera centre coincides with frames[1]'s"));
  EXPECT_THAT(lines, HasSubstr("only 4 frame(s): reconstruction needs at least 8 views"));
  EXPECT_THAT(lines, HasSubstr("pong_metres_per_unit: not given"));
  EXPECT_THAT(lines, HasSubstr("depth_unit_scale_factor: not given"));
}

TEST(Check, BlenderSplitLabelsNameTheSplitFile) {
  const fs::path d = fresh_dir("chk_blender");
  for (const char* split : {"train", "test"}) {
    Json j;
    j["camera_angle_x"] = 0.69;
    const auto poses = ring_poses(3, 4.0, split[1] == 'r' ? 1.0 : 2.0);
    for (int i = 0; i < 3; ++i) {
      const std::string stem = std::string(split) + "/r_" + std::to_string(i);
      write_test_image(d / (stem + ".png"), 20, 20, 4, i);
      j["frames"].push_back({{"file_path", "./" + stem}, {"transform_matrix", matrix_json(poses[i])}});
    }
    write_json_atomic(d / (std::string("transforms_") + split + ".json"), j);
  }
  fs::remove(d / "test/r_1.png");
  const CheckReport r = check_capture(d);
  EXPECT_EQ(r.num_frames, 6);
  EXPECT_EQ(r.errors(), 1) << all_lines(r);
  EXPECT_THAT(all_lines(r), HasSubstr((d / "test/r_1.png").string() + ": frames[1] of transforms_test.json: image not found"));
}

TEST(Check, AlphaMaskWithoutAlphaAndEmptyMask) {
  const fs::path d = make_clean_capture("chk_alpha", 8);
  Json j = Json::parse(read_file(d / "transforms.json"));
  j["frames"][0]["pong_mask_in_alpha"] = true;  // but the image is RGB
  write_json_atomic(d / "transforms.json", j);
  {
    // An all-zero mask for frame 3.
    ImageU8 m(32, 24, 1, 0);
    write_image_atomic(d / "masks/frame_00004.png", m);
  }
  const CheckReport r = check_capture(d);
  EXPECT_TRUE(r.ok()) << all_lines(r);
  EXPECT_EQ(count(r, Severity::kWarning, "frames[0]: the alpha channel should be the mask"), 1) << all_lines(r);
  EXPECT_EQ(count(r, Severity::kWarning, "frames[3]: mask is empty"), 1) << all_lines(r);
}

}  // namespace
}  // namespace pong::capture
