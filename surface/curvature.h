// Normals, principal curvatures and principal directions of a level set {s = c} of any C2 function s
// (a signed distance or a density), and the stable tangent frame used by the grasp stage.
//
// Conventions (the project's, see shared/design/pong-math.md):
//  - s < 0 inside, s > 0 outside; the outward unit normal is n = grad s / |grad s|, the inward one -n
//    (the paper's n-bar of eq. 12, which assumes s grows into the object, is our -n).
//  - Shape operator (valid for any level-set function, not only |grad s| = 1):
//        S = P Hess(s) P / |grad s|,   P = I - n n^T,
//    restricted to the tangent plane. Its eigenpairs are the principal curvatures and directions
//    (PONG Sec. IV-A; for an SDF this is the paper's "eigenpairs of the Hessian").
//  - Sign: kappa > 0 where the surface bends away from the outward normal (convex): a sphere of
//    radius r has kappa1 = kappa2 = +1/r, the inside of a hole is negative. kappa1 <= kappa2 (1/m).
//  - Reference tangent frame (FRoGGeR): t1 = normalize(z - (n.z) n) with z = (1.2, 2.3, 3.4),
//    t2 = n x t1. It is continuous in n except at n = +-z/|z|, where a second reference
//    (3.4, -1.2, 2.3) takes over (only within 1e-6 rad of those two normals).
//  - Principal directions: d1 (for kappa1), d2 = n x d1, so (d1, d2, n) is right-handed, with the
//    sign fixed by d2 . t1 >= 0 (deterministic). At umbilic points (kappa2 - kappa1 below the
//    tolerance: spheres, planes) they are undefined and are set to the reference frame
//    (d1, d2) = (t1, t2). Any tangent basis gives the same eq. 12 covariance there because
//    sigma1 = sigma2, so the covariance is continuous through umbilics even though d1 is not.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace pong::surface {

struct CurvatureOptions {
  Eigen::Vector3d reference = Eigen::Vector3d(1.2, 2.3, 3.4);  // FRoGGeR's z
  // Umbilic when kappa2 - kappa1 <= relative * max(|kappa1|, |kappa2|) + absolute (1/m).
  double umbilic_relative = 1e-6;
  double umbilic_absolute = 1e-6;
};

struct Curvature {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // outward unit normal grad s / |grad s|
  double gradient_norm = 0;                            // |grad s|
  double kappa1 = 0, kappa2 = 0;                       // principal curvatures, kappa1 <= kappa2 (1/m)
  Eigen::Vector3d dir1 = Eigen::Vector3d::UnitX();     // principal direction of kappa1 (unit, tangent)
  Eigen::Vector3d dir2 = Eigen::Vector3d::UnitY();     // n x dir1
  Eigen::Vector3d t1 = Eigen::Vector3d::UnitX();       // reference frame (continuous in n)
  Eigen::Vector3d t2 = Eigen::Vector3d::UnitY();
  bool umbilic = false;
  Eigen::Matrix2d shape_operator = Eigen::Matrix2d::Zero();  // S in the (t1, t2) basis

  Eigen::Vector3d inward_normal() const { return -normal; }
  double mean() const { return 0.5 * (kappa1 + kappa2); }
  double gaussian() const { return kappa1 * kappa2; }
};

// The reference tangent direction t1 for unit normal n (see the top of the file).
Eigen::Vector3d reference_tangent(const Eigen::Vector3d& n, const Eigen::Vector3d& reference = {1.2, 2.3, 3.4});

// Curvature of the level set through a point from s's gradient and Hessian there.
// Throws NumericalError when the gradient is zero or anything is non-finite (no normal exists).
Curvature curvature_from_derivatives(const Eigen::Vector3d& gradient, const Eigen::Matrix3d& hessian,
                                     const CurvatureOptions& options = {});

}  // namespace pong::surface
