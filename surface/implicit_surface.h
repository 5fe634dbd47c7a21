// The implicit surface every downstream stage uses (grasp synthesis, collision margins, evaluation).
//
// A surface is the zero level set of a C2 function s : R^3 -> R of the object-frame position x
// (metres). Sign convention for the whole project: s < 0 inside, s > 0 outside, so grad s points
// out of the object and -grad s / |grad s| is the inward normal (paper eq. 12 uses the opposite sign
// of s; see pong-math.md and curvature.h). s is defined everywhere, off the surface and far from the
// object too (the optimiser evaluates infeasible iterates), with finite values and derivatives for
// finite x; non-finite x gives NaN.
//
// Implementations:
//   SphereSurface, CylinderSurface, PlaneSurface   analytic signed distances (tests, references)
//   DensitySurface (density_surface.h)              a reconstruct::Grid at a density level
//   MeshSdfSurface (mesh_sdf_surface.h)             ground truth: signed distance of a mesh
// Queries are const and thread-safe.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

#include "surface/curvature.h"

namespace pong::surface {

// Everything known at one point: s, its derivatives, and the curvature of the level set through x.
struct SurfacePoint {
  Eigen::Vector3d x = Eigen::Vector3d::Zero();
  double value = 0;                                      // s(x); ~ signed distance (m) near the surface
  Eigen::Vector3d gradient = Eigen::Vector3d::Zero();    // grad s
  Eigen::Matrix3d hessian = Eigen::Matrix3d::Zero();     // Hess s
  Curvature curvature;                                   // normal, kappa1 <= kappa2, directions, frame

  const Eigen::Vector3d& normal() const { return curvature.normal; }  // outward unit
  Eigen::Vector3d inward_normal() const { return -curvature.normal; }
  // A first-order estimate of the signed distance, s / |grad s| (exact for an SDF).
  double distance_estimate() const { return value / curvature.gradient_norm; }
  // The Newton projection x - s grad s / |grad s|^2 (one step towards the surface).
  Eigen::Vector3d projected() const { return x - value * gradient / gradient.squaredNorm(); }
};

class ImplicitSurface {
 public:
  virtual ~ImplicitSurface() = default;

  // s(x) and its derivatives; any output may be null.
  virtual void evaluate(const Eigen::Vector3d& x, double* value, Eigen::Vector3d* gradient,
                        Eigen::Matrix3d* hessian) const = 0;
  // A box containing the solid {s <= 0} (metres).
  virtual Eigen::AlignedBox3d bounds() const = 0;
  // One line, e.g. "density grid 128^3 at level 35.2 (auto: silhouettes), smoothing 0.8 mm".
  virtual std::string description() const = 0;

  double value(const Eigen::Vector3d& x) const;
  Eigen::Vector3d gradient(const Eigen::Vector3d& x) const;
  Eigen::Matrix3d hessian(const Eigen::Vector3d& x) const;

  // Full evaluation. Throws NumericalError where grad s = 0 (no normal) or x is not finite.
  SurfacePoint point(const Eigen::Vector3d& x, const CurvatureOptions& options = {}) const;

  // Newton projection onto s = 0: x <- x - s g / |g|^2 until |s / |g|| < tolerance_m. Returns the
  // point reached; throws NumericalError if it does not converge in `max_iterations`. Surfaces whose
  // s is not distance-like far away (a density: flat, no gradient) override it with a better start.
  virtual Eigen::Vector3d project(const Eigen::Vector3d& x, double tolerance_m = 1e-9, int max_iterations = 50) const;

 protected:
  // The Newton iteration itself, from x.
  Eigen::Vector3d newton_project(const Eigen::Vector3d& x, double tolerance_m, int max_iterations) const;
};

// s = |x - c| - r. Gradient undefined at the centre (returns the +x direction there).
class SphereSurface : public ImplicitSurface {
 public:
  SphereSurface(const Eigen::Vector3d& centre, double radius);
  void evaluate(const Eigen::Vector3d& x, double* v, Eigen::Vector3d* g, Eigen::Matrix3d* h) const override;
  Eigen::AlignedBox3d bounds() const override;
  std::string description() const override;

 private:
  Eigen::Vector3d c_;
  double r_;
};

// Infinite circular cylinder: s = dist(x, axis line) - r. kappa1 = 0 along the axis, kappa2 = 1/r.
class CylinderSurface : public ImplicitSurface {
 public:
  CylinderSurface(const Eigen::Vector3d& point_on_axis, const Eigen::Vector3d& axis, double radius);
  void evaluate(const Eigen::Vector3d& x, double* v, Eigen::Vector3d* g, Eigen::Matrix3d* h) const override;
  Eigen::AlignedBox3d bounds() const override;  // unbounded along the axis: a huge box
  std::string description() const override;

 private:
  Eigen::Vector3d p_, a_;
  double r_;
};

// Half-space n.x <= offset: s = n.x - offset (n normalised). Every point is umbilic (kappa = 0).
class PlaneSurface : public ImplicitSurface {
 public:
  PlaneSurface(const Eigen::Vector3d& normal, double offset);
  void evaluate(const Eigen::Vector3d& x, double* v, Eigen::Vector3d* g, Eigen::Matrix3d* h) const override;
  Eigen::AlignedBox3d bounds() const override;
  std::string description() const override;

 private:
  Eigen::Vector3d n_;
  double d_;
};

}  // namespace pong::surface
