#include "surface/level_selection.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "capture/image.h"
#include "datasets/core/error.h"

namespace pong::surface {

std::string level_method_name(LevelMethod m) {
  switch (m) {
    case LevelMethod::kUser: return "user";
    case LevelMethod::kGradient: return "gradient";
    case LevelMethod::kSilhouettes: return "silhouettes";
  }
  return "?";
}

Json LevelChoice::to_json() const {
  Json j;
  j["value"] = level;
  j["method"] = level_method_name(method);
  j["reason"] = reason;
  j["gradient_score"] = gradient_score;
  if (silhouette_iou >= 0) {
    j["silhouette_iou"] = silhouette_iou;
    j["views_used"] = views_used;
  }
  Json curve = Json::array();
  for (size_t i = 0; i < candidate_levels.size(); ++i) {
    Json c = {{"level", candidate_levels[i]}, {"gradient_score", gradient_scores[i]}};
    if (i < silhouette_ious.size()) c["silhouette_iou"] = silhouette_ious[i];
    curve.push_back(c);
  }
  j["candidates"] = curve;
  return j;
}

namespace {

std::string fmt(const char* f, double a, double b = 0, double c = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

std::vector<double> central_gradient_magnitude(const ScalarGrid& d) {
  std::vector<double> g(d.values.size());
  const Eigen::Vector3i n = d.dims;
  tbb::parallel_for(tbb::blocked_range<int>(0, n.x()), [&](const tbb::blocked_range<int>& r) {
    for (int i = r.begin(); i != r.end(); ++i)
      for (int j = 0; j < n.y(); ++j)
        for (int k = 0; k < n.z(); ++k) {
          auto c = [&](int a, int b, int e) {
            return d.at(std::clamp(a, 0, n.x() - 1), std::clamp(b, 0, n.y() - 1), std::clamp(e, 0, n.z() - 1));
          };
          const double gx = c(i + 1, j, k) - c(i - 1, j, k), gy = c(i, j + 1, k) - c(i, j - 1, k),
                       gz = c(i, j, k + 1) - c(i, j, k - 1);
          g[d.index(i, j, k)] = std::sqrt(gx * gx + gy * gy + gz * gz) / (2 * d.spacing);
        }
  });
  return g;
}

}  // namespace

std::vector<double> gradient_scores(const ScalarGrid& d, const std::vector<double>& levels) {
  const std::vector<double> g = central_gradient_magnitude(d);
  const int L = int(levels.size());
  struct Acc {
    std::vector<double> sum;
    std::vector<int64_t> cnt;
  };
  const Eigen::Vector3i n = d.dims;
  Acc total = tbb::parallel_reduce(
      tbb::blocked_range<int>(0, n.x()), Acc{std::vector<double>(L, 0), std::vector<int64_t>(L, 0)},
      [&](const tbb::blocked_range<int>& r, Acc acc) {
        for (int i = r.begin(); i != r.end(); ++i)
          for (int j = 0; j < n.y(); ++j)
            for (int k = 0; k < n.z(); ++k) {
              const int64_t p = d.index(i, j, k);
              const double v = d.values[p];
              const int64_t q[3] = {i + 1 < n.x() ? d.index(i + 1, j, k) : -1, j + 1 < n.y() ? d.index(i, j + 1, k) : -1,
                                    k + 1 < n.z() ? d.index(i, j, k + 1) : -1};
              for (int a = 0; a < 3; ++a) {
                if (q[a] < 0) continue;
                const double w = d.values[q[a]];
                const double lo = std::min(v, w), hi = std::max(v, w);
                if (!(hi > lo)) continue;
                // levels in (lo, hi]
                auto b = std::upper_bound(levels.begin(), levels.end(), lo);
                auto e = std::upper_bound(levels.begin(), levels.end(), hi);
                const double gm = 0.5 * (g[p] + g[q[a]]);
                for (auto it = b; it != e; ++it) {
                  acc.sum[it - levels.begin()] += gm;
                  ++acc.cnt[it - levels.begin()];
                }
              }
            }
        return acc;
      },
      [](Acc a, const Acc& b) {
        for (size_t i = 0; i < a.sum.size(); ++i) a.sum[i] += b.sum[i], a.cnt[i] += b.cnt[i];
        return a;
      });
  std::vector<double> out(L, 0);
  for (int l = 0; l < L; ++l) out[l] = total.cnt[l] ? total.sum[l] / double(total.cnt[l]) : 0;
  return out;
}

LevelChoice select_level(const ScalarGrid& d, const LevelOptions& o) {
  check_scalar_grid(d, "level selection");
  const auto [lo_it, hi_it] = std::minmax_element(d.values.begin(), d.values.end());
  const double lo = *lo_it, hi = *hi_it;
  LevelChoice choice;
  if (o.user_level) {
    const double L = *o.user_level;
    if (!std::isfinite(L) || !(L > lo && L < hi))
      throw InputError(fmt("no surface at density level %.6g: the smoothed density spans [%.6g, %.6g]", L, lo, hi));
    choice.level = L;
    choice.method = LevelMethod::kUser;
    choice.reason = fmt("given by the user (--level %.6g)", L);
    choice.gradient_score = gradient_scores(d, {L})[0];
    return choice;
  }
  if (!(hi > 0) || !(hi > lo))
    throw InputError(fmt("no level crossing: the smoothed density is constant or empty (range [%.6g, %.6g]); "
                         "the grid holds no object", lo, hi));
  if (o.candidates < 2) throw InputError("level selection: need at least 2 candidate levels");
  const double a = std::max(1e-3 * hi, lo + 1e-9 * (hi - lo)), b = 0.999 * hi;
  std::vector<double> levels(o.candidates);
  for (int i = 0; i < o.candidates; ++i) levels[i] = a * std::pow(b / a, double(i) / (o.candidates - 1));
  // Keep only levels that cross the density strictly.
  levels.erase(std::remove_if(levels.begin(), levels.end(), [&](double l) { return !(l > lo && l < hi); }), levels.end());
  if (levels.empty()) throw InputError("no level crossing: no candidate level lies inside the density's range");
  const std::vector<double> gs = gradient_scores(d, levels);
  choice.candidate_levels = levels;
  choice.gradient_scores = gs;

  std::vector<int> allowed(levels.size());
  for (size_t i = 0; i < levels.size(); ++i) allowed[i] = int(i);

  if (o.capture) {
    // Silhouettes.
    const capture::Capture& cap = *o.capture;
    const double mpu = cap.metres_per_unit;
    const Eigen::AlignedBox3d box = d.box();
    std::vector<double> iou_sum(levels.size(), 0.0);
    int views = 0;
    for (const auto& f : cap.frames) {
      if (f.intrinsics.distorted()) continue;
      if (!f.mask_path && !f.mask_in_alpha) continue;
      capture::ImageU8 mask;
      int ch = 0;
      if (f.mask_path) {
        mask = capture::read_image(*f.mask_path, 1);
      } else {
        mask = capture::read_image(f.image_path, 4);
        ch = 3;
      }
      const int W = mask.width, H = mask.height;
      const auto& in = f.intrinsics;
      const double sx = double(W) / in.width, sy = double(H) / in.height;  // masks may be stored at the image size
      const int stride = std::max(1, int(std::sqrt(double(W) * H / o.rays_per_view)));
      const Eigen::Matrix4d c2w = f.c2w_cv();
      const Eigen::Vector3d eye = c2w.block<3, 1>(0, 3) * mpu;
      std::vector<std::pair<float, uint8_t>> rays;  // max density, mask
      for (int v = stride / 2; v < H; v += stride)
        for (int u = stride / 2; u < W; u += stride) rays.push_back({0.f, uint8_t(mask.at(u, v, ch) > 127)});
      const int nu = (W - stride / 2 + stride - 1) / stride;
      tbb::parallel_for(tbb::blocked_range<size_t>(0, rays.size()), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t ri = r.begin(); ri != r.end(); ++ri) {
          const int u = stride / 2 + int(ri % nu) * stride, v = stride / 2 + int(ri / nu) * stride;
          const Eigen::Vector3d dc((u + 0.5) / sx - in.cx, (v + 0.5) / sy - in.cy, 0);
          const Eigen::Vector3d dir = (c2w.block<3, 3>(0, 0) * Eigen::Vector3d(dc.x() / in.fx, dc.y() / in.fy, 1)).normalized();
          double t0 = 0, t1 = 0;
          ray_box_interval(eye, dir, box, &t0, &t1);
          double m = 0;
          for (double t = t0; t <= t1; t += 0.5 * d.spacing) m = std::max(m, trilinear(d, eye + t * dir));
          rays[ri].first = float(m);
        }
      });
      for (size_t l = 0; l < levels.size(); ++l) {
        int64_t inter = 0, uni = 0;
        for (const auto& [m, inside] : rays) {
          const bool s = m > levels[l];
          inter += s && inside;
          uni += s || inside;
        }
        iou_sum[l] += uni ? double(inter) / double(uni) : 1.0;
      }
      ++views;
    }
    if (views == 0)
      throw InputError(cap.root.string() + ": no frame with a mask and an undistorted camera; cannot choose the level by silhouettes");
    std::vector<double> iou(levels.size());
    for (size_t l = 0; l < levels.size(); ++l) iou[l] = iou_sum[l] / views;
    const double best = *std::max_element(iou.begin(), iou.end());
    allowed.clear();
    for (size_t l = 0; l < levels.size(); ++l)
      if (iou[l] >= best - o.plateau) allowed.push_back(int(l));
    choice.silhouette_ious = iou;
    choice.views_used = views;
    choice.method = LevelMethod::kSilhouettes;
  } else {
    choice.method = LevelMethod::kGradient;
  }
  int pick = allowed.front();
  for (int l : allowed)
    if (gs[l] > gs[pick]) pick = l;
  choice.level = levels[pick];
  choice.gradient_score = gs[pick];
  if (choice.method == LevelMethod::kSilhouettes) {
    choice.silhouette_iou = choice.silhouette_ious[pick];
    choice.reason = fmt("automatic: best mean silhouette IoU %.4f over %.0f masked views; among %.0f levels on the IoU "
                        "plateau, the largest mean |grad rho|",
                        choice.silhouette_iou, double(choice.views_used), double(allowed.size()));
  } else {
    choice.reason = fmt("automatic: largest mean |grad rho| (%.4g per m) over %.0f candidate levels (no capture masks)",
                        choice.gradient_score, double(levels.size()));
  }
  return choice;
}

}  // namespace pong::surface
