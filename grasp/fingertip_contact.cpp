#include "grasp/fingertip_contact.h"

#include <cmath>

#include "datasets/core/error.h"

namespace pong::grasp {

namespace {

struct Frame {
  Eigen::Vector3d v1, v2;
  double sigma1, sigma2, kappa1, kappa2;
};

Frame frame_at(const surface::ImplicitSurface& s, const Eigen::Vector3d& x, const FingertipContactOptions& o) {
  Eigen::Vector3d g;
  Eigen::Matrix3d h;
  s.evaluate(x, nullptr, &g, &h);
  const surface::Curvature c = surface::curvature_from_derivatives(g, h, o.curvature);
  const surface::ContactUncertainty u = surface::contact_uncertainty(c, o.sigma);
  return {u.v1, u.v2, u.sigma1, u.sigma2, c.kappa1, c.kappa2};
}

}  // namespace

FingertipContact fingertip_contact(const surface::ImplicitSurface& s, const Eigen::Vector3d& centre,
                                   const FingertipContactOptions& o, bool derivatives) {
  if (!centre.allFinite()) throw NumericalError("fingertip contact: the fingertip centre is not finite");
  FingertipContact out;
  out.centre = centre;

  double sc = 0;
  Eigen::Vector3d gc;
  Eigen::Matrix3d hc;
  s.evaluate(centre, &sc, &gc, &hc);
  const double gc_norm = gc.norm();
  if (!(gc_norm > 1e-12) || !std::isfinite(sc))
    throw NumericalError("fingertip contact: grad s vanishes at the fingertip centre (no normal)");
  const Eigen::Vector3d nc = gc / gc_norm;
  out.centre_value = sc;
  out.point = centre - o.radius_m * nc;

  double sx = 0;
  Eigen::Vector3d gx;
  Eigen::Matrix3d hx;
  s.evaluate(out.point, &sx, &gx, &hx);
  const double gx_norm = gx.norm();
  if (!(gx_norm > 1e-12) || !std::isfinite(sx))
    throw NumericalError("fingertip contact: grad s vanishes at the contact point (no normal)");
  out.surface_value = sx;
  out.normal = -gx / gx_norm;

  const Frame f0 = frame_at(s, out.point, o);
  out.t1 = f0.v1;
  out.t2 = f0.v2;
  out.sigma1 = f0.sigma1;
  out.sigma2 = f0.sigma2;
  out.kappa1 = f0.kappa1;
  out.kappa2 = f0.kappa2;
  if (!derivatives) return out;

  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d Pc = I - nc * nc.transpose();
  out.dpoint = I - o.radius_m * Pc * hc / gc_norm;
  out.dvalue = gx.transpose() * out.dpoint;
  const Eigen::Vector3d nx = gx / gx_norm;
  const Eigen::Matrix3d Px = I - nx * nx.transpose();
  const Eigen::Matrix3d dnormal_dx = -Px * hx / gx_norm;
  out.dnormal = dnormal_dx * out.dpoint;

  // Central differences of the principal frame and sigmas along the object-frame axes at x.
  Eigen::Matrix3d dt1_dx, dt2_dx;
  Eigen::Matrix<double, 2, 3> dsigma_dx;
  const double h = o.frame_fd_step_m;
  bool frame_ok = true;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d e = h * I.col(k);
    Frame fp = frame_at(s, out.point + e, o);
    Frame fm = frame_at(s, out.point - e, o);
    for (Frame* f : {&fp, &fm}) {
      const double a = f->v1.dot(f0.v1);
      if (std::abs(a) < 0.7) frame_ok = false;  // the principal frame rotated a lot: umbilic / swap
      if (a < 0) {
        f->v1 = -f->v1;
        f->v2 = -f->v2;
      }
    }
    dt1_dx.col(k) = (fp.v1 - fm.v1) / (2 * h);
    dt2_dx.col(k) = (fp.v2 - fm.v2) / (2 * h);
    dsigma_dx(0, k) = (fp.sigma1 - fm.sigma1) / (2 * h);
    dsigma_dx(1, k) = (fp.sigma2 - fm.sigma2) / (2 * h);
  }
  if (!frame_ok) {
    dt1_dx.setZero();
    dt2_dx.setZero();
  }
  out.frame_derivative_valid = frame_ok;
  out.dt1 = dt1_dx * out.dpoint;
  out.dt2 = dt2_dx * out.dpoint;
  out.dsigma = dsigma_dx * out.dpoint;
  out.has_derivatives = true;
  return out;
}

Eigen::Vector3d chain_to_centre(const FingertipContact& c, const Eigen::Vector3d& dM_dx, const Eigen::Vector3d& dM_dn,
                                const Eigen::Vector3d& dM_dt1, const Eigen::Vector3d& dM_dt2,
                                const Eigen::Vector2d& dM_dsigma) {
  return c.dpoint.transpose() * dM_dx + c.dnormal.transpose() * dM_dn + c.dt1.transpose() * dM_dt1 +
         c.dt2.transpose() * dM_dt2 + c.dsigma.transpose() * dM_dsigma;
}

}  // namespace pong::grasp
