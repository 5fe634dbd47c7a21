// A fingertip sphere against an implicit surface: the contact the synthesis problem (13) uses, with
// its derivatives with respect to the sphere's centre.
//
// PONG does not prescribe contact points (Sec. IV-B): the contact x of a fingertip is the point of the
// fingertip geometry closest to the object. For a sphere of centre c and radius r and a surface s
// (negative inside, grad s outward; surface/implicit_surface.h) that point is
//
//     x(c) = c - r n(c),   n(c) = grad s(c) / |grad s(c)|           (outward normal at the centre)
//
// exact when s is a signed distance, a first-order estimate for a density level set. Everything is
// in the object frame (the frame of s). At x the grasp metrics need (eq. 12, with our sign):
//
//     nbar = -grad s(x) / |grad s(x)|            inward mean normal
//     (v1, v2), (sigma1, sigma2)                 principal directions and eq. 12 sigmas at x
//     s(x)                                       the residual of the surface constraint (13d)
//
// Derivatives with respect to c (all 3 x 3 unless noted), for the chain rule to the joints:
//   dx/dc     = I - r P_c H_c / |g_c|                  (P = I - n n^T, H the Hessian of s)
//   ds(x)/dc  = g_x^T dx/dc                            (1 x 3)
//   dnbar/dc  = -(P_x H_x / |g_x|) dx/dc
//   dv1/dc, dv2/dc, dsigma/dc (2 x 3): central finite differences of the curvature at x (these need
//     third derivatives of s), chained through dx/dc. The principal frame is only defined up to the
//     sign of v1 and the order at umbilics: the differenced frames are sign-aligned with the frame at
//     x, and where the frame swaps within the step (an umbilic: sigma1 = sigma2) the frame derivative
//     is set to zero and `frame_derivative_valid` is false (the covariance, not the frame, is
//     continuous there, so the bound barely depends on the frame).
#pragma once

#include <Eigen/Core>

#include "surface/curvature_sigma.h"
#include "surface/implicit_surface.h"

namespace pong::grasp {

struct FingertipContactOptions {
  double radius_m = 0.012;             // fingertip sphere radius (Allegro v4 tips)
  double frame_fd_step_m = 2e-5;       // finite-difference step of the curvature derivatives
  surface::SigmaOptions sigma;         // eq. 12 (default: the always-valid shifted log)
  surface::CurvatureOptions curvature;
};

struct FingertipContact {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // c (object frame, m)
  Eigen::Vector3d point = Eigen::Vector3d::Zero();   // x (object frame, m)
  double surface_value = 0;                          // s(x) (~ m): 0 on the surface (13d)
  double centre_value = 0;                           // s(c): ~ r when touching
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // inward unit nbar at x
  Eigen::Vector3d t1 = Eigen::Vector3d::Zero(), t2 = Eigen::Vector3d::Zero();  // principal frame at x
  double kappa1 = 0, kappa2 = 0;                     // principal curvatures at x (1/m)
  double sigma1 = 0, sigma2 = 0;                     // eq. 12 at x

  // Derivatives with respect to the centre c (filled when requested).
  bool has_derivatives = false;
  bool frame_derivative_valid = true;
  Eigen::Matrix3d dpoint = Eigen::Matrix3d::Zero();
  Eigen::RowVector3d dvalue = Eigen::RowVector3d::Zero();
  Eigen::Matrix3d dnormal = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d dt1 = Eigen::Matrix3d::Zero(), dt2 = Eigen::Matrix3d::Zero();
  Eigen::Matrix<double, 2, 3> dsigma = Eigen::Matrix<double, 2, 3>::Zero();
};

// Throws NumericalError when grad s vanishes at c or at x (no normal there) or c is not finite.
FingertipContact fingertip_contact(const surface::ImplicitSurface& s, const Eigen::Vector3d& centre,
                                   const FingertipContactOptions& options, bool derivatives);

// Given partial derivatives of a metric M with respect to the contact's raw quantities (point, inward
// normal, frame axes, sigmas: grasp/contact_model.h ContactGradient columns), dM/dc (3-vector).
Eigen::Vector3d chain_to_centre(const FingertipContact& c, const Eigen::Vector3d& dM_dx, const Eigen::Vector3d& dM_dn,
                                const Eigen::Vector3d& dM_dt1, const Eigen::Vector3d& dM_dt2,
                                const Eigen::Vector2d& dM_dsigma);

}  // namespace pong::grasp
