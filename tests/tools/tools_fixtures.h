// Shared by the tools tests: temporary folders and a tiny end-to-end run (a sphere at 24^3).
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

#include "run_binary.h"

namespace pong::testing {

inline std::filesystem::path temp_dir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / ("pong_tools_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// capture (12 views, 40x40) -> reconstruct (24^3, 2 levels, few rays) -> surface (4 pieces): a few
// seconds. Every setting goes through --set, so the test also covers the override path.
inline CommandResult tiny_run(const std::filesystem::path& run, const std::string& extra = "") {
  return run_pong("run -q --object sphere --seed 1 --set capture.views=12 --set 'capture.size=[40,40]'"
                  " --set reconstruct.resolution=24 --set reconstruct.levels=2 --set 'reconstruct.rays=[4000,8000]'"
                  " --set 'reconstruct.solves=[2,1]' --set 'reconstruct.iterations=[15,10]' --set reconstruct.orbit_views=2"
                  " --set 'reconstruct.orbit_size=[64,64]' --set surface.pieces=4 --set surface.decompose_faces=400 --set surface.metrics_samples=32 " +
                  extra + " --out " + run.string());
}

}  // namespace pong::testing
