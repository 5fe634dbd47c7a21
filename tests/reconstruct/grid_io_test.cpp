// grid.npy + grid.json: exact round trip, and refusal of truncated or mismatched files.
#include <gtest/gtest.h>

#include <fstream>

#include "datasets/core/error.h"
#include "datasets/core/files.h"
#include "datasets/core/random.h"
#include "reconstruct/grid_io.h"
#include "tests/reconstruct/fixtures.h"

namespace pong::reconstruct {
namespace {

GridFile sample_file() {
  GridFile f;
  f.grid = Grid::covering(Eigen::AlignedBox3d(Eigen::Vector3d(-0.05, -0.04, 0), Eigen::Vector3d(0.05, 0.03, 0.1)), 10,
                          250.0, -3);
  Rng rng(4);
  for (auto& v : f.grid.data) v = float(rng.uniform(-5, 5));
  f.march.background = Eigen::Vector3d(1, 0.5, 0.25);
  f.march.step_ratio = 0.5;
  f.metres_per_unit = 1;
  f.fit = {{"solver", "lbfgs"}};
  return f;
}

std::string message_of(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

TEST(GridIo, RoundTripIsExact) {
  const fs::path dir = testing::temp_dir("grid_io");
  const GridFile f = sample_file();
  write_grid(dir, f);
  const GridFile g = read_grid(dir);
  EXPECT_EQ(g.grid.dims, f.grid.dims);
  EXPECT_EQ(g.grid.origin, f.grid.origin);
  EXPECT_EQ(g.grid.voxel, f.grid.voxel);
  EXPECT_EQ(g.grid.density_scale, f.grid.density_scale);
  EXPECT_EQ(g.grid.data, f.grid.data);
  EXPECT_EQ(g.march.background, f.march.background);
  EXPECT_EQ(g.fit["solver"], "lbfgs");
  // The header is the standard NumPy 1.0 one, data 64-byte aligned, axis order x, y, z, channel.
  const std::string bytes = read_file(dir / "grid.npy");
  const size_t hlen = uint8_t(bytes[8]) | (size_t(uint8_t(bytes[9])) << 8);
  EXPECT_EQ((10 + hlen) % 64, 0u);
  EXPECT_NE(bytes.find("'shape': (" + std::to_string(f.grid.dims.x()) + ", " + std::to_string(f.grid.dims.y()) + ", " +
                       std::to_string(f.grid.dims.z()) + ", 4)"),
            std::string::npos);
  float v111;
  std::memcpy(&v111, bytes.data() + 10 + hlen + f.grid.point_index(1, 1, 1) * 16, 4);
  EXPECT_EQ(v111, f.grid.at(1, 1, 1)[0]);
  // The world-to-grid transform maps the first and last points to indices 0 and dims - 1.
  const Json j = Json::parse(read_file(dir / "grid.json"));
  EXPECT_NEAR(j["world_to_grid"][0][0].get<double>() * f.grid.max_corner().x() + j["world_to_grid"][0][3].get<double>(),
              f.grid.dims.x() - 1, 1e-9);
}

TEST(GridIo, TruncatedArrayIsRefused) {
  const fs::path dir = testing::temp_dir("grid_trunc");
  write_grid(dir, sample_file());
  std::string bytes = read_file(dir / "grid.npy");
  write_file_atomic(dir / "grid.npy", bytes.substr(0, bytes.size() - 100));
  EXPECT_NE(message_of([&] { read_grid(dir); }).find("grid.npy: truncated"), std::string::npos);
  write_file_atomic(dir / "grid.npy", bytes.substr(0, 40));
  EXPECT_NE(message_of([&] { read_grid(dir); }).find("grid.npy: truncated .npy header"), std::string::npos);
}

TEST(GridIo, WrongSidecarIsRefused) {
  const fs::path dir = testing::temp_dir("grid_sidecar");
  write_grid(dir, sample_file());
  const Json good = Json::parse(read_file(dir / "grid.json"));
  auto with = [&](const std::function<void(Json&)>& edit) {
    Json j = good;
    edit(j);
    write_json_atomic(dir / "grid.json", j);
    return message_of([&] { read_grid(dir); });
  };
  // A sidecar for a grid one point longer in y (self-consistent) does not match the array.
  EXPECT_NE(with([](Json& j) {
              j["shape"][1] = j["shape"][1].get<int>() + 1;
              j["bounds_max"][1] = j["bounds_max"][1].get<double>() + j["voxel_size"].get<double>();
            }).find("does not match"),
            std::string::npos);
  EXPECT_NE(with([](Json& j) { j["shape"][1] = j["shape"][1].get<int>() + 1; }).find("bounds_max"), std::string::npos);
  EXPECT_NE(with([](Json& j) { j["voxel_size"] = j["voxel_size"].get<double>() * 2; }).find("bounds_max"),
            std::string::npos);
  EXPECT_NE(with([](Json& j) { j.erase("activation"); }).find("activation: missing"), std::string::npos);
  EXPECT_NE(with([](Json& j) { j["format"] = "something"; }).find("format"), std::string::npos);
  // An array from another grid of the same shape: the checksum catches it.
  GridFile other = sample_file();
  other.grid.data[17] += 1;
  const fs::path dir2 = testing::temp_dir("grid_other");
  write_grid(dir2, other);
  write_json_atomic(dir / "grid.json", good);
  fs::copy_file(dir2 / "grid.npy", dir / "grid.npy", fs::copy_options::overwrite_existing);
  EXPECT_NE(message_of([&] { read_grid(dir); }).find("checksum"), std::string::npos);
  // A missing array is an I/O error.
  fs::remove(dir / "grid.npy");
  EXPECT_THROW(read_grid(dir), IoError);
}

}  // namespace
}  // namespace pong::reconstruct
