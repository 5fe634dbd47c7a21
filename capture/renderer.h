// A ray tracer for synthetic captures, on Intel Embree 3 (Debian libembree-dev).
//
// Scene: the object's triangle mesh (world frame = object frame: z up, resting on z = 0) with its
// per-vertex albedo, an optional textured table plane at z = table_z, and a constant background.
// Lighting is fixed in the world (as a radiance field assumes): a key light that casts shadows, a
// fill light and ambient light, Lambertian shading with smooth (interpolated) normals. Colours are
// computed in linear RGB and written as 8-bit sRGB.
//
// Per view it produces, for pixel centres (u + 0.5, v + 0.5):
//  - rgb:    sRGB colour, anti-aliased with `samples_per_pixel` stratified samples (1 or 4);
//  - mask:   255 where the pixel-centre ray hits the object (not the table), else 0;
//  - depth:  distance along the optical axis (camera -z in OpenGL axes) to the first hit of the
//            pixel-centre ray, object or table, in metres; 0 where the ray hits nothing;
//  - normal: outward unit surface normal at that hit, world frame; (0, 0, 0) where nothing is hit.
// Deterministic: image noise comes from a counter-based generator keyed by (seed, view, pixel), so
// the result does not depend on the number of threads.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>

#include "capture/camera.h"
#include "capture/image.h"
#include "datasets/core/mesh.h"

namespace pong::capture {

struct RenderOptions {
  int samples_per_pixel = 4;          // 1 (pixel centre) or 4 (2x2 stratified) for the colour image
  bool shadows = true;                // key-light shadows (onto the table and the object itself)
  bool table = true;                  // a textured table plane under the object
  double table_z = 0.0;               // table height, world frame (m)
  double table_half_extent_m = 0.6;   // the table is a square of this half side around the origin
  Eigen::Vector3f background = {0.55f, 0.62f, 0.70f};   // linear RGB seen where rays miss everything
  Eigen::Vector3f object_grey = {0.6f, 0.6f, 0.6f};     // albedo when the mesh has no colours
  Eigen::Vector3d key_light_dir = {0.35, -0.45, 0.82};  // towards the light, world frame
  double key_intensity = 0.75, fill_intensity = 0.30, ambient = 0.22;
  Eigen::Vector3d fill_light_dir = {-0.6, 0.55, 0.45};
  double image_noise_sigma = 0.0;     // Gaussian noise on the 8-bit colour, in 8-bit counts
  uint64_t seed = 0;                  // for image noise

  void check() const;  // throws InputError naming the option
};

struct RenderedView {
  ImageU8 rgb;     // 3 channels, sRGB
  ImageU8 mask;    // 1 channel
  ImageF depth;    // 1 channel, metres along the optical axis, 0 = no hit
  ImageF normal;   // 3 channels, world-frame unit normals, 0 = no hit
};

class Renderer {
 public:
  // Builds the acceleration structure (BVH) for the mesh. The mesh must have faces; colours are
  // optional. Throws InputError for an empty mesh or non-finite vertices.
  Renderer(const TriangleMesh& mesh, const RenderOptions& options);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Renders one view. Pinhole cameras only: distorted intrinsics throw InputError (undistort the
  // capture or render pinhole and distort afterwards). `view_index` keys the noise generator.
  RenderedView render(const Intrinsics& intrinsics, const Eigen::Matrix4d& c2w_gl, int view_index = 0) const;

  const RenderOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pong::capture
