#include "reconstruct/grid_io.h"

#include <cstring>
#include <regex>

#include "datasets/core/error.h"
#include "datasets/core/files.h"

namespace pong::reconstruct {

namespace {

uint64_t fnv1a64(const char* p, size_t n) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (size_t i = 0; i < n; ++i) h = (h ^ uint8_t(p[i])) * 0x100000001b3ULL;
  return h;
}

std::string hex64(uint64_t v) {
  char b[17];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(v));
  return b;
}

Json matrix_json(const Eigen::Matrix4d& m) {
  Json j = Json::array();
  for (int r = 0; r < 4; ++r) j.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return j;
}

}  // namespace

std::string npy_bytes(const std::vector<float>& data, const std::vector<int64_t>& shape) {
  std::string dict = "{'descr': '<f4', 'fortran_order': False, 'shape': (";
  for (size_t i = 0; i < shape.size(); ++i) dict += std::to_string(shape[i]) + (shape.size() == 1 || i + 1 < shape.size() ? ", " : "");
  dict += "), }";
  // Header padded with spaces so that the data starts at a multiple of 64 bytes, ending in '\n'.
  size_t total = 10 + dict.size() + 1;
  const size_t pad = (64 - total % 64) % 64;
  dict += std::string(pad, ' ') + "\n";
  std::string out = "\x93NUMPY";
  out += char(1);
  out += char(0);
  const uint16_t len = uint16_t(dict.size());
  out += char(len & 0xff);
  out += char(len >> 8);
  out += dict;
  static_assert(sizeof(float) == 4);
  out.append(reinterpret_cast<const char*>(data.data()), data.size() * 4);  // little-endian host
  return out;
}

void write_grid(const fs::path& dir, const GridFile& f) {
  const Grid& g = f.grid;
  const std::string bytes = npy_bytes(g.data, {g.dims.x(), g.dims.y(), g.dims.z(), kChannels});
  fs::create_directories(dir);
  write_file_atomic(dir / "grid.npy", bytes);
  const size_t header = bytes.size() - g.data.size() * 4;
  Json j;
  j["format"] = "pong.density_grid";
  j["version"] = 1;
  j["data_file"] = "grid.npy";
  j["shape"] = {g.dims.x(), g.dims.y(), g.dims.z(), kChannels};
  j["axis_order"] = {"x", "y", "z", "channel"};
  j["channels"] = {"density_raw", "red_raw", "green_raw", "blue_raw"};
  j["resolution"] = {g.dims.x() - 1, g.dims.y() - 1, g.dims.z() - 1};
  j["voxel_size"] = g.voxel;
  j["bounds_min"] = {g.origin.x(), g.origin.y(), g.origin.z()};
  const Eigen::Vector3d hi = g.max_corner();
  j["bounds_max"] = {hi.x(), hi.y(), hi.z()};
  j["world_to_grid"] = matrix_json(g.world_to_grid());
  j["grid_to_world"] = matrix_json(g.world_to_grid().inverse());
  j["units"] = "world units of the capture; metres = units * metres_per_unit";
  j["metres_per_unit"] = f.metres_per_unit;
  j["activation"] = {{"density", "softplus"},
                     {"density_scale", g.density_scale},
                     {"density_formula", "sigma [1/unit] = density_scale * log(1 + exp(raw))"},
                     {"colour", "sigmoid"},
                     {"order", "interpolate raw values trilinearly, then activate"}};
  j["render"] = {{"step_ratio", f.march.step_ratio},
                 {"min_transmittance", f.march.min_transmittance},
                 {"background", {f.march.background.x(), f.march.background.y(), f.march.background.z()}}};
  j["data_offset"] = header;
  j["data_bytes"] = g.data.size() * 4;
  j["fnv1a64"] = hex64(fnv1a64(bytes.data() + header, g.data.size() * 4));
  j["fit"] = f.fit;
  write_json_atomic(dir / "grid.json", j);
}

