// Volume rendering of a Grid (emission-absorption, Max 1995 / NeRF quadrature), forward and backward.
//
// Samples: along the part of the ray inside the occupied box, at t = t0 + (k + 0.5) dt with
// dt = step_ratio * voxel. Samples in unoccupied cells are skipped (occupancy skipping); the march
// stops when the transmittance falls below `min_transmittance` (early termination).
//   alpha_k = 1 - exp(-sigma_k dt),  T_k = prod_{j<k} (1 - alpha_j),  w_k = T_k alpha_k
//   C = sum_k w_k c_k + T_N background,  opacity O = 1 - T_N,  depth = sum_k w_k t_k / O
// Backward (exact for the quadrature): with P_k = sum_{j<=k} w_j c_j,
//   dC/dtau_k = T_{k+1} c_k - (C - P_k),   dO/dtau_k = T_N,   dC/dc_k = w_k.
// Distortion (Mip-NeRF 360, Barron et al. 2022, eq. 15, for step functions of equal width delta):
//   L_dist = sum_{i,j} w_i w_j |s_i - s_j| + 1/3 sum_i w_i^2 delta,   s = t / L
// with L the grid box's longest side (so the weight does not depend on the capture's units). It is
// small when the weights of a ray sit in one short interval: it pulls the density toward a thin,
// opaque shell (a sharp level set) instead of a thick semi-transparent one. With g_k = dL/dw_k,
//   dL/dtau_j = T_{j+1} g_j - sum_{k>j} w_k g_k      (w_k = T_k alpha_k; dw_k/dtau_j = -w_k for j < k).
// Depth (rays with a depth target d, a ray distance): the expected termination distance with the
// background term, D = sum_k w_k t_k + T_N t_far (t_far: where the ray leaves the grid box), and
//   L_depth = ((D - d) / L)^2,   dD/dtau_k = T_{k+1} t_k - (D - sum_{j<=k} w_j t_j)
// (the colour's backward pass with t as the colour and t_far as the background). Why this form:
//  - L2 on D is the maximum-likelihood fit to Gaussian sensor noise (the unbiased D = E[d]); with
//    the distortion loss keeping each ray's weights compact, D is the surface's distance;
//  - the background term makes an empty or semi-transparent ray pay (D -> t_far): depth pins both
//    where the surface is and that it is opaque there, which the one-colour faces' pixels cannot;
//  - unlike the median depth it is differentiable everywhere, unlike DS-NeRF's KL it needs no
//    per-ray sigma; L (the box's longest side, as for L_dist) makes the weight unit-free.
// Its blind spot: only the mean D is pinned, so a haze in front of the surface and a leak through it
// (the T_N t_far term) can cancel. The fits did that on the teacup's cavity floor, seen from above by
// few views and as white as the background: a floor of optical depth ~2 under a 6 mm haze, 2.5 mm
// too high at the chosen level (README Surface, "Session 15"). The spread term is the expected
// squared distance of the termination from the target, with the same background term,
//   L_spread = sum_k w_k ((t_k - d) / L)^2 + T_N ((t_far - d) / L)^2 = ((D - d) / L)^2 + Var[t] / L^2,
// so it pays for the spread as well as the bias: its minimum over the ray is an opaque step at d
// (as the line-of-sight losses of depth-supervised NeRFs: Rematas et al., Urban Radiance Fields,
// CVPR 2022). Backward: the colour's, with ((t_k - d) / L)^2 as the colour.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "reconstruct/grid.h"

namespace pong::reconstruct {

struct Ray {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d dir = Eigen::Vector3d::UnitZ();  // unit length, world frame
};

struct MarchOptions {
  double step_ratio = 0.5;          // sample spacing in voxels
  double min_transmittance = 1e-4;  // early termination
  Eigen::Vector3d background = Eigen::Vector3d::Ones();  // colour behind the grid (sRGB 0..1)
};

struct RayOutput {
  Eigen::Vector3d rgb = Eigen::Vector3d::Zero();
  double opacity = 0;
  double depth = 0;   // expected ray distance (world units) given a hit; 0 where opacity is 0
  // Ray distance where the transmittance falls to 1/2 (the "median" depth, a level set of the
  // accumulated opacity; exact within a sample for its constant density); 0 if it never does.
  double median_depth = 0;
  int samples = 0;    // samples evaluated (in occupied cells)
};

// Per-ray training target: colour (sRGB 0..1) and mask (1 object, 0 background, < 0 no mask).
struct RayTarget {
  float rgb[3] = {0, 0, 0};
  float mask = -1;
  float depth = 0;  // ray distance (world units) to the surface, from a depth map; <= 0: none
};

// Weights of the per-ray loss  w_rgb |C - gt|^2 + w_mask (O - M)^2 + w_dist L_dist + w_depth L_depth
// (see fit.h for defaults).
struct RayLossWeights {
  double rgb = 1.0;
  double mask = 0.1;
  double distortion = 0.0;  // weight of L_dist (above); 0 disables it
  double depth = 0.0;       // weight of L_depth (above), on rays with a depth target; 0 disables it
  double depth_spread = 0.0;  // weight of L_spread (above), on the same rays; 0 disables it
};

// One sample kept between the forward and backward passes.
struct Sample {
  int64_t base;        // point index of the cell's (0, 0, 0) corner
  float f[3];          // trilinear fractions within the cell
  double raw_density;  // interpolated raw density
  double rgb[3];       // activated colour
  double tau;          // sigma dt
  double alpha;        // 1 - exp(-tau)
  double dsigma;       // d softplus / d raw density = sigmoid(raw density)
  double t;            // ray distance
  double dist_grad;    // dL_dist / dw of this sample (ray_loss only)
};

// [t_enter, t_exit] of the ray in `box`; false when it misses (or the box is behind the camera).
bool intersect_box(const Ray& ray, const Eigen::AlignedBox3d& box, double* t_enter, double* t_exit);

RayOutput render_ray(const Grid& grid, const Occupancy& occ, const Ray& ray, const MarchOptions& options);

// Loss of one ray (w_rgb |C - gt|^2 + w_mask (O - M)^2 + w_dist L_dist + w_depth L_depth); when `grad` is given, adds grad_scale * d loss / d parameters into it
// (kChannels values per active parameter, see ParameterMap). `scratch` avoids allocations.
// `squared_error` (optional) receives |C - gt|^2 (for PSNR).
double ray_loss(const Grid& grid, const Occupancy& occ, const ParameterMap& params, const Ray& ray,
                const RayTarget& target, const RayLossWeights& weights, const MarchOptions& options,
                double grad_scale, double* grad, std::vector<Sample>* scratch, double* squared_error = nullptr);

// The samples of a ray that a fixed-structure solver (Levenberg-Marquardt) can touch: every sample
// in an occupied cell, without early termination (which depends on the values).
void ray_structure(const Grid& grid, const Occupancy& occ, const Ray& ray, const MarchOptions& options,
                   std::vector<Sample>* samples);

// Whether the ray has at least one sample in an occupied cell.
bool ray_hits_occupied(const Grid& grid, const Occupancy& occ, const Ray& ray, const MarchOptions& options);

// Pixel-centre ray of pixel (u, v) of a pinhole camera (camera.h conventions).
Ray pixel_ray(const Eigen::Matrix3d& K, const Eigen::Matrix4d& c2w_gl, double u, double v);

}  // namespace pong::reconstruct
