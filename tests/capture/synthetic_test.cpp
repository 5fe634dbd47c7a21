#include "capture/synthetic.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>

#include "capture/image.h"
#include "capture/transforms.h"
#include "datasets/core/error.h"
#include "datasets/core/files.h"
#include "test_meshes.h"

namespace pong::capture {
namespace {

datasets::Object sphere_object() {
  datasets::Object o;
  o.name = "test_sphere";
  o.mesh = testing::icosphere({0, 0, 0.04}, 0.04, 4);
  o.mesh.colors.resize(o.mesh.num_vertices(), 3);
  for (Eigen::Index i = 0; i < o.mesh.num_vertices(); ++i)  // stripes, so the texture is not flat
    o.mesh.colors.row(i) = std::sin(300 * o.mesh.vertices(i, 2)) > 0 ? Eigen::RowVector3f(0.8f, 0.2f, 0.1f)
                                                                      : Eigen::RowVector3f(0.1f, 0.3f, 0.8f);
  o.mass_kg = 0.1;
  return o;
}

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("pong_synth_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

SyntheticOptions small_options() {
  SyntheticOptions o;
  o.plan.views = 8;
  o.plan.elevations_deg = {20, 50};
  o.plan.width = 64;
  o.plan.height = 48;
  o.quiet = true;
  return o;
}

TEST(Synthetic, WritesACaptureThatReadsBackWithMatchingFiles) {
  const fs::path out = temp_dir("roundtrip");
  const auto obj = sphere_object();
  const auto s = render_synthetic_capture(obj, small_options(), out);
  EXPECT_EQ(s.views, 8);
  const Capture cap = read_capture(out);
  ASSERT_EQ(cap.frames.size(), 8u);
  EXPECT_TRUE(cap.workspace.has_value());
  EXPECT_TRUE(cap.workspace->contains(Eigen::Vector3d(0, 0, 0.04)));
  for (const auto& f : cap.frames) {
    const ImageU8 rgb = read_image(f.image_path, 3);
    EXPECT_EQ(rgb.width, 64);
    EXPECT_EQ(rgb.height, 48);
    ASSERT_TRUE(f.mask_path && f.depth_path && f.normal_path);
    const ImageU8 mask = read_image(*f.mask_path, 1);
    const ImageU16 depth = read_image_u16(*f.depth_path);
    long object_px = 0;
    for (int y = 0; y < 48; ++y)
      for (int x = 0; x < 64; ++x) {
        object_px += mask.at(x, y) == 255;
        // Object pixels have depth between the near and far side of the sphere.
        if (mask.at(x, y) == 255) {
          const double d = depth.at(x, y) * cap.depth_unit_scale;
          const double dist = (f.camera_centre() - Eigen::Vector3d(0, 0, 0.04)).norm();
          EXPECT_GT(d, dist - 0.0401);
          EXPECT_LT(d, dist);
        }
      }
    EXPECT_GT(object_px, 200);  // the auto radius makes the object fill a good part of the image
  }
  fs::remove_all(out);
}

TEST(Synthetic, SameSeedSameFilesOtherSeedOtherNoise) {
  auto o = small_options();
  o.render.image_noise_sigma = 3;
  o.pose_noise_rot_deg = 0.5;
  o.seed = 11;
  const auto obj = sphere_object();
  const fs::path a = temp_dir("seed_a"), b = temp_dir("seed_b"), c = temp_dir("seed_c");
  render_synthetic_capture(obj, o, a);
  render_synthetic_capture(obj, o, b);
  o.seed = 12;
  render_synthetic_capture(obj, o, c);
  EXPECT_EQ(read_file(a / "images/frame_0003.png"), read_file(b / "images/frame_0003.png"));
  EXPECT_EQ(read_file(a / "transforms.json"), read_file(b / "transforms.json"));
  EXPECT_NE(read_file(a / "images/frame_0003.png"), read_file(c / "images/frame_0003.png"));
  EXPECT_NE(read_file(a / "transforms.json"), read_file(c / "transforms.json"));
  // Pose noise: the written poses differ from the true ones, which are recorded.
  const auto meta = JsonReader::from_file(a / "synthetic.json");
  EXPECT_EQ(meta.at("true_poses").items().size(), 8u);
  for (const auto& d : {a, b, c}) fs::remove_all(d);
}

TEST(Synthetic, AFailedRenderLeavesTheEarlierCaptureIntact) {
  const fs::path out = temp_dir("atomic");
  const auto obj = sphere_object();
  render_synthetic_capture(obj, small_options(), out);
  const std::string before = read_file(out / "transforms.json");
  datasets::Object broken = obj;
  broken.mesh.vertices(0, 0) = std::nan("");
  EXPECT_THROW(render_synthetic_capture(broken, small_options(), out), InputError);
  EXPECT_EQ(read_file(out / "transforms.json"), before);
  int entries = 0;
  for (auto& e : fs::directory_iterator(out.parent_path()))
    entries += e.path().filename().string().rfind(out.filename().string(), 0) == 0;
  EXPECT_EQ(entries, 1) << "no staging folder may be left behind";
  fs::remove_all(out);
}

TEST(Synthetic, OptionsFromJsonNameTheField) {
  auto r = JsonReader::from_string(R"({"views": 16, "size": [100, 80], "spp": 1, "colour": 3})", "cfg.json");
  try {
    synthetic_options_from_json(r);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cfg.json: unknown field 'colour'"), std::string::npos) << e.what();
  }
  auto ok = JsonReader::from_string(R"({"views": 16, "size": [100, 80], "spp": 1})", "cfg.json");
  const auto o = synthetic_options_from_json(ok);
  EXPECT_EQ(o.plan.views, 16);
  EXPECT_EQ(o.plan.width, 100);
  EXPECT_EQ(o.render.samples_per_pixel, 1);
  auto bad = JsonReader::from_string(R"({"views": 2})", "cfg.json");
  EXPECT_THROW(synthetic_options_from_json(bad), InputError);
}


// ---- Depth-camera noise (synthetic.h DepthNoise) ----

ImageF constant_depth(int w, int h, float z) {
  ImageF d(w, h, 1);
  std::fill(d.data.begin(), d.data.end(), z);
  return d;
}

// Mean and standard deviation of the valid (> 0) pixels of `noisy` minus `z`, and the valid fraction.
void depth_stats(const ImageF& noisy, float z, double* mean, double* std, double* valid) {
  double s = 0, s2 = 0;
  size_t n = 0;
  for (float v : noisy.data)
    if (v > 0) {
      s += v - z;
      s2 += (v - z) * (v - z);
      ++n;
    }
  *mean = s / double(n);
  *std = std::sqrt(s2 / double(n) - *mean * *mean);
  *valid = double(n) / double(noisy.data.size());
}

TEST(Synthetic, DepthNoiseGrowsWithDepthSquaredAndIsSeeded) {
  DepthNoise n;
  n.enabled = true;
  n.edge_px = 0;
  n.dropout = 0;
  double mean, std, valid;
  // 128 x 128 samples: the standard deviation is estimated within ~1.3% (1 sigma).
  depth_stats(noisy_depth(constant_depth(128, 128, 0.3f), n, 0, 0), 0.3f, &mean, &std, &valid);
  EXPECT_NEAR(std, 1e-3, 0.06e-3);
  EXPECT_NEAR(mean, 0, 0.05e-3);
  EXPECT_EQ(valid, 1.0);
  depth_stats(noisy_depth(constant_depth(128, 128, 0.6f), n, 0, 0), 0.6f, &mean, &std, &valid);
  EXPECT_NEAR(std, 4e-3, 0.25e-3);  // (0.6 / 0.3)^2 = 4x
  // Same seed and view: the same map; another view or seed: another draw.
  const ImageF a = noisy_depth(constant_depth(32, 32, 0.4f), n, 7, 3);
  EXPECT_EQ(a.data, noisy_depth(constant_depth(32, 32, 0.4f), n, 7, 3).data);
  EXPECT_NE(a.data, noisy_depth(constant_depth(32, 32, 0.4f), n, 7, 4).data);
  EXPECT_NE(a.data, noisy_depth(constant_depth(32, 32, 0.4f), n, 8, 3).data);
  // Dropout: that fraction of the pixels becomes invalid.
  n.dropout = 0.05;
  depth_stats(noisy_depth(constant_depth(128, 128, 0.3f), n, 0, 0), 0.3f, &mean, &std, &valid);
  EXPECT_NEAR(valid, 0.95, 0.01);
}

TEST(Synthetic, DepthNoiseInvalidatesDiscontinuities) {
  // Left half at 0.30 m, right half at 0.35 m (a 5 cm step), a hole (no hit) in the middle.
  ImageF d = constant_depth(20, 10, 0.30f);
  for (int y = 0; y < 10; ++y)
    for (int x = 10; x < 20; ++x) d.data[y * 20 + x] = 0.35f;
  d.data[5 * 20 + 4] = 0;
  DepthNoise n;
  n.enabled = true;
  n.dropout = 0;
  n.edge_px = 1;
  const ImageF out = noisy_depth(d, n, 0, 0);
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 20; ++x) {
      const bool step = x == 9 || x == 10;
      const bool hole = std::abs(x - 4) <= 1 && std::abs(y - 5) <= 1;
      EXPECT_EQ(out.data[y * 20 + x] == 0, step || hole) << x << "," << y;
    }
  // The bad values are refused by name.
  n.sigma_ref_m = -1;
  EXPECT_THROW(n.check(), InputError);
  n = DepthNoise{};
  n.dropout = 1.0;
  try {
    n.check();
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("depth_noise: dropout"), std::string::npos) << e.what();
  }
  SyntheticOptions o = small_options();
  o.depth_noise.enabled = true;
  o.write_depth = false;
  EXPECT_THROW(o.check(), InputError);
}

TEST(Synthetic, DepthNoiseWritesTheSensorMapsAndKeepsTheExactOnes) {
  const datasets::Object obj = sphere_object();
  SyntheticOptions o = small_options();
  const fs::path plain = temp_dir("depth_plain"), noisy = temp_dir("depth_noisy");
  render_synthetic_capture(obj, o, plain);
  o.depth_noise.enabled = true;
  render_synthetic_capture(obj, o, noisy);
  const Capture a = read_capture(plain), b = read_capture(noisy);
  ASSERT_EQ(a.frames.size(), b.frames.size());
  size_t valid = 0, object = 0;
  for (size_t i = 0; i < a.frames.size(); ++i) {
    EXPECT_FALSE(a.frames[i].true_depth_path);
    ASSERT_TRUE(b.frames[i].true_depth_path && b.frames[i].depth_path);
    EXPECT_EQ(b.frames[i].depth_path->parent_path().filename(), "sensor_depth");
    // The images and the exact depth are those of the capture without noise.
    EXPECT_EQ(read_file(a.frames[i].image_path), read_file(b.frames[i].image_path));
    EXPECT_EQ(read_file(*a.frames[i].depth_path), read_file(*b.frames[i].true_depth_path));
    const ImageU16 exact = read_image_u16(*b.frames[i].true_depth_path), sensor = read_image_u16(*b.frames[i].depth_path);
    for (size_t p = 0; p < exact.data.size(); ++p) {
      if (sensor.data[p] > 0) {
        ++valid;
        EXPECT_GT(exact.data[p], 0);
        EXPECT_LT(std::abs(int(sensor.data[p]) - int(exact.data[p])), 200);  // < 2 cm: a few sigma
      }
      object += exact.data[p] > 0;
    }
  }
  EXPECT_GT(valid, object / 2);
  EXPECT_LT(valid, object);
  // Round trip of the new field.
  std::string diff;
  Capture c = b;
  const fs::path copy = noisy / "copy.json";
  write_capture(c, copy);
  EXPECT_TRUE(same_capture(read_capture(copy), b, &diff)) << diff;
  const Json meta = Json::parse(read_file(noisy / "synthetic.json"));
  EXPECT_TRUE(meta["options"].contains("depth_noise"));
  EXPECT_FALSE(Json::parse(read_file(plain / "synthetic.json"))["options"].contains("depth_noise"));
  fs::remove_all(plain);
  fs::remove_all(noisy);
}

}  // namespace
}  // namespace pong::capture
