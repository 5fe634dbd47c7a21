// Rendering a fitted grid from any pinhole camera, and evaluating it on held-out views.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "reconstruct/data.h"
#include "reconstruct/grid.h"
#include "reconstruct/volume_render.h"

namespace pong::reconstruct {

namespace fs = std::filesystem;

struct RenderedImage {
  int width = 0, height = 0;
  std::vector<float> rgb;      // h * w * 3, sRGB 0..1 (background composited)
  std::vector<float> opacity;  // h * w, 1 - final transmittance
  std::vector<float> depth;    // h * w, expected depth along the optical axis (world units), 0 if empty
  std::vector<float> median_depth;  // h * w, depth where the transmittance falls to 1/2 (0 if never)
};

// Renders pixel centres of a width x height pinhole camera (camera.h conventions) with `threads`
// threads (rows are independent: the result does not depend on the thread count).
RenderedImage render_view(const Grid& grid, const Occupancy& occ, const MarchOptions& march, const Eigen::Matrix3d& K,
                          const Eigen::Matrix4d& c2w_gl, int width, int height, int threads);

// Writes <dir>/<name>.png (colour), <name>_opacity.png (8-bit) and <name>_depth.png (16-bit, depth
// in metres / depth_unit_m where opacity > 0.5, else 0).
void write_rendered(const fs::path& dir, const std::string& name, const RenderedImage& img, double metres_per_unit,
                    double depth_unit_m = 1e-4);

struct ViewMetrics {
  int frame = -1;
  double psnr = 0, ssim = 0;
  double psnr_object = 0;  // over the ground-truth mask's pixels only (NaN without masks)
  // With ground-truth depth (synthetic captures): median |rendered - true| depth along the optical
  // axis over pixels inside the mask where the render is opaque (> 0.5), world units; NaN otherwise.
  // A proxy for how well the density's surface sits (the surface stage measures the level set).
  double depth_error_median = 0;
  // The same with the median depth (RayOutput::median_depth) over pixels inside the mask where it
  // exists: the depth of the opacity-1/2 level set, not biased by a semi-transparent shell.
  double median_depth_error_median = 0;
};

struct EvalResult {
  std::vector<ViewMetrics> views;
  double psnr = 0, ssim = 0, psnr_object = 0;  // means over the views
  double depth_error_median = 0;               // median over the views' medians (NaN without depth)
  double median_depth_error_median = 0;        // the same for the median depth
  double seconds = 0;
};

// Renders each view and compares with its target image (masked-composited when masks exist).
// With `renders_dir`, also writes the renders there (frame_XXXX*.png).
EvalResult evaluate_views(const Grid& grid, const Occupancy& occ, const MarchOptions& march,
                          const std::vector<View>& views, int threads, const fs::path* renders_dir = nullptr,
                          double metres_per_unit = 1);

}  // namespace pong::reconstruct
