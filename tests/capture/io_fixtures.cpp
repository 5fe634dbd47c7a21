#include "io_fixtures.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include "capture/image.h"
#include "datasets/core/files.h"

namespace pong::capture::testing {

namespace {
// Removes the folders made by fresh_dir when the test binary exits (set PONG_KEEP_TEST_FILES to keep
// them for a look after a failure).
struct TempFolders {
  std::vector<fs::path> made;
  ~TempFolders() {
    if (std::getenv("PONG_KEEP_TEST_FILES")) return;
    std::error_code ec;
    for (const auto& d : made) fs::remove_all(d, ec);
  }
};
TempFolders temp_folders;
}  // namespace

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("pong_capio_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  temp_folders.made.push_back(d);
  return d;
}

void write_text(const fs::path& path, const std::string& text) { write_file_atomic(path, text); }

void write_test_image(const fs::path& path, int w, int h, int channels, int seed) {
  ImageU8 img(w, h, channels);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < channels; ++c) {
        int v = (x * 7 + y * 13 + c * 50 + seed * 31) % 256;
        if (channels == 4 && c == 3) v = (x > w / 4 && x < 3 * w / 4) ? 255 : 0;  // alpha: an object in the middle
        img.at(x, y, c) = uint8_t(v);
      }
  write_image_atomic(path, img);
}

void write_test_depth(const fs::path& path, int w, int h, int channels, bool sixteen_bit) {
  if (sixteen_bit && channels == 1) {
    ImageU16 d(w, h, 1);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) d.at(x, y) = uint16_t(1000 + x + y);
    write_image_atomic(path, d);
  } else {
    write_test_image(path, w, h, channels);
  }
}

Eigen::Matrix4d look_at_gl(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d back = (eye - target).normalized();  // camera +z (it looks down -z)
  Eigen::Vector3d right = Eigen::Vector3d::UnitZ().cross(back);
  if (right.norm() < 1e-9) right = Eigen::Vector3d::UnitX();
  right.normalize();
  const Eigen::Vector3d up = back.cross(right);
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<3, 1>(0, 0) = right;
  m.block<3, 1>(0, 1) = up;
  m.block<3, 1>(0, 2) = back;
  m.block<3, 1>(0, 3) = eye;
  return m;
}

std::vector<Eigen::Matrix4d> ring_poses(int n, double r, double z) {
  std::vector<Eigen::Matrix4d> out;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    out.push_back(look_at_gl({r * std::cos(a), r * std::sin(a), z}, Eigen::Vector3d::Zero()));
  }
  return out;
}

Json matrix_json(const Eigen::Matrix4d& m) { return to_json(m); }

Json nerfstudio_json(int n, int w, int h) {
  Json j;
  j["w"] = w;
  j["h"] = h;
  j["fl_x"] = 30.5;
  j["fl_y"] = 30.25;
  j["cx"] = w / 2.0 + 0.3;
  j["cy"] = h / 2.0 - 0.2;
  j["k1"] = -0.05;
  j["k2"] = 0.01;
  j["p1"] = 0.001;
  j["p2"] = -0.0005;
  j["camera_model"] = "OPENCV";
  j["applied_transform"] = Json::array({Json::array({1, 0, 0, 0}), Json::array({0, 0, 1, 0}), Json::array({0, -1, 0, 0})});
  j["ply_file_path"] = "sparse_pc.ply";
  const auto poses = ring_poses(n);
  Json frames = Json::array();
  for (int i = 0; i < n; ++i) {
    char name[64];
    Json f;
    std::snprintf(name, sizeof name, "images/frame_%05d.png", i + 1);
    f["file_path"] = name;
    f["transform_matrix"] = matrix_json(poses[i]);
    f["colmap_im_id"] = i + 1;
    std::snprintf(name, sizeof name, "masks/frame_%05d.png", i + 1);
    f["mask_path"] = name;
    std::snprintf(name, sizeof name, "depth/frame_%05d.png", i + 1);
    f["depth_file_path"] = name;
    frames.push_back(f);
  }
  // A second camera for the last frame: nerfstudio multi-camera exports put intrinsics per frame.
  frames[n - 1]["fl_x"] = 28.0;
  frames[n - 1]["fl_y"] = 28.0;
  j["frames"] = frames;
  return j;
}

fs::path make_nerfstudio_capture(const std::string& name, int n, int w, int h) {
  const fs::path d = fresh_dir(name);
  const Json j = nerfstudio_json(n, w, h);
  for (int i = 0; i < n; ++i) {
    const auto& f = j["frames"][i];
    write_test_image(d / f["file_path"].get<std::string>(), w, h, 3, i);
    write_test_image(d / f["mask_path"].get<std::string>(), w, h, 1, i);
    write_test_depth(d / f["depth_file_path"].get<std::string>(), w, h);
  }
  write_text(d / "sparse_pc.ply", "ply\nformat ascii 1.0\nelement vertex 0\nend_header\n");
  write_json_atomic(d / "transforms.json", j, 4);
  return d;
}

fs::path make_clean_capture(const std::string& name, int n) {
  const fs::path d = make_nerfstudio_capture(name, n);
  Json j = Json::parse(read_file(d / "transforms.json"));
  j["pong_metres_per_unit"] = 1.0;
  j["depth_unit_scale_factor"] = 1e-3;
  write_json_atomic(d / "transforms.json", j);
  return d;
}

int run_command(const std::string& command, std::string* output) {
  FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  if (!p) throw std::runtime_error("popen failed: " + command);
  char buf[4096];
  output->clear();
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) output->append(buf, n);
  const int status = ::pclose(p);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace pong::capture::testing
