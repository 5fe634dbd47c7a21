// Offscreen rendering of a MuJoCo model with OSMesa (internal to pong_execute; exposes MuJoCo types).
#pragma once

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <filesystem>
#include <memory>

namespace pong::execute {

class OffscreenRenderer {
 public:
  // Creates an OSMesa context and MuJoCo's render context for `m`. Throws ResourceError when OSMesa or
  // the GL context cannot be created, InputError when width/height exceed the model's offscreen buffer.
  OffscreenRenderer(const mjModel* m, int width, int height);
  ~OffscreenRenderer();
  OffscreenRenderer(const OffscreenRenderer&) = delete;
  OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;
  // Renders the current state, looking at `lookat` (world, m) from `distance` m, writes a PNG atomically.
  void render_png(const mjModel* m, mjData* d, const Eigen::Vector3d& lookat, double distance, double azimuth_deg,
                  double elevation_deg, const std::filesystem::path& png);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pong::execute
