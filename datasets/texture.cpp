#include "datasets/texture.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace pong::datasets {
namespace {

// 32-bit integer hash of a lattice point (a variant of the "lowbias32" mixer, C. Wellons 2018).
uint32_t hash3(int64_t x, int64_t y, int64_t z, uint32_t seed) {
  uint32_t h = seed * 0x9E3779B9u;
  for (uint32_t v : {static_cast<uint32_t>(x), static_cast<uint32_t>(y), static_cast<uint32_t>(z)}) {
    h ^= v + 0x7FEB352Du + (h << 6) + (h >> 2);
    h ^= h >> 16;
    h *= 0x7FEB352Du;
    h ^= h >> 15;
    h *= 0x846CA68Bu;
    h ^= h >> 16;
  }
  return h;
}

double lattice(int64_t x, int64_t y, int64_t z, uint32_t seed) { return hash3(x, y, z, seed) * (1.0 / 4294967295.0); }

double fade(double t) { return t * t * t * (t * (t * 6 - 15) + 10); }

// Value noise in [0, 1] with unit lattice spacing.
double value_noise(const Eigen::Vector3d& q, uint32_t seed) {
  const double fx = std::floor(q.x()), fy = std::floor(q.y()), fz = std::floor(q.z());
  const int64_t ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy), iz = static_cast<int64_t>(fz);
  const double u = fade(q.x() - fx), v = fade(q.y() - fy), w = fade(q.z() - fz);
  auto L = [&](int dx, int dy, int dz) { return lattice(ix + dx, iy + dy, iz + dz, seed); };
  const double x00 = L(0, 0, 0) + u * (L(1, 0, 0) - L(0, 0, 0));
  const double x10 = L(0, 1, 0) + u * (L(1, 1, 0) - L(0, 1, 0));
  const double x01 = L(0, 0, 1) + u * (L(1, 0, 1) - L(0, 0, 1));
  const double x11 = L(0, 1, 1) + u * (L(1, 1, 1) - L(0, 1, 1));
  const double y0 = x00 + v * (x10 - x00), y1 = x01 + v * (x11 - x01);
  return y0 + w * (y1 - y0);
}

}  // namespace

float solid_noise(const Eigen::Vector3d& p, const TextureParams& params) {
  double sum = 0, norm = 0, amp = 1, freq = 1.0 / params.feature_size_m;
  for (int o = 0; o < std::max(1, params.octaves); ++o) {
    sum += amp * value_noise(p * freq, params.seed + 7919u * o);
    norm += amp;
    amp *= 0.5;
    freq *= 2.0;
  }
  return static_cast<float>(sum / norm);
}

Eigen::Vector3f texture_color(const PartStyle& s, const Eigen::Vector3d& p, const TextureParams& params) {
  // Fractal noise concentrates near 0.5; stretch it so the amplitude means what it says.
  const float n = std::clamp(0.5f + 1.8f * (solid_noise(p, params) - 0.5f), 0.0f, 1.0f);
  float k = 1.0f + s.noise_amplitude * (n - 0.5f) * 2.0f * 0.5f;
  if (s.stripe_period_m > 0 && s.stripe_amplitude > 0) {
    const double phase = 2.0 * M_PI * p.dot(s.stripe_axis.normalized()) / s.stripe_period_m;
    k *= 1.0f - s.stripe_amplitude * 0.5f * (1.0f + static_cast<float>(std::sin(phase)));
  }
  if (s.speckle_density > 0) {
    TextureParams fine = params;
    fine.feature_size_m = 0.5 * params.feature_size_m;
    fine.octaves = 1;
    fine.seed = params.seed ^ 0xA5A5A5A5u;
    if (solid_noise(p, fine) > 1.0f - 0.5f * s.speckle_density) k *= 1.0f - s.speckle_darkness;
  }
  return (s.color * k).cwiseMax(0.0f).cwiseMin(1.0f);
}

void bake_texture(TriangleMesh& mesh, const std::vector<int>& parts, const std::vector<PartStyle>& styles,
                  const TextureParams& params, const Eigen::Vector3d& offset) {
  mesh.colors.resize(mesh.num_vertices(), 3);
  const PartStyle fallback;
  tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, mesh.num_vertices()), [&](const auto& r) {
    for (Eigen::Index i = r.begin(); i != r.end(); ++i) {
      const int part = i < static_cast<Eigen::Index>(parts.size()) ? parts[i] : 0;
      const PartStyle& s = styles.empty() ? fallback
                           : (part >= 0 && part < static_cast<int>(styles.size())) ? styles[part]
                                                                                  : styles[0];
      mesh.colors.row(i) = texture_color(s, mesh.vertices.row(i).transpose() + offset, params).transpose();
    }
  });
}

Json texture_provenance(const std::vector<PartStyle>& styles, const TextureParams& params) {
  Json parts = Json::array();
  for (const PartStyle& s : styles) {
    Json j{{"name", s.name},
           {"color_linear_rgb", {s.color.x(), s.color.y(), s.color.z()}},
           {"noise_amplitude", s.noise_amplitude}};
    if (s.speckle_density > 0) {
      j["speckle_density"] = s.speckle_density;
      j["speckle_darkness"] = s.speckle_darkness;
    }
    if (s.stripe_period_m > 0 && s.stripe_amplitude > 0) {
      j["stripe_period_m"] = s.stripe_period_m;
      j["stripe_axis"] = {s.stripe_axis.x(), s.stripe_axis.y(), s.stripe_axis.z()};
      j["stripe_amplitude"] = s.stripe_amplitude;
    }
    parts.push_back(std::move(j));
  }
  return Json{{"pattern", "fractal value noise x stripes x speckles (solid, per-vertex)"},
              {"feature_size_m", params.feature_size_m},
              {"octaves", params.octaves},
              {"seed", params.seed},
              {"parts", parts}};
}

}  // namespace pong::datasets
