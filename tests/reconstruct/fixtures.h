// Shared test data: small synthetic captures rendered once per test binary.
#pragma once

#include <filesystem>
#include <string>

#include "reconstruct/fit.h"

namespace pong::reconstruct::testing {

namespace fs = std::filesystem;

// A fresh empty folder under the system temp folder, unique per call.
fs::path temp_dir(const std::string& name);

// A synthetic capture of a builtin object (coarse mesh), `views` views of size x size with masks,
// no table, rendered on first use and cached for the process; `depth`: with (exact) depth maps.
fs::path tiny_capture(const std::string& object = "sphere", int views = 24, int size = 64, bool depth = false);

// Options for a fast fit of a tiny capture (2 levels up to `cells`).
FitOptions fast_options(int cells = 32);

}  // namespace pong::reconstruct::testing
