// Bad captures: one-line InputErrors naming the file / frame, and no output folder left behind.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "capture/image.h"
#include "capture/synthetic.h"
#include "capture/transforms.h"
#include "datasets/core/error.h"
#include "datasets/core/files.h"
#include "datasets/core/json_io.h"
#include "datasets/object.h"
#include "reconstruct/fit.h"
#include "tests/reconstruct/fixtures.h"
#include "tests/tools/run_binary.h"

namespace pong::reconstruct {
namespace {

fs::path copy_capture(const std::string& name) {
  const fs::path dst = testing::temp_dir(name) / "capture";
  fs::copy(testing::tiny_capture("sphere", 24, 64), dst, fs::copy_options::recursive);
  return dst;
}

// Runs the fit through the binary (with `flags` added): it must fail with exit code 2 (InputError),
// one line that contains `expect`, and no output folder.
void expect_refused(const fs::path& capture, const std::string& expect, const std::string& flags = "") {
  const fs::path out = capture.parent_path() / "fit_out";
  const auto r = pong::testing::run_pong("reconstruct fit " + capture.string() + " --out " + out.string() +
                                         " --resolution 16 --levels 1 -q" + (flags.empty() ? "" : " " + flags));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_EQ(pong::testing::line_count(r.output), 1) << r.output;
  EXPECT_NE(r.output.find(expect), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
  for (const auto& e : fs::directory_iterator(capture.parent_path()))  // no staging folder left either
    EXPECT_EQ(e.path().filename().string().find("fit_out"), std::string::npos) << e.path();
}

TEST(BadInput, TooFewViews) {
  datasets::BuiltinOptions bo;
  bo.resolution = 32;
  capture::SyntheticOptions o;
  o.plan.views = 6;
  o.plan.width = o.plan.height = 32;
  o.render.table = false;
  o.quiet = true;
  const fs::path dir = testing::temp_dir("few") / "capture";
  capture::render_synthetic_capture(datasets::make_builtin_object("sphere", bo), o, dir);
  try {
    load_dataset(capture::read_capture(dir), {});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("5 training views"), std::string::npos) << e.what();
  }
  expect_refused(dir, "at least 8 are needed");
}

TEST(BadInput, CamerasThatDoNotSeeTheBox) {
  const fs::path cap = copy_capture("blind");
  Json j = Json::parse(read_file(cap / "transforms.json"));
  j["pong_workspace_min"] = {5.0, 5.0, 5.0};
  j["pong_workspace_max"] = {5.1, 5.1, 5.1};
  write_json_atomic(cap / "transforms.json", j);
  expect_refused(cap, "camera does not see the bounding box");
}

TEST(BadInput, AllBlackAndSaturatedImages) {
  const fs::path cap = copy_capture("black");
  capture::write_image_atomic(cap / "images" / "frame_0003.png", capture::ImageU8(64, 64, 3, 0));
  expect_refused(cap, "frame_0003.png: frames[3]: image is all black");
  const fs::path cap2 = copy_capture("white");
  capture::write_image_atomic(cap2 / "images" / "frame_0005.png", capture::ImageU8(64, 64, 3, 255));
  expect_refused(cap2, "frames[5]: image is saturated");
}

TEST(BadInput, MismatchedMasks) {
  const fs::path cap = copy_capture("mask_size");
  capture::write_image_atomic(cap / "masks" / "frame_0002.png", capture::ImageU8(32, 32, 1, 255));
  expect_refused(cap, "frame_0002.png: frames[2]: mask is 32x32 but the image is 64x64");
  // A mask on some frames only.
  const fs::path cap2 = copy_capture("mask_some");
  Json j = Json::parse(read_file(cap2 / "transforms.json"));
  j["frames"][4].erase("mask_path");
  write_json_atomic(cap2 / "transforms.json", j);
  expect_refused(cap2, "frames[4]: mismatched masks");
  // An empty mask: the object is not in the view although the poses say it is.
  const fs::path cap3 = copy_capture("mask_empty");
  capture::write_image_atomic(cap3 / "masks" / "frame_0006.png", capture::ImageU8(64, 64, 1, 0));
  expect_refused(cap3, "frames[6]: mask is empty");
}

TEST(BadInput, BadDistortionWeight) {
  FitOptions o;
  o.loss.distortion = 0.01;
  EXPECT_NO_THROW(o.check());
  for (double bad : {-0.1, std::nan(""), std::numeric_limits<double>::infinity()}) {
    o.loss.distortion = bad;
    EXPECT_THROW(o.check(), InputError) << bad;
  }
  o.loss.distortion = 0.01;
  o.solver = Solver::kLmCgnr;  // the LM residuals have no distortion term
  try {
    o.check();
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("distortion: not available with the lm solver"), std::string::npos) << e.what();
  }
  // Through the binary: one line, exit code 2, no output.
  const fs::path cap = copy_capture("distortion");
  const fs::path out = cap.parent_path() / "fit_out";
  expect_refused(cap, "distortion: weight must be finite and non-negative", "--distortion -1");
  // Asked for explicitly with LM: refused (without --distortion, LM runs with 0, tests/reconstruct binary_test).
  const auto lm = pong::testing::run_pong("reconstruct fit " + cap.string() + " --out " + out.string() +
                                          " --resolution 16 --levels 1 --solver lm --distortion 0.1 -q");
  EXPECT_EQ(lm.exit_code, 2) << lm.output;
  EXPECT_NE(lm.output.find("distortion: not available with the lm solver"), std::string::npos) << lm.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST(BadInput, BadLaplacianWeight) {
  FitOptions o;
  o.laplacian_density = 1e-3;
  EXPECT_NO_THROW(o.check());
  for (double bad : {-1e-3, std::nan(""), std::numeric_limits<double>::infinity()}) {
    o.laplacian_density = bad;
    EXPECT_THROW(o.check(), InputError) << bad;
  }
  o.laplacian_density = 1e-3;
  o.loss.distortion = 0;
  o.solver = Solver::kLmCgnr;  // the LM residuals have no Laplacian term
  try {
    o.check();
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("laplacian_density: not available with the lm solver"), std::string::npos)
        << e.what();
  }
  // Through the binary: one line, exit code 2, no output.
  expect_refused(copy_capture("laplacian"), "laplacian_density: weight must be finite and non-negative", "--laplacian-density -1");
}

TEST(BadInput, BadDepthWeightAndDepthMaps) {
  // Through the binary: one line, exit code 2, no output.
  expect_refused(copy_capture("depth_neg"), "depth: weight must be finite and non-negative", "--depth-weight -1");
  expect_refused(copy_capture("depth_lm"), "depth: not available with the lm solver", "--depth-weight 1 --solver lm");
  expect_refused(copy_capture("depth_word"), "--depth-weight (a number or auto): 'much' is not a number", "--depth-weight much");
  expect_refused(copy_capture("spread_neg"), "depth_spread: weight must be finite and non-negative", "--depth-spread -1");
  expect_refused(copy_capture("spread_lm"), "depth_spread: not available with the lm solver",
                 "--depth-weight 0 --depth-spread 1 --solver lm");
  expect_refused(copy_capture("spread_word"), "--depth-spread (a number or auto): 'wide' is not a number", "--depth-spread wide");
  expect_refused(copy_capture("spread_none"), "depth_spread: weight 1.000000 but no training view has a depth map",
                 "--depth-spread 1");
  // The tiny capture has no depth maps: the term has nothing to train on when asked for...
  expect_refused(copy_capture("depth_none"), "no training view has a depth map", "--depth-weight 1");
  // ... and the default (auto) fits it without the term.
  const fs::path cap0 = copy_capture("depth_auto");
  const auto fit0 = pong::testing::run_pong("reconstruct fit " + cap0.string() + " --out " + (cap0.parent_path() / "fit").string() +
                                            " --resolution 16 --levels 1 --rays 512 --solves 1 --iterations 2 -q");
  ASSERT_EQ(fit0.exit_code, 0) << fit0.output;
  EXPECT_EQ(JsonReader::from_file(cap0.parent_path() / "fit" / "metrics.json").at("fit").at("loss").at("depth").number(), 0.0);
  EXPECT_EQ(JsonReader::from_file(cap0.parent_path() / "fit" / "metrics.json").at("fit").at("loss").at("depth_spread").number(), 0.0);
  // A training view's depth map of the wrong size is named (frame 3 is a training view).
  const fs::path cap = testing::temp_dir("depth_size") / "capture";
  fs::copy(testing::tiny_capture("sphere", 24, 64, true), cap, fs::copy_options::recursive);
  capture::write_image_atomic(cap / "depth" / "frame_0003.png", capture::ImageU16(32, 32, 1));
  expect_refused(cap, "frame_0003.png: frames[3]: depth map is 32x32 but the image is 64x64", "--depth-weight 1");
}

TEST(BadInput, ResolutionThatDoesNotFitInMemory) {
  const fs::path cap = copy_capture("memory");
  const fs::path out = cap.parent_path() / "fit_out";
  const auto r = pong::testing::run_pong("reconstruct fit " + cap.string() + " --out " + out.string() +
                                         " --resolution 128 --memory-limit 0.05 -q");
  EXPECT_EQ(r.exit_code, 5) << r.output;  // ResourceError
  EXPECT_EQ(pong::testing::line_count(r.output), 1) << r.output;
  EXPECT_NE(r.output.find("resolution 128: estimated peak memory"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace pong::reconstruct
