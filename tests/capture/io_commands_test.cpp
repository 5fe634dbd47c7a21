// The `pong capture check | info | undistort` commands through the binary (PONG_BINARY): exit codes,
// one-line messages, nothing written on failure. A separate test binary from capture_io_test so that
// the library tests build even while another stage keeps the `pong` link from succeeding.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>

#include "datasets/core/files.h"
#include "io_fixtures.h"

namespace pong::capture {
namespace {

using namespace testing;  // NOLINT: the fixtures
using ::testing::HasSubstr;

std::string pong() { return PONG_BINARY; }

TEST(CaptureCommands, CheckBadCaptureExitsNonZeroWithMessages) {
  const fs::path d = make_clean_capture("cli_bad", 9);
  fs::remove(d / "images/frame_00005.png");
  write_test_image(d / "masks/frame_00002.png", 10, 10, 1);
  std::string out;
  const int code = run_command(pong() + " capture check " + d.string(), &out);
  EXPECT_EQ(code, 2) << out;
  EXPECT_THAT(out, HasSubstr("error: " + (d / "images/frame_00005.png").string() + ": frames[4]: image not found"));
  EXPECT_THAT(out, HasSubstr("error: " + (d / "masks/frame_00002.png").string() + ": frames[1]: mask is 10x10"));
  EXPECT_THAT(out, HasSubstr(d.string() + ": 9 frames, 2 errors, 0 warnings"));
}

TEST(CaptureCommands, CheckCleanCaptureExitsZero) {
  const fs::path d = make_clean_capture("cli_good", 9);
  std::string out;
  EXPECT_EQ(run_command(pong() + " capture check " + (d / "transforms.json").string(), &out), 0) << out;
  EXPECT_THAT(out, HasSubstr("9 frames, 0 errors, 0 warnings"));
}

TEST(CaptureCommands, InfoAndUndistort) {
  const fs::path d = make_clean_capture("cli_info", 9);
  std::string out;
  ASSERT_EQ(run_command(pong() + " capture info " + d.string(), &out), 0) << out;
  EXPECT_THAT(out, HasSubstr("layout:      nerfstudio"));
  EXPECT_THAT(out, HasSubstr("frames:      9"));
  EXPECT_THAT(out, HasSubstr("OPENCV (k1 -0.05"));
  EXPECT_THAT(out, HasSubstr("scale:       1 metres per unit"));

  const fs::path out_dir = fresh_dir("cli_undist_out") / "u";
  ASSERT_EQ(run_command(pong() + " capture undistort " + d.string() + " --out " + out_dir.string(), &out), 0) << out;
  EXPECT_THAT(out, HasSubstr("undistorted 9 frame(s)"));
  ASSERT_EQ(run_command(pong() + " capture check " + out_dir.string(), &out), 0) << out;
  ASSERT_EQ(run_command(pong() + " capture info " + out_dir.string(), &out), 0) << out;
  EXPECT_THAT(out, HasSubstr("distortion:  0 of 9 frames"));
}

TEST(CaptureCommands, ErrorsAreOneLineWithNonZeroExit) {
  const fs::path d = make_clean_capture("cli_err", 9);
  Json j = Json::parse(read_file(d / "transforms.json"));
  j["frames"][3]["transform_matrix"][1][1] = 3.0;
  write_json_atomic(d / "transforms.json", j);
  std::string out;
  const int code = run_command(pong() + " capture info " + d.string(), &out);
  EXPECT_NE(code, 0);
  EXPECT_THAT(out, HasSubstr("pong: error: " + (d / "transforms.json").string() + ": frames[3].transform_matrix: not a rigid transform"));
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;
  // undistort refuses it too and writes nothing: a new folder is not created, an earlier one is kept.
  const fs::path parent = fresh_dir("cli_err_out");
  EXPECT_NE(run_command(pong() + " capture undistort " + d.string() + " --out " + (parent / "new").string(), &out), 0);
  EXPECT_FALSE(fs::exists(parent / "new"));
  write_text(parent / "old/earlier.txt", "earlier");
  fs::remove(d / "images/frame_00002.png");
  j["frames"][3]["transform_matrix"] = matrix_json(ring_poses(9)[3]);
  write_json_atomic(d / "transforms.json", j);
  EXPECT_EQ(run_command(pong() + " capture undistort " + d.string() + " --out " + (parent / "old").string(), &out), 3);
  EXPECT_THAT(out, HasSubstr("pong: error: " + (d / "images/frame_00002.png").string() + ": frames[1]: image not found"));
  EXPECT_EQ(read_file(parent / "old/earlier.txt"), "earlier");
  EXPECT_EQ(std::distance(fs::directory_iterator(parent), fs::directory_iterator()), 1);  // no staging left
}

// `capture render` simulates the stereo depth camera by default (depth_file_path -> sensor_depth/, the
// exact maps kept as pong_true_depth_file_path); --exact-depth writes the renderer's depth there instead;
// contradictory depth flags are refused in one line.
TEST(CaptureCommands, RenderSimulatesTheDepthCameraByDefault) {
  const fs::path d = fresh_dir("render_depth");
  const std::string render = pong() + " capture render sphere --resolution 24 --views 4 --size 24x24 -q --out ";
  std::string out;
  ASSERT_EQ(run_command(render + (d / "noisy").string(), &out), 0) << out;
  Json j = Json::parse(read_file(d / "noisy" / "transforms.json"));
  EXPECT_THAT(j["frames"][0]["depth_file_path"].get<std::string>(), HasSubstr("sensor_depth/"));
  EXPECT_TRUE(j["frames"][0].contains("pong_true_depth_file_path"));
  ASSERT_EQ(run_command(render + (d / "exact").string() + " --exact-depth", &out), 0) << out;
  j = Json::parse(read_file(d / "exact" / "transforms.json"));
  EXPECT_THAT(j["frames"][0]["depth_file_path"].get<std::string>(), Not(HasSubstr("sensor_depth/")));
  EXPECT_FALSE(j["frames"][0].contains("pong_true_depth_file_path"));
  ASSERT_EQ(run_command(render + (d / "none").string() + " --no-depth", &out), 0) << out;  // no maps: no noise either
  EXPECT_FALSE(Json::parse(read_file(d / "none" / "transforms.json"))["frames"][0].contains("depth_file_path"));
  for (const std::string bad : {" --depth-noise --exact-depth", " --depth-noise --no-depth"}) {
    EXPECT_NE(run_command(render + (d / "bad").string() + bad, &out), 0) << bad;
    EXPECT_THAT(out, HasSubstr("--depth-noise")) << bad;
    EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << bad << ": " << out;
    EXPECT_FALSE(fs::exists(d / "bad")) << bad;
  }
}

TEST(CaptureCommands, CheckMalformedJsonIsOneError) {
  const fs::path d = fresh_dir("cli_json");
  write_text(d / "transforms.json", "{\"frames\": [\n");
  std::string out;
  EXPECT_EQ(run_command(pong() + " capture check " + d.string(), &out), 2) << out;
  EXPECT_THAT(out, HasSubstr("error: " + (d / "transforms.json").string() + ": malformed JSON"));
  EXPECT_THAT(out, HasSubstr(": 0 frames, 1 error, 0 warnings"));
}

TEST(CaptureCommands, HelpTexts) {
  for (const char* sub : {"check", "info", "undistort"}) {
    std::string out;
    EXPECT_EQ(run_command(pong() + " capture " + sub + " --help", &out), 0) << out;
    EXPECT_THAT(out, HasSubstr("capture")) << sub;
  }
}

}  // namespace
}  // namespace pong::capture