GridFile read_grid(const fs::path& path) {
  const fs::path json_path = fs::is_directory(path) ? path / "grid.json" : path;
  const JsonReader r = JsonReader::from_file(json_path);
  const std::string js = json_path.string();
  if (r.at("format").string() != "pong.density_grid") r.at("format").fail("not a pong density grid");
  if (r.at("version").integer() != 1) r.at("version").fail("unsupported version");
  const fs::path npy = json_path.parent_path() / r.at("data_file").string();
  GridFile f;
  Grid& g = f.grid;
  const auto shape = r.at("shape").items();
  if (shape.size() != 4) r.at("shape").fail("expected 4 dimensions (nx, ny, nz, 4)");
  for (int a = 0; a < 3; ++a) {
    const int64_t n = shape[a].integer();
    if (n < 2 || n > 4097) shape[a].fail("must be in 2..4097");
    g.dims[a] = int(n);
  }
  if (shape[3].integer() != kChannels) shape[3].fail("expected 4 channels");
  g.voxel = r.at("voxel_size").number();
  if (!(g.voxel > 0)) r.at("voxel_size").fail("must be positive");
  g.origin = r.at("bounds_min").vector(3);
  const Eigen::Vector3d hi = r.at("bounds_max").vector(3);
  const Eigen::Vector3d expect = g.max_corner();
  if (((hi - expect).array().abs() > 1e-6 * (1 + expect.array().abs())).any())
    r.at("bounds_max").fail("inconsistent with bounds_min + voxel_size * (shape - 1)");
  const auto act = r.at("activation");
  if (act.at("density").string() != "softplus") act.at("density").fail("only softplus is supported");
  if (act.at("colour").string() != "sigmoid") act.at("colour").fail("only sigmoid is supported");
  g.density_scale = act.at("density_scale").number();
  if (!(g.density_scale > 0)) act.at("density_scale").fail("must be positive");
  const auto ren = r.at("render");
  f.march.step_ratio = ren.at("step_ratio").number();
  if (!(f.march.step_ratio > 0)) ren.at("step_ratio").fail("must be positive");
  f.march.min_transmittance = ren.at("min_transmittance").number();
  f.march.background = ren.at("background").vector(3);
  f.metres_per_unit = r.number_or("metres_per_unit", 1.0);
  if (r.has("fit")) f.fit = r.at("fit").raw();

  // The array: header, shape, exact size, checksum.
  const std::string bytes = read_file(npy);
  const std::string ns = npy.string();
  if (bytes.size() < 10 || bytes.compare(0, 6, "\x93NUMPY") != 0) throw InputError(ns + ": not a .npy file");
  const int major = uint8_t(bytes[6]);
  if (major != 1) throw InputError(ns + ": unsupported .npy version " + std::to_string(major));
  const size_t hlen = uint8_t(bytes[8]) | (size_t(uint8_t(bytes[9])) << 8);
  if (bytes.size() < 10 + hlen) throw InputError(ns + ": truncated .npy header");
  const std::string header = bytes.substr(10, hlen);
  if (header.find("'descr': '<f4'") == std::string::npos) throw InputError(ns + ": dtype is not little-endian float32 ('<f4')");
  if (header.find("'fortran_order': False") == std::string::npos) throw InputError(ns + ": array is not in C order");
  std::smatch m;
  static const std::regex shape_re(R"('shape': \((\d+), (\d+), (\d+), (\d+),?\))");
  if (!std::regex_search(header, m, shape_re)) throw InputError(ns + ": cannot read a 4-D shape from the header");
  for (int a = 0; a < 3; ++a)
    if (std::stoll(m[a + 1]) != g.dims[a])
      throw InputError(ns + ": shape (" + m[1].str() + ", " + m[2].str() + ", " + m[3].str() + ", " + m[4].str() +
                       ") does not match " + js + ": shape");
  if (std::stoll(m[4]) != kChannels) throw InputError(ns + ": expected 4 channels, found " + m[4].str());
  const size_t expect_bytes = size_t(g.num_points()) * kChannels * 4;
  const size_t have = bytes.size() - 10 - hlen;
  if (have < expect_bytes)
    throw InputError(ns + ": truncated: " + std::to_string(have) + " data bytes, the shape needs " +
                     std::to_string(expect_bytes));
  if (have > expect_bytes)
    throw InputError(ns + ": " + std::to_string(have - expect_bytes) + " bytes after the array (corrupt file)");
  if (r.has("fnv1a64") && r.at("fnv1a64").string() != hex64(fnv1a64(bytes.data() + 10 + hlen, expect_bytes)))
    throw InputError(ns + ": checksum differs from " + js + ": fnv1a64 (the array and sidecar do not belong together)");
  g.data.resize(g.num_points() * kChannels);
  std::memcpy(g.data.data(), bytes.data() + 10 + hlen, expect_bytes);
  for (size_t i = 0; i < g.data.size(); ++i)
    if (!std::isfinite(g.data[i])) throw InputError(ns + ": non-finite value at element " + std::to_string(i));
  return f;
}

}  // namespace pong::reconstruct
