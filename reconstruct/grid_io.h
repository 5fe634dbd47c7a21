// Grid files: <dir>/grid.npy (the values) + <dir>/grid.json (everything needed to interpret them).
//
// grid.npy: NumPy format 1.0, dtype '<f4', C order, shape (nx, ny, nz, 4): axis 0 is world x, 1 is y,
//   2 is z, 3 the channel (raw density, raw red, raw green, raw blue). In Python:
//     g = np.load("grid.npy"); j = json.load(open("grid.json"))
//     sigma = j["activation"]["density_scale"] * np.logaddexp(0, g[..., 0]); rgb = 1 / (1 + np.exp(-g[..., 1:]))
// grid.json (format "pong.density_grid", version 1):
//   data_file, shape, axis_order ["x","y","z","channel"], channels, voxel_size, bounds_min/max (world
//   units, the positions of the first and last points), resolution (cells per axis),
//   world_to_grid / grid_to_world (4x4, row-major; grid coordinates are point indices),
//   metres_per_unit, activation {density: "softplus", density_scale, colour: "sigmoid", order:
//   "interpolate raw values trilinearly, then activate"}, render {step_ratio, min_transmittance,
//   background}, data_bytes, fnv1a64 (checksum of the data bytes), and `fit` (free-form summary).
// Reading checks the sidecar against the array (shape, bounds vs voxel size, byte count, checksum)
// and refuses truncated or inconsistent files with an InputError naming the file and field.
#pragma once

#include <filesystem>

#include "datasets/core/json_io.h"
#include "reconstruct/grid.h"
#include "reconstruct/volume_render.h"

namespace pong::reconstruct {

namespace fs = std::filesystem;

struct GridFile {
  Grid grid;
  MarchOptions march;
  double metres_per_unit = 1;
  Json fit = Json::object();
};

// Writes grid.npy then grid.json into `dir` (each through a temporary file + rename).
void write_grid(const fs::path& dir, const GridFile& file);
// `path`: the folder, or its grid.json.
GridFile read_grid(const fs::path& path);

// Raw .npy of float32 values with the given shape (C order). Exposed for tests.
std::string npy_bytes(const std::vector<float>& data, const std::vector<int64_t>& shape);

}  // namespace pong::reconstruct
