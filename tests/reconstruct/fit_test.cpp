// Fitting tiny synthetic captures: quality reached, determinism, coarse to fine.
#include <gtest/gtest.h>

#include "capture/transforms.h"
#include "reconstruct/fit.h"
#include "reconstruct/render.h"
#include "tests/reconstruct/fixtures.h"

namespace pong::reconstruct {
namespace {

TEST(Fit, TinySphereReachesHeldOutPsnr) {
  const capture::Capture cap = capture::read_capture(testing::tiny_capture("sphere", 24, 64));
  const Dataset data = load_dataset(cap, {});
  ASSERT_EQ(data.test.size(), 3u);  // frames 0, 8, 16
  ASSERT_TRUE(data.has_masks);
  const FitResult r = fit(data, testing::fast_options(32));
  EXPECT_EQ(r.grid.dims.maxCoeff(), 33);
  EXPECT_NE(r.bounds.source.find("visual hull"), std::string::npos);
  const EvalResult e = evaluate_views(r.grid, r.occupancy, [&] {
    MarchOptions m;
    m.background = r.background;
    return m;
  }(), data.test, 2);
  // Measured 29-30 dB on this capture; 26 dB leaves room for numeric differences across machines
  // while failing on any broken gradient / occupancy (an empty or blurry field gives < 20 dB).
  EXPECT_GT(e.psnr, 26.0);
  EXPECT_GT(e.ssim, 0.9);
  EXPECT_GT(e.psnr_object, 18.0);
  // Training loss goes down over the solves.
  ASSERT_GE(r.solves.size(), 4u);
  EXPECT_LT(r.solves.back().loss, r.solves.front().loss);
}

TEST(Fit, DeterministicForFixedThreadCount) {
  const capture::Capture cap = capture::read_capture(testing::tiny_capture("sphere", 24, 64));
  const Dataset data = load_dataset(cap, {});
  FitOptions o = testing::fast_options(16);
  o.rays = {4096, 4096};
  o.iterations = {10, 10};
  const FitResult a = fit(data, o), b = fit(data, o);
  EXPECT_EQ(a.grid.data, b.grid.data);
  o.seed = 1;
  const FitResult c = fit(data, o);
  EXPECT_NE(a.grid.data, c.grid.data);  // the seed does choose the rays
}

}  // namespace
}  // namespace pong::reconstruct
