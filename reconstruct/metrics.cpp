#include "reconstruct/metrics.h"

#include <cmath>

#include "datasets/core/error.h"

namespace pong::reconstruct {

double psnr(const std::vector<float>& a, const std::vector<float>& b) {
  if (a.size() != b.size() || a.empty()) throw InputError("psnr: images differ in size or are empty");
  double se = 0;
  for (size_t i = 0; i < a.size(); ++i) se += double(a[i] - b[i]) * (a[i] - b[i]);
  const double mse = se / a.size();
  return mse > 0 ? -10.0 * std::log10(mse) : 99.0;  // identical images: capped, not infinite
}

namespace {

// Separable 'valid' Gaussian filter of one channel: output (w - 10) x (h - 10).
std::vector<double> filter_valid(const std::vector<double>& img, int w, int h, const double* k) {
  const int ow = w - 10, oh = h - 10;
  std::vector<double> tmp(size_t(ow) * h), out(size_t(ow) * oh);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < ow; ++x) {
      double s = 0;
      for (int i = 0; i < 11; ++i) s += k[i] * img[size_t(y) * w + x + i];
      tmp[size_t(y) * ow + x] = s;
    }
  for (int y = 0; y < oh; ++y)
    for (int x = 0; x < ow; ++x) {
      double s = 0;
      for (int i = 0; i < 11; ++i) s += k[i] * tmp[size_t(y + i) * ow + x];
      out[size_t(y) * ow + x] = s;
    }
  return out;
}

}  // namespace

double ssim(const std::vector<float>& a, const std::vector<float>& b, int w, int h) {
  if (a.size() != b.size() || a.size() != size_t(w) * h * 3) throw InputError("ssim: images differ in size");
  if (w < 11 || h < 11) throw InputError("ssim: images must be at least 11x11");
  double k[11], ks = 0;
  for (int i = 0; i < 11; ++i) ks += k[i] = std::exp(-0.5 * (i - 5) * (i - 5) / (1.5 * 1.5));
  for (double& v : k) v /= ks;
  const double C1 = 0.01 * 0.01, C2 = 0.03 * 0.03;
  double total = 0;
  const size_t n = size_t(w) * h;
  for (int c = 0; c < 3; ++c) {
    std::vector<double> x(n), y(n), xx(n), yy(n), xy(n);
    for (size_t p = 0; p < n; ++p) {
      x[p] = a[p * 3 + c];
      y[p] = b[p * 3 + c];
      xx[p] = x[p] * x[p];
      yy[p] = y[p] * y[p];
      xy[p] = x[p] * y[p];
    }
    const auto mx = filter_valid(x, w, h, k), my = filter_valid(y, w, h, k), sxx = filter_valid(xx, w, h, k),
               syy = filter_valid(yy, w, h, k), sxy = filter_valid(xy, w, h, k);
    double s = 0;
    for (size_t p = 0; p < mx.size(); ++p) {
      const double vx = sxx[p] - mx[p] * mx[p], vy = syy[p] - my[p] * my[p], cxy = sxy[p] - mx[p] * my[p];
      s += ((2 * mx[p] * my[p] + C1) * (2 * cxy + C2)) / ((mx[p] * mx[p] + my[p] * my[p] + C1) * (vx + vy + C2));
    }
    total += s / mx.size();
  }
  return total / 3;
}

}  // namespace pong::reconstruct
