// End to end through the `pong` binary: capture render -> reconstruct fit -> eval -> render.
#include <gtest/gtest.h>

#include "datasets/core/json_io.h"
#include "reconstruct/fit.h"
#include "reconstruct/grid_io.h"
#include "tests/reconstruct/fixtures.h"
#include "tests/tools/run_binary.h"

namespace pong::reconstruct {
namespace {

TEST(Binary, FitEvalRender) {
  const fs::path root = testing::temp_dir("binary");
  const fs::path cap = root / "capture", out = root / "recon", views = root / "views";
  auto r = pong::testing::run_pong("capture render sphere --resolution 48 --views 16 --size 48x48 --no-table -q --out " +
                                   cap.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = pong::testing::run_pong("reconstruct fit " + cap.string() + " --out " + out.string() +
                              " --resolution 32 --levels 2 --rays 4096 --solves 2 --iterations 20");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("[reconstruct] level 2/2 (32^3)"), std::string::npos) << r.output;  // progress
  EXPECT_NE(r.output.find("left"), std::string::npos);
  for (const char* f : {"grid.npy", "grid.json", "metrics.json", "renders/frame_0008.png", "renders/frame_0008_depth.png",
                        "renders/frame_0008_opacity.png"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  const JsonReader m = JsonReader::from_file(out / "metrics.json");
  const double psnr = m.at("heldout").at("psnr_db").number();
  EXPECT_GT(psnr, 22.0);
  EXPECT_EQ(m.at("heldout_views").integer(), 2);  // frames 0 and 8
  EXPECT_GT(m.at("peak_rss_bytes").integer(), 0);
  // The render's depth maps are the simulated stereo camera's: --depth-weight auto trains on them.
  EXPECT_EQ(m.at("fit").at("loss").at("depth").number(), kAutoDepthWeight);
  EXPECT_EQ(m.at("fit").at("loss").at("depth_spread").number(), kAutoDepthSpread);  // auto: with the depth term
  // eval agrees with what fit measured on the same held-out frames.
  r = pong::testing::run_pong("reconstruct eval " + out.string() + " " + cap.string() + " --out " +
                              (root / "eval.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NEAR(JsonReader::from_file(root / "eval.json").at("psnr_db").number(), psnr, 1e-9);
  // Novel views from any camera.
  r = pong::testing::run_pong("reconstruct render " + out.string() + " --orbit 3 --size 40x30 --capture " +
                              cap.string() + " --frames 1,2 --out " + views.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f : {"orbit_000.png", "orbit_002_depth.png", "orbit_001_opacity.png", "frame_0002.png"})
    EXPECT_TRUE(fs::exists(views / f)) << f;
  // A damaged grid is refused with one line.
  fs::resize_file(out / "grid.npy", fs::file_size(out / "grid.npy") - 8);
  r = pong::testing::run_pong("reconstruct render " + out.string() + " --orbit 1 --out " + (root / "v2").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_EQ(pong::testing::line_count(r.output), 1) << r.output;
  EXPECT_NE(r.output.find("truncated"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(root / "v2"));
  // The LM solver has no distortion term: without --distortion it runs with weight 0 (recorded).
  r = pong::testing::run_pong("reconstruct fit " + cap.string() + " --out " + (root / "lm").string() +
                              " --resolution 16 --levels 1 --solver lm --rays 512 --solves 1 --iterations 2 -q");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const JsonReader lm = JsonReader::from_file(root / "lm" / "metrics.json");
  EXPECT_EQ(lm.at("fit").at("solver").string(), "lm");
  EXPECT_EQ(lm.at("fit").at("loss").at("distortion").number(), 0.0);
  EXPECT_EQ(lm.at("fit").at("loss").at("depth").number(), 0.0);  // auto: the LM residuals have no depth term
  EXPECT_EQ(lm.at("fit").at("loss").at("depth_spread").number(), 0.0);
  EXPECT_GT(JsonReader::from_file(out / "grid.json").at("fit").at("loss").at("distortion").number(), 0.0);
}

}  // namespace
}  // namespace pong::reconstruct
