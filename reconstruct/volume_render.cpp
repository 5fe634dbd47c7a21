#include "reconstruct/volume_render.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace pong::reconstruct {

bool intersect_box(const Ray& ray, const Eigen::AlignedBox3d& box, double* t_enter, double* t_exit) {
  if (box.isEmpty()) return false;
  double t0 = 0, t1 = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    const double d = ray.dir[a];
    if (std::abs(d) < 1e-300) {
      if (ray.origin[a] < box.min()[a] || ray.origin[a] > box.max()[a]) return false;
      continue;
    }
    double ta = (box.min()[a] - ray.origin[a]) / d, tb = (box.max()[a] - ray.origin[a]) / d;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  *t_enter = t0;
  *t_exit = t1;
  return t1 > t0;
}

namespace {

// Calls visit(Sample&) for each sample in an occupied cell, in ray order, until it returns false.
// The sample's raw values are interpolated only when `interpolate` (the structure pass skips them).
template <bool interpolate, typename Visit>
void march(const Grid& grid, const Occupancy& occ, const Ray& ray, const MarchOptions& o, Visit&& visit) {
  double t0, t1;
  if (!intersect_box(ray, occ.occupied_box, &t0, &t1)) return;
  const double dt = o.step_ratio * grid.voxel;
  const Eigen::Vector3d g0 = (ray.origin - grid.origin) / grid.voxel;
  const Eigen::Vector3d dg = ray.dir / grid.voxel;
  const int cx = occ.cell_dims.x(), cy = occ.cell_dims.y(), cz = occ.cell_dims.z();
  const int64_t sy = grid.dims.z(), sx = int64_t(grid.dims.y()) * grid.dims.z();
  const float* data = grid.data.data();
  const int64_t n = int64_t(std::floor((t1 - t0) / dt));
  Sample s;
  for (int64_t k = 0; k < n; ++k) {
    const double t = t0 + (k + 0.5) * dt;
    const Eigen::Vector3d g = g0 + t * dg;
    const int i = std::clamp(int(g.x()), 0, cx - 1), j = std::clamp(int(g.y()), 0, cy - 1),
              l = std::clamp(int(g.z()), 0, cz - 1);
    if (!occ.cells[(int64_t(i) * cy + j) * cz + l]) continue;
    s.base = i * sx + j * sy + l;
    s.f[0] = float(std::clamp(g.x() - i, 0.0, 1.0));
    s.f[1] = float(std::clamp(g.y() - j, 0.0, 1.0));
    s.f[2] = float(std::clamp(g.z() - l, 0.0, 1.0));
    s.t = t;
    if constexpr (interpolate) {
      const double fx = s.f[0], fy = s.f[1], fz = s.f[2];
      double v[kChannels] = {0, 0, 0, 0};
      const int64_t off[8] = {0, 1, sy, sy + 1, sx, sx + 1, sx + sy, sx + sy + 1};
      const double w[8] = {(1 - fx) * (1 - fy) * (1 - fz), (1 - fx) * (1 - fy) * fz, (1 - fx) * fy * (1 - fz),
                           (1 - fx) * fy * fz,             fx * (1 - fy) * (1 - fz), fx * (1 - fy) * fz,
                           fx * fy * (1 - fz),             fx * fy * fz};
      for (int c = 0; c < 8; ++c) {
        const float* q = data + (s.base + off[c]) * kChannels;
        for (int ch = 0; ch < kChannels; ++ch) v[ch] += w[c] * q[ch];
      }
      s.raw_density = v[0];
      // softplus(x) = max(x, 0) + log1p(e) and sigmoid(x) from one e = exp(-|x|) (also kept for the
      // backward pass, which needs d softplus / dx = sigmoid(x)).
      const double e = std::exp(-std::abs(v[0]));
      s.dsigma = v[0] >= 0 ? 1 / (1 + e) : e / (1 + e);
      s.tau = grid.density_scale * (std::max(v[0], 0.0) + std::log1p(e)) * dt;
      s.alpha = -std::expm1(-s.tau);
      for (int ch = 0; ch < 3; ++ch) s.rgb[ch] = sigmoid(v[ch + 1]);
    }
    if (!visit(s)) return;
  }
}

// L_dist of the samples (volume_render.h) with the same early termination as the colour; stores
// dL_dist/dw_k in each sample. O(n) with prefix sums of w and w s (the samples are in ray order):
//   sum_j w_j |s_k - s_j| = s_k W_<k - S_<k + S_>k - s_k W_>k.
double distortion_loss(const Grid& grid, const MarchOptions& o, std::vector<Sample>* samples) {
  const double L = grid.voxel * (grid.dims.maxCoeff() - 1);
  const double delta = o.step_ratio * grid.voxel / L;
  double W = 0, S = 0, T = 1;
  for (Sample& s : *samples) {
    const double alpha = s.alpha;
    const double w = T * alpha;
    s.dist_grad = w;  // w_k, replaced by the gradient below
    W += w;
    S += w * s.t / L;
    T *= 1 - alpha;
  }
  double loss = 0, Wp = 0, Sp = 0;
  for (Sample& s : *samples) {
    const double w = s.dist_grad, sk = s.t / L;
    const double D = sk * Wp - Sp + (S - Sp - w * sk) - sk * (W - Wp - w);
    loss += w * D + w * w * delta / 3;
    s.dist_grad = 2 * D + 2.0 / 3.0 * w * delta;
    Wp += w;
    Sp += w * sk;
  }
  return loss;
}

}  // namespace

