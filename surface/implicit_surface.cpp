#include "surface/implicit_surface.h"

#include <cmath>
#include <cstdio>

#include "datasets/core/error.h"

namespace pong::surface {

double ImplicitSurface::value(const Eigen::Vector3d& x) const {
  double v;
  evaluate(x, &v, nullptr, nullptr);
  return v;
}
Eigen::Vector3d ImplicitSurface::gradient(const Eigen::Vector3d& x) const {
  Eigen::Vector3d g;
  evaluate(x, nullptr, &g, nullptr);
  return g;
}
Eigen::Matrix3d ImplicitSurface::hessian(const Eigen::Vector3d& x) const {
  Eigen::Matrix3d h;
  evaluate(x, nullptr, nullptr, &h);
  return h;
}

SurfacePoint ImplicitSurface::point(const Eigen::Vector3d& x, const CurvatureOptions& options) const {
  if (!x.allFinite()) throw NumericalError("surface point: the query point is not finite");
  SurfacePoint p;
  p.x = x;
  evaluate(x, &p.value, &p.gradient, &p.hessian);
  p.curvature = curvature_from_derivatives(p.gradient, p.hessian, options);
  return p;
}

Eigen::Vector3d ImplicitSurface::project(const Eigen::Vector3d& x0, double tol, int max_iterations) const {
  return newton_project(x0, tol, max_iterations);
}

Eigen::Vector3d ImplicitSurface::newton_project(const Eigen::Vector3d& x0, double tol, int max_iterations) const {
  Eigen::Vector3d x = x0;
  for (int it = 0; it < max_iterations; ++it) {
    double v;
    Eigen::Vector3d g;
    evaluate(x, &v, &g, nullptr);
    const double g2 = g.squaredNorm();
    if (!std::isfinite(v) || !(g2 > 0)) break;
    if (std::abs(v) / std::sqrt(g2) < tol) return x;
    x -= v * g / g2;
  }
  throw NumericalError("surface projection: Newton steps onto s = 0 did not converge");
}

namespace {
std::string fmt(const char* f, double a, double b = 0) {
  char buf[128];
  std::snprintf(buf, sizeof buf, f, a, b);
  return buf;
}
}  // namespace

SphereSurface::SphereSurface(const Eigen::Vector3d& c, double r) : c_(c), r_(r) {
  if (!(r > 0) || !c.allFinite()) throw InputError("sphere surface: radius must be positive and the centre finite");
}
void SphereSurface::evaluate(const Eigen::Vector3d& x, double* v, Eigen::Vector3d* g, Eigen::Matrix3d* h) const {
  const Eigen::Vector3d d = x - c_;
  const double n = d.norm();
  const Eigen::Vector3d u = n > 0 ? Eigen::Vector3d(d / n) : Eigen::Vector3d::UnitX();
  if (v) *v = n - r_;
  if (g) *g = u;
  if (h) *h = n > 0 ? Eigen::Matrix3d((Eigen::Matrix3d::Identity() - u * u.transpose()) / n) : Eigen::Matrix3d::Zero();
}
Eigen::AlignedBox3d SphereSurface::bounds() const {
  return {c_ - Eigen::Vector3d::Constant(r_), c_ + Eigen::Vector3d::Constant(r_)};
}
std::string SphereSurface::description() const { return fmt("analytic sphere, radius %.4g m", r_); }

CylinderSurface::CylinderSurface(const Eigen::Vector3d& p, const Eigen::Vector3d& a, double r) : p_(p), a_(a.normalized()), r_(r) {
  if (!(r > 0) || !(a.norm() > 0) || !p.allFinite()) throw InputError("cylinder surface: radius and axis must be non-zero");
}
void CylinderSurface::evaluate(const Eigen::Vector3d& x, double* v, Eigen::Vector3d* g, Eigen::Matrix3d* h) const {
  const Eigen::Vector3d d0 = x - p_;
  const Eigen::Vector3d d = d0 - a_.dot(d0) * a_;
  const double n = d.norm();
  Eigen::Vector3d u = n > 0 ? Eigen::Vector3d(d / n) : reference_tangent(a_);
  if (v) *v = n - r_;
  if (g) *g = u;
  if (h) {
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - a_ * a_.transpose();
    *h = n > 0 ? Eigen::Matrix3d((P - u * u.transpose()) / n) : Eigen::Matrix3d::Zero();
  }
}
Eigen::AlignedBox3d CylinderSurface::bounds() const {
  return {Eigen::Vector3d::Constant(-1e3), Eigen::Vector3d::Constant(1e3)};
}
std::string CylinderSurface::description() const { return fmt("analytic infinite cylinder, radius %.4g m", r_); }

PlaneSurface::PlaneSurface(const Eigen::Vector3d& n, double d) : n_(n.normalized()), d_(d) {
  if (!(n.norm() > 0) || !std::isfinite(d)) throw InputError("plane surface: normal must be non-zero");
}
void PlaneSurface::evaluate(const Eigen::Vector3d& x, double* v, Eigen::Vector3d* g, Eigen::Matrix3d* h) const {
  if (v) *v = n_.dot(x) - d_;
  if (g) *g = n_;
  if (h) h->setZero();
}
Eigen::AlignedBox3d PlaneSurface::bounds() const {
  return {Eigen::Vector3d::Constant(-1e3), Eigen::Vector3d::Constant(1e3)};
}
std::string PlaneSurface::description() const { return fmt("analytic half-space, offset %.4g m", d_); }

}  // namespace pong::surface
