#include "reconstruct/render.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "capture/image.h"
#include "reconstruct/metrics.h"

namespace pong::reconstruct {

RenderedImage render_view(const Grid& grid, const Occupancy& occ, const MarchOptions& march, const Eigen::Matrix3d& K,
                          const Eigen::Matrix4d& c2w_gl, int width, int height, int threads) {
  RenderedImage out;
  out.width = width;
  out.height = height;
  out.rgb.resize(size_t(width) * height * 3);
  out.opacity.resize(size_t(width) * height);
  out.depth.resize(size_t(width) * height);
  out.median_depth.resize(size_t(width) * height);
  const Eigen::Vector3d forward = -c2w_gl.block<3, 1>(0, 2).normalized();
  tbb::task_arena arena(std::max(1, threads));
  arena.execute([&] {
    tbb::parallel_for(0, height, [&](int y) {
      for (int x = 0; x < width; ++x) {
        const Ray ray = pixel_ray(K, c2w_gl, x + 0.5, y + 0.5);
        const RayOutput r = render_ray(grid, occ, ray, march);
        const size_t p = size_t(y) * width + x;
        for (int c = 0; c < 3; ++c) out.rgb[p * 3 + c] = float(std::clamp(r.rgb[c], 0.0, 1.0));
        out.opacity[p] = float(r.opacity);
        out.depth[p] = float(r.depth * ray.dir.dot(forward));
        out.median_depth[p] = float(r.median_depth * ray.dir.dot(forward));
      }
    });
  });
  return out;
}

void write_rendered(const fs::path& dir, const std::string& name, const RenderedImage& img, double metres_per_unit,
                    double depth_unit_m) {
  capture::ImageU8 rgb(img.width, img.height, 3), op(img.width, img.height, 1);
  capture::ImageU16 depth(img.width, img.height, 1);
  for (size_t p = 0; p < size_t(img.width) * img.height; ++p) {
    for (int c = 0; c < 3; ++c) rgb.data[p * 3 + c] = uint8_t(std::lround(255.0 * img.rgb[p * 3 + c]));
    op.data[p] = uint8_t(std::lround(255.0 * std::clamp(img.opacity[p], 0.0f, 1.0f)));
    const double counts = img.depth[p] * metres_per_unit / depth_unit_m;
    depth.data[p] = img.opacity[p] > 0.5 ? uint16_t(std::clamp(std::lround(counts), 0L, 65535L)) : 0;
  }
  capture::write_image_atomic(dir / (name + ".png"), rgb);
  capture::write_image_atomic(dir / (name + "_opacity.png"), op);
  capture::write_image_atomic(dir / (name + "_depth.png"), depth);
}

namespace {

// Upper median of the values (NaN if none); reorders them.
double median_of(std::vector<float>* v) {
  if (v->empty()) return std::nan("");
  std::nth_element(v->begin(), v->begin() + v->size() / 2, v->end());
  return (*v)[v->size() / 2];
}

}  // namespace

EvalResult evaluate_views(const Grid& grid, const Occupancy& occ, const MarchOptions& march,
                          const std::vector<View>& views, int threads, const fs::path* renders_dir,
                          double metres_per_unit) {
  const auto t0 = std::chrono::steady_clock::now();
  EvalResult res;
  for (const View& v : views) {
    const RenderedImage img = render_view(grid, occ, march, v.K, v.c2w_gl, v.width, v.height, threads);
    ViewMetrics m;
    m.frame = v.frame;
    m.psnr = psnr(img.rgb, v.rgb);
    m.ssim = ssim(img.rgb, v.rgb, v.width, v.height);
    m.psnr_object = std::nan("");
    if (!v.mask.empty()) {
      double se = 0;
      size_t n = 0;
      for (size_t p = 0; p < v.mask.size(); ++p)
        if (v.mask[p] > 0)
          for (int c = 0; c < 3; ++c, ++n) se += double(img.rgb[p * 3 + c] - v.rgb[p * 3 + c]) * (img.rgb[p * 3 + c] - v.rgb[p * 3 + c]);
      m.psnr_object = n && se > 0 ? -10 * std::log10(se / n) : 99.0;
    }
    m.depth_error_median = m.median_depth_error_median = std::nan("");
    if (!v.depth.empty() && !v.mask.empty()) {
      std::vector<float> err, err50;
      for (size_t p = 0; p < v.depth.size(); ++p) {
        if (!(v.mask[p] > 0 && v.depth[p] > 0)) continue;
        if (img.opacity[p] > 0.5f) err.push_back(std::abs(img.depth[p] - v.depth[p]));
        if (img.median_depth[p] > 0) err50.push_back(std::abs(img.median_depth[p] - v.depth[p]));
      }
      m.depth_error_median = median_of(&err);
      m.median_depth_error_median = median_of(&err50);
    }
    if (renders_dir) {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%04d", v.frame);
      write_rendered(*renders_dir, name, img, metres_per_unit);
    }
    res.views.push_back(m);
    res.psnr += m.psnr / views.size();
    res.ssim += m.ssim / views.size();
    res.psnr_object += m.psnr_object / views.size();
  }
  std::vector<float> med, med50;
  for (const auto& m : res.views) {
    if (std::isfinite(m.depth_error_median)) med.push_back(float(m.depth_error_median));
    if (std::isfinite(m.median_depth_error_median)) med50.push_back(float(m.median_depth_error_median));
  }
  res.depth_error_median = median_of(&med);
  res.median_depth_error_median = median_of(&med50);
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace pong::reconstruct
