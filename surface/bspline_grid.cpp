#include "surface/bspline_grid.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "datasets/core/error.h"

namespace pong::surface {

void check_scalar_grid(const ScalarGrid& g, const char* what) {
  const std::string w = what;
  if ((g.dims.array() < 2).any())
    throw InputError(w + ": grid needs at least 2 points per axis (dims " + std::to_string(g.dims.x()) + "x" +
                     std::to_string(g.dims.y()) + "x" + std::to_string(g.dims.z()) + ")");
  if (!(g.spacing > 0) || !std::isfinite(g.spacing)) throw InputError(w + ": grid spacing must be positive and finite");
  if (!g.origin.allFinite()) throw InputError(w + ": grid origin is not finite");
  if (int64_t(g.values.size()) != g.num_points())
    throw InputError(w + ": grid holds " + std::to_string(g.values.size()) + " values, dims need " +
                     std::to_string(g.num_points()));
  int64_t bad = 0, first = -1;
  for (int64_t p = 0; p < int64_t(g.values.size()); ++p)
    if (!std::isfinite(g.values[p])) {
      if (first < 0) first = p;
      ++bad;
    }
  if (bad > 0) {
    const int64_t k = first % g.dims.z(), j = (first / g.dims.z()) % g.dims.y(), i = first / (int64_t(g.dims.y()) * g.dims.z());
    throw InputError(w + ": " + std::to_string(bad) + " non-finite (NaN or infinite) values, first at point (" +
                     std::to_string(i) + ", " + std::to_string(j) + ", " + std::to_string(k) + ")");
  }
}

namespace {

// Applies `fn(line_pointer, stride, n)` to every grid line along `axis`.
template <class Fn>
void for_each_line(std::vector<double>& v, const Eigen::Vector3i& d, int axis, Fn fn) {
  const int64_t stride = axis == 2 ? 1 : axis == 1 ? d.z() : int64_t(d.y()) * d.z();
  const int a = axis == 0 ? 1 : 0, b = axis == 2 ? 1 : 2;  // the two other axes
  const int64_t na = d[a], nb = d[b];
  tbb::parallel_for(tbb::blocked_range<int64_t>(0, na * nb, 64), [&](const tbb::blocked_range<int64_t>& r) {
    std::vector<double> scratch(d[axis]);
    for (int64_t l = r.begin(); l != r.end(); ++l) {
      Eigen::Vector3i p = Eigen::Vector3i::Zero();
      p[a] = int(l / nb);
      p[b] = int(l % nb);
      const int64_t start = (int64_t(p.x()) * d.y() + p.y()) * d.z() + p.z();
      fn(v.data() + start, stride, int(d[axis]), scratch);
    }
  });
}

// Natural cubic spline coefficients in place: c0 = f0, c[n-1] = f[n-1], (c[i-1] + 4c[i] + c[i+1])/6 = f[i].
// Thomas algorithm on the interior rows (diagonally dominant, stable).
void prefilter_line(double* f, int64_t s, int n, std::vector<double>& cp) {
  if (n <= 2) return;
  // Unknowns c1..c_{n-2}; row i: c_{i-1} + 4 c_i + c_{i+1} = 6 f_i, with c0 and c_{n-1} known.
  std::vector<double>& d = cp;  // modified rhs; reuse a second array for the modified upper diagonal
  thread_local std::vector<double> up;
  up.resize(n);
  const double c0 = f[0], cn = f[(n - 1) * s];
  for (int i = 1; i <= n - 2; ++i) {
    double rhs = 6.0 * f[i * s];
    if (i == 1) rhs -= c0;
    if (i == n - 2) rhs -= cn;
    const double sub = i == 1 ? 0.0 : 1.0;
    const double denom = 4.0 - sub * (i == 1 ? 0.0 : up[i - 1]);
    up[i] = (i == n - 2 ? 0.0 : 1.0) / denom;
    d[i] = (rhs - sub * (i == 1 ? 0.0 : d[i - 1])) / denom;
  }
  for (int i = n - 2; i >= 1; --i) {
    const double next = i == n - 2 ? 0.0 : f[(i + 1) * s];
    f[i * s] = d[i] - up[i] * next;
  }
}

// Cubic B-spline weights and their first and second derivatives at fraction t in [0, 1).
inline void weights(double t, double w[4], double d1[4], double d2[4]) {
  const double t2 = t * t, t3 = t2 * t, u = 1 - t;
  w[0] = u * u * u / 6;
  w[1] = (3 * t3 - 6 * t2 + 4) / 6;
  w[2] = (-3 * t3 + 3 * t2 + 3 * t + 1) / 6;
  w[3] = t3 / 6;
  d1[0] = -0.5 * u * u;
  d1[1] = 1.5 * t2 - 2 * t;
  d1[2] = -1.5 * t2 + t + 0.5;
  d1[3] = 0.5 * t2;
  d2[0] = u;
  d2[1] = 3 * t - 2;
  d2[2] = -3 * t + 1;
  d2[3] = t;
}

// Per-axis weights folded onto in-range coefficient indices (linear coefficient extension).
struct AxisWeights {
  int n = 0;
  int idx[8];
  double w[8], d1[8], d2[8];
  void add(int i, double a, double b, double c) {
    for (int k = 0; k < n; ++k)
      if (idx[k] == i) {
        w[k] += a, d1[k] += b, d2[k] += c;
        return;
      }
    idx[n] = i, w[n] = a, d1[n] = b, d2[n] = c, ++n;
  }
};

// u: index coordinate on an axis with `m` coefficients (m >= 2).
inline void axis_weights(double u, int m, double h, AxisWeights* aw) {
  // Far outside, the spline is linear: evaluate at a clamped cell with t allowed beyond [0, 1)
  // would break the weights' partition; instead clamp the cell to [-2, m] and fold.
  double fl = std::floor(u);
  const double lo = -3.0, hi = double(m) + 1.0;
  double extra = 0;  // distance beyond the clamped region, handled by the linear tail
  if (fl < lo) {
    extra = u - lo;
    fl = lo;
    u = lo;
  } else if (fl > hi) {
    extra = u - hi;
    fl = hi;
    u = hi;
  }
  const int i = int(fl);
  const double t = u - fl;
  double w[4], a[4], b[4];
  weights(t, w, a, b);
  aw->n = 0;
  for (int q = 0; q < 4; ++q) {
    const int j = i - 1 + q;
    // The spline at u + extra equals value(u) + extra * slope(u) in the linear tail (second
    // derivative zero there): fold value weight w + extra * d1, slope d1, curvature 0 (exact).
    const double wv = w[q] + extra * a[q] / 1.0, wd = a[q], wdd = extra != 0 ? 0.0 : b[q];
    const double sd = wd / h, sdd = wdd / (h * h);
    if (j >= 0 && j < m) {
      aw->add(j, wv, sd, sdd);
    } else if (j < 0) {  // c[j] = (1 - j) c[0] + j c[1]
      aw->add(0, (1 - j) * wv, (1 - j) * sd, (1 - j) * sdd);
      aw->add(1, j * wv, j * sd, j * sdd);
    } else {  // c[j] = c[m-1] + (j - m + 1)(c[m-1] - c[m-2])
      const double e = j - (m - 1);
      aw->add(m - 1, (1 + e) * wv, (1 + e) * sd, (1 + e) * sdd);
      aw->add(m - 2, -e * wv, -e * sd, -e * sdd);
    }
  }
}

}  // namespace

double trilinear(const ScalarGrid& d, const Eigen::Vector3d& x) {
  Eigen::Vector3d u = (x - d.origin) / d.spacing;
  int i[3];
  double t[3];
  for (int a = 0; a < 3; ++a) {
    const double c = std::clamp(u[a], 0.0, double(d.dims[a] - 1));
    i[a] = std::min(int(c), d.dims[a] - 2);
    t[a] = c - i[a];
  }
  double v = 0;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      for (int c = 0; c < 2; ++c)
        v += d.at(i[0] + a, i[1] + b, i[2] + c) * (a ? t[0] : 1 - t[0]) * (b ? t[1] : 1 - t[1]) * (c ? t[2] : 1 - t[2]);
  return v;
}


void ray_box_interval(const Eigen::Vector3d& eye, const Eigen::Vector3d& dir, const Eigen::AlignedBox3d& box,
                      double* t0, double* t1) {
  *t0 = 0, *t1 = 1e30;
  for (int ax = 0; ax < 3; ++ax) {
    const double inv = 1.0 / dir[ax];
    double ta = (box.min()[ax] - eye[ax]) * inv, tb = (box.max()[ax] - eye[ax]) * inv;
    if (ta > tb) std::swap(ta, tb);
    *t0 = std::max(*t0, ta);
    *t1 = std::min(*t1, tb);
  }
}

ScalarGrid gaussian_smoothed(const ScalarGrid& grid, double sigma_m) {
  ScalarGrid out = grid;
  if (!(sigma_m > 0)) return out;
  const double s = sigma_m / grid.spacing;
  const int r = std::max(1, int(std::ceil(3 * s)));
  std::vector<double> kern(2 * r + 1);
  double sum = 0;
  for (int i = -r; i <= r; ++i) sum += kern[i + r] = std::exp(-0.5 * i * i / (s * s));
  for (double& k : kern) k /= sum;
  for (int axis = 0; axis < 3; ++axis)
    for_each_line(out.values, out.dims, axis, [&](double* f, int64_t st, int n, std::vector<double>& tmp) {
      for (int i = 0; i < n; ++i) tmp[i] = f[i * st];
      for (int i = 0; i < n; ++i) {
        double acc = 0;
        for (int k = -r; k <= r; ++k) acc += kern[k + r] * tmp[std::clamp(i + k, 0, n - 1)];
        f[i * st] = acc;
      }
    });
  return out;
}

BSplineGrid::BSplineGrid(const ScalarGrid& samples) {
  check_scalar_grid(samples, "B-spline grid");
  origin_ = samples.origin;
  spacing_ = samples.spacing;
  dims_ = samples.dims;
  box_ = samples.box();
  coef_ = samples.values;
  for (int axis = 0; axis < 3; ++axis)
    for_each_line(coef_, dims_, axis, [](double* f, int64_t st, int n, std::vector<double>& tmp) {
      prefilter_line(f, st, n, tmp);
    });
}

void BSplineGrid::evaluate(const Eigen::Vector3d& x, double* value, Eigen::Vector3d* gradient,
                           Eigen::Matrix3d* hessian) const {
  if (!x.allFinite() || coef_.empty()) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    if (value) *value = nan;
    if (gradient) gradient->setConstant(nan);
    if (hessian) hessian->setConstant(nan);
    return;
  }
  const Eigen::Vector3d u = (x - origin_) / spacing_;
  AxisWeights ax, ay, az;
  axis_weights(u.x(), dims_.x(), spacing_, &ax);
  axis_weights(u.y(), dims_.y(), spacing_, &ay);
  axis_weights(u.z(), dims_.z(), spacing_, &az);
  const int64_t sy = dims_.z(), sx = int64_t(dims_.y()) * dims_.z();
  double v = 0, gx = 0, gy = 0, gz = 0, hxx = 0, hyy = 0, hzz = 0, hxy = 0, hxz = 0, hyz = 0;
  for (int a = 0; a < ax.n; ++a) {
    double yv = 0, yz = 0, yzz = 0, yy = 0, yyy = 0, yyz = 0;  // sums over (b, c) for this a
    for (int b = 0; b < ay.n; ++b) {
      const double* c = coef_.data() + ax.idx[a] * sx + ay.idx[b] * sy;
      double zv = 0, zd = 0, zdd = 0;
      for (int k = 0; k < az.n; ++k) {
        const double cc = c[az.idx[k]];
        zv += cc * az.w[k];
        zd += cc * az.d1[k];
        zdd += cc * az.d2[k];
      }
      yv += ay.w[b] * zv;
      yz += ay.w[b] * zd;
      yzz += ay.w[b] * zdd;
      yy += ay.d1[b] * zv;
      yyy += ay.d2[b] * zv;
      yyz += ay.d1[b] * zd;
    }
    v += ax.w[a] * yv;
    gx += ax.d1[a] * yv;
    gy += ax.w[a] * yy;
    gz += ax.w[a] * yz;
    hxx += ax.d2[a] * yv;
    hyy += ax.w[a] * yyy;
    hzz += ax.w[a] * yzz;
    hxy += ax.d1[a] * yy;
    hxz += ax.d1[a] * yz;
    hyz += ax.w[a] * yyz;
  }
  if (value) *value = v;
  if (gradient) *gradient = {gx, gy, gz};
  if (hessian) *hessian << hxx, hxy, hxz, hxy, hyy, hyz, hxz, hyz, hzz;
}

double BSplineGrid::value(const Eigen::Vector3d& x) const {
  double v;
  evaluate(x, &v, nullptr, nullptr);
  return v;
}

}  // namespace pong::surface
