// Helpers for the datasets tests: temporary folders and small hand-made meshes.
#pragma once

#include <filesystem>
#include <string>

#include "datasets/core/mesh.h"

namespace pong::datasets::test {

namespace fs = std::filesystem;

// A fresh, empty folder under the system temp folder, unique to this process and name.
fs::path fresh_dir(const std::string& name);

// Unit cube [0, s]^3 with 8 vertices and 12 outward triangles.
TriangleMesh cube_mesh(double s = 1.0);
// The cube without its top two triangles (4 open boundary edges).
TriangleMesh open_box_mesh(double s = 1.0);
// The cube with every face reversed (closed, consistent, inward).
TriangleMesh flipped_cube_mesh(double s = 1.0);

// Writes `text` to `path` (creating folders).
void write_text(const fs::path& path, const std::string& text);

// Runs a shell command, returns its exit status; stdout and stderr captured into *out (merged).
int run(const std::string& command, std::string* out);

}  // namespace pong::datasets::test