RayOutput render_ray(const Grid& grid, const Occupancy& occ, const Ray& ray, const MarchOptions& o) {
  RayOutput out;
  double T = 1, depth = 0;
  const double dt = o.step_ratio * grid.voxel;
  march<true>(grid, occ, ray, o, [&](const Sample& s) {
    const double alpha = s.alpha;
    const double w = T * alpha;
    for (int c = 0; c < 3; ++c) out.rgb[c] += w * s.rgb[c];
    depth += w * s.t;
    // T(t) = T exp(-tau (t - t_start) / dt) inside the sample's interval: solve T(t) = 1/2.
    if (T > 0.5 && T * (1 - alpha) <= 0.5) out.median_depth = s.t - 0.5 * dt + dt * std::log(2 * T) / s.tau;
    T *= 1 - alpha;
    ++out.samples;
    return T >= o.min_transmittance;
  });
  out.opacity = 1 - T;
  out.depth = out.opacity > 1e-9 ? depth / out.opacity : 0;
  out.rgb += T * o.background;
  return out;
}

double ray_loss(const Grid& grid, const Occupancy& occ, const ParameterMap& params, const Ray& ray,
                const RayTarget& target, const RayLossWeights& wt, const MarchOptions& o, double grad_scale,
                double* grad, std::vector<Sample>* scratch, double* squared_error) {
  std::vector<Sample>& samples = *scratch;
  samples.clear();
  const bool distortion = wt.distortion > 0;
  // Depth term (volume_render.h): t_far is where the ray leaves the grid's box, which does not move
  // with the occupancy (a ray that misses it has no samples and no depth term).
  double t_far = 0;
  bool depth = false;
  const bool want_depth = wt.depth > 0 || wt.depth_spread > 0;
  if (want_depth && target.depth > 0) {
    const Eigen::AlignedBox3d box(grid.origin, grid.origin + grid.voxel * (grid.dims - Eigen::Vector3i::Ones()).cast<double>());
    double t_in;
    depth = intersect_box(ray, box, &t_in, &t_far);
  }
  const double L_box = grid.voxel * (grid.dims.maxCoeff() - 1);
  // The spread term's per-sample "colour" ((t - d) / L)^2 and its background (volume_render.h).
  const bool mean = depth && wt.depth > 0, spread = depth && wt.depth_spread > 0;  // L_depth, L_spread
  auto spread_of = [&](double t) {
    const double r = (t - target.depth) / L_box;
    return r * r;
  };
  double T = 1, Dsum = 0, Ssum = 0;
  Eigen::Vector3d C = Eigen::Vector3d::Zero();
  march<true>(grid, occ, ray, o, [&](const Sample& s) {
    const double alpha = s.alpha;
    const double w = T * alpha;
    for (int c = 0; c < 3; ++c) C[c] += w * s.rgb[c];
    if (depth) Dsum += w * s.t;
    if (spread) Ssum += w * spread_of(s.t);
    T *= 1 - alpha;
    if (grad || distortion) samples.push_back(s);
    return T >= o.min_transmittance;
  });
  C += T * o.background;
  double l_dist = distortion ? wt.distortion * distortion_loss(grid, o, &samples) : 0.0;
  // L_depth joins l_dist in the sum below (kept in this order: the README's figures were measured with
  // it; with the term off l_dist is untouched, so the default fit is bit-identical to before).
  const double D = Dsum + T * t_far;
  if (mean) {
    const double r = (D - target.depth) / L_box;
    l_dist += wt.depth * r * r;
  }
  const double S = spread ? Ssum + T * spread_of(t_far) : 0.0;  // E[((t - d) / L)^2]
  if (spread) l_dist += wt.depth_spread * S;
  const double O = 1 - T;
  const Eigen::Vector3d e = C - Eigen::Vector3d(target.rgb[0], target.rgb[1], target.rgb[2]);
  const bool has_mask = target.mask >= 0;
  const double em = has_mask ? O - target.mask : 0.0;
  const double se = e.squaredNorm();
  if (squared_error) *squared_error = se;
  const double loss = wt.rgb * se + (has_mask ? wt.mask * em * em : 0.0) + l_dist;
  if (!grad || samples.empty()) return loss;
  // sum_k w_k g_k of the distortion (its suffix sums give dL_dist/dtau_j, volume_render.h).
  double dist_total = 0, dist_prefix = 0;
  if (distortion) {
    double Tk = 1;
    for (const Sample& s : samples) {
      const double alpha = s.alpha;
      dist_total += Tk * alpha * s.dist_grad;
      Tk *= 1 - alpha;
    }
  }

  const Eigen::Vector3d dLdC = 2 * wt.rgb * e;
  const double dLdO = has_mask ? 2 * wt.mask * em : 0.0;
  const double dLdD = mean ? 2 * wt.depth * (D - target.depth) / (L_box * L_box) : 0.0;
  double Pd = 0;  // sum_{j<=k} w_j t_j
  double Ps = 0;  // sum_{j<=k} w_j ((t_j - d) / L)^2
  const double dt = o.step_ratio * grid.voxel;
  const int64_t sy = grid.dims.z(), sx = int64_t(grid.dims.y()) * grid.dims.z();
  const int64_t off[8] = {0, 1, sy, sy + 1, sx, sx + 1, sx + sy, sx + sy + 1};
  Eigen::Vector3d P = Eigen::Vector3d::Zero();
  double Tk = 1;
  for (const Sample& s : samples) {
    const double alpha = s.alpha;
    const double w = Tk * alpha;
    const double Tnext = Tk * (1 - alpha);
    double dLdtau = dLdO * T;  // dO/dtau_k = T_N
    if (distortion) {
      dist_prefix += w * s.dist_grad;
      dLdtau += wt.distortion * (Tnext * s.dist_grad - (dist_total - dist_prefix));
    }
    if (mean) {
      Pd += w * s.t;
      dLdtau += dLdD * (Tnext * s.t - (D - Pd));
    }
    if (spread) {  // the same backward as a colour: c_k = ((t_k - d) / L)^2, background at t_far
      const double c = spread_of(s.t);
      Ps += w * c;
      dLdtau += wt.depth_spread * (Tnext * c - (S - Ps));
    }
    double g[kChannels];
    for (int c = 0; c < 3; ++c) {
      P[c] += w * s.rgb[c];
      dLdtau += dLdC[c] * (Tnext * s.rgb[c] - (C[c] - P[c]));
      g[c + 1] = dLdC[c] * w * s.rgb[c] * (1 - s.rgb[c]);
    }
    g[0] = dLdtau * dt * grid.density_scale * s.dsigma;
    Tk = Tnext;
    const double fx = s.f[0], fy = s.f[1], fz = s.f[2];
    const double tw[8] = {(1 - fx) * (1 - fy) * (1 - fz), (1 - fx) * (1 - fy) * fz, (1 - fx) * fy * (1 - fz),
                          (1 - fx) * fy * fz,             fx * (1 - fy) * (1 - fz), fx * (1 - fy) * fz,
                          fx * fy * (1 - fz),             fx * fy * fz};
    for (int c = 0; c < 8; ++c) {
      const int32_t p = params.param_of_point[s.base + off[c]];
      if (p < 0) continue;  // fixed point (never the case for corners of occupied cells)
      double* q = grad + int64_t(p) * kChannels;
      const double sc = grad_scale * tw[c];
      for (int ch = 0; ch < kChannels; ++ch) q[ch] += sc * g[ch];
    }
  }
  return loss;
}

