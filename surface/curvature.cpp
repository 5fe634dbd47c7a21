#include "surface/curvature.h"

#include <cmath>

#include "datasets/core/error.h"

namespace pong::surface {

Eigen::Vector3d reference_tangent(const Eigen::Vector3d& n, const Eigen::Vector3d& reference) {
  Eigen::Vector3d z = reference.normalized();
  Eigen::Vector3d t = z - n.dot(z) * n;
  if (t.norm() < 1e-6) {  // n parallel to the reference: use the second one
    z = Eigen::Vector3d(reference.z(), -reference.x(), reference.y()).normalized();
    t = z - n.dot(z) * n;
  }
  return t.normalized();
}

Curvature curvature_from_derivatives(const Eigen::Vector3d& g, const Eigen::Matrix3d& H, const CurvatureOptions& o) {
  if (!g.allFinite() || !H.allFinite()) throw NumericalError("curvature: non-finite gradient or Hessian");
  const double gn = g.norm();
  if (!(gn > 0)) throw NumericalError("curvature: zero gradient, the level set has no normal here");
  Curvature c;
  c.gradient_norm = gn;
  c.normal = g / gn;
  c.t1 = reference_tangent(c.normal, o.reference);
  c.t2 = c.normal.cross(c.t1);
  // S = P H P / |g| restricted to the tangent plane, in the (t1, t2) basis: P t = t for tangent t.
  const double a = c.t1.dot(H * c.t1) / gn, b = 0.5 * (c.t1.dot(H * c.t2) + c.t2.dot(H * c.t1)) / gn,
               d = c.t2.dot(H * c.t2) / gn;
  c.shape_operator << a, b, b, d;
  const double mean = 0.5 * (a + d), half_gap = std::hypot(0.5 * (a - d), b);
  c.kappa1 = mean - half_gap;
  c.kappa2 = mean + half_gap;
  const double scale = std::max(std::abs(c.kappa1), std::abs(c.kappa2));
  c.umbilic = 2 * half_gap <= o.umbilic_relative * scale + o.umbilic_absolute;
  if (c.umbilic) {
    c.dir1 = c.t1;
    c.dir2 = c.t2;
  } else {
    // Eigenvector of the larger eigenvalue at angle theta = atan2(2b, a - d) / 2 in (-pi/2, pi/2]:
    // d2 = cos t1 + sin t2 (so d2 . t1 >= 0), d1 = sin t1 - cos t2 (then n x d1 = d2).
    const double th = 0.5 * std::atan2(2 * b, a - d);
    c.dir2 = std::cos(th) * c.t1 + std::sin(th) * c.t2;
    c.dir1 = std::sin(th) * c.t1 - std::cos(th) * c.t2;
  }
  return c;
}

}  // namespace pong::surface
