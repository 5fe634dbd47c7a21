// Procedural solid textures baked into per-vertex colours, so that objects are never textureless
// (a photometric reconstruction is fitted to their renders).
//
// A part's colour at a point p (object frame, metres) is its base colour (linear RGB) modulated by
//   - fractal value noise (K. Perlin, "An image synthesizer", SIGGRAPH 1985; value-noise variant with
//     a quintic fade) with features of `feature_size_m` (a few millimetres),
//   - optional stripes along an axis (sinusoidal, period stripe_period_m),
//   - optional speckles: small dark blobs where a finer noise exceeds 1 - speckle_density.
// Everything is a deterministic function of (p, seed): the same object always gets the same colours.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "datasets/core/json_io.h"
#include "datasets/core/mesh.h"

namespace pong::datasets {

struct PartStyle {
  std::string name;
  Eigen::Vector3f color{0.5f, 0.5f, 0.5f};  // linear RGB base colour, [0, 1]
  float noise_amplitude = 0.35f;            // relative brightness variation from the noise
  float speckle_density = 0.0f;             // fraction of the surface covered by speckles
  float speckle_darkness = 0.5f;            // brightness factor removed inside a speckle
  double stripe_period_m = 0.0;             // 0 = no stripes
  Eigen::Vector3d stripe_axis = Eigen::Vector3d::UnitZ();
  float stripe_amplitude = 0.0f;
};

struct TextureParams {
  double feature_size_m = 0.003;  // noise lattice spacing of the first octave
  int octaves = 3;                // each next octave: half the size, half the amplitude
  uint32_t seed = 1;
};

// Fractal value noise in [0, 1] at p / feature_size (exposed for tests).
float solid_noise(const Eigen::Vector3d& p, const TextureParams& params);

// Colour of part `style` at point p.
Eigen::Vector3f texture_color(const PartStyle& style, const Eigen::Vector3d& p, const TextureParams& params);

// Fills mesh.colors: vertex i gets styles[vertex_parts[i]] evaluated at its position + offset (offset
// maps the mesh frame back to the frame the pattern was defined in). Part ids out of range use
// styles[0].
void bake_texture(TriangleMesh& mesh, const std::vector<int>& vertex_parts, const std::vector<PartStyle>& styles,
                  const TextureParams& params, const Eigen::Vector3d& offset = Eigen::Vector3d::Zero());

// {"pattern": "...", "feature_size_m", "octaves", "seed", "parts": [{name, color_linear_rgb, ...}]}
Json texture_provenance(const std::vector<PartStyle>& styles, const TextureParams& params);

}  // namespace pong::datasets