bool ray_hits_occupied(const Grid& grid, const Occupancy& occ, const Ray& ray, const MarchOptions& o) {
  bool hit = false;
  march<false>(grid, occ, ray, o, [&](const Sample&) {
    hit = true;
    return false;
  });
  return hit;
}

void ray_structure(const Grid& grid, const Occupancy& occ, const Ray& ray, const MarchOptions& o,
                   std::vector<Sample>* samples) {
  samples->clear();
  march<false>(grid, occ, ray, o, [&](const Sample& s) {
    samples->push_back(s);
    return true;
  });
}

Ray pixel_ray(const Eigen::Matrix3d& K, const Eigen::Matrix4d& c2w_gl, double u, double v) {
  // OpenCV camera axes: x right, y down, z forward; OpenGL: y up, looking down -z.
  const Eigen::Vector3d d_cv((u - K(0, 2)) / K(0, 0), (v - K(1, 2)) / K(1, 1), 1.0);
  const Eigen::Vector3d d_gl(d_cv.x(), -d_cv.y(), -d_cv.z());
  Ray r;
  r.origin = c2w_gl.block<3, 1>(0, 3);
  r.dir = (c2w_gl.topLeftCorner<3, 3>() * d_gl).normalized();
  return r;
}

}  // namespace pong::reconstruct
