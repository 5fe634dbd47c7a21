// The fingertip contact of synthesis (grasp/fingertip_contact.h): geometry on analytic surfaces and
// every derivative with respect to the fingertip centre against central finite differences.
#include "grasp/fingertip_contact.h"

#include <gtest/gtest.h>

#include <cmath>

#include "datasets/core/error.h"

namespace pong::grasp {
namespace {

// s(x) = sqrt(x^T D x) - 1: a smooth level-set function (not a distance) whose zero set is an
// ellipsoid with semi-axes 1/sqrt(D_ii); curvature and sigmas vary from point to point.
class EllipsoidLevelSet : public surface::ImplicitSurface {
 public:
  explicit EllipsoidLevelSet(const Eigen::Vector3d& semi_axes) {
    D_ = semi_axes.cwiseInverse().cwiseAbs2().asDiagonal();
  }
  void evaluate(const Eigen::Vector3d& x, double* v, Eigen::Vector3d* g, Eigen::Matrix3d* h) const override {
    const double f = std::sqrt(x.dot(D_ * x));
    const Eigen::Vector3d grad = D_ * x / f;
    if (v) *v = f - 1.0;
    if (g) *g = grad;
    if (h) *h = (D_ - grad * grad.transpose()) / f;
  }
  Eigen::AlignedBox3d bounds() const override { return {Eigen::Vector3d::Constant(-1), Eigen::Vector3d::Constant(1)}; }
  std::string description() const override { return "ellipsoid level set"; }

 private:
  Eigen::Matrix3d D_;
};

TEST(FingertipContact, SphereContactIsTheClosestPointOfTheFingertip) {
  const surface::SphereSurface sphere(Eigen::Vector3d(0.01, -0.02, 0.03), 0.04);
  FingertipContactOptions o;
  const Eigen::Vector3d u = Eigen::Vector3d(1, 2, -0.5).normalized();
  const double gap = 0.003;
  const Eigen::Vector3d c = Eigen::Vector3d(0.01, -0.02, 0.03) + (0.04 + o.radius_m + gap) * u;
  const FingertipContact fc = fingertip_contact(sphere, c, o, false);
  EXPECT_NEAR((fc.point - (Eigen::Vector3d(0.01, -0.02, 0.03) + (0.04 + gap) * u)).norm(), 0, 1e-12);
  EXPECT_NEAR(fc.surface_value, gap, 1e-12);
  EXPECT_NEAR(fc.centre_value, gap + o.radius_m, 1e-12);
  EXPECT_NEAR((fc.normal + u).norm(), 0, 1e-12);  // inward
  // The curvature of the level set through x: a sphere of radius R + gap.
  EXPECT_NEAR(fc.kappa1, 1.0 / (0.04 + gap), 1e-9);
  EXPECT_NEAR(fc.kappa2, 1.0 / (0.04 + gap), 1e-9);
  EXPECT_NEAR(fc.sigma1, fc.sigma2, 1e-12);
  EXPECT_NEAR(fc.t1.dot(fc.normal), 0, 1e-12);
  EXPECT_NEAR(fc.t2.dot(fc.normal), 0, 1e-12);
}

// Central differences of every output with respect to the centre.
void expect_derivatives_match(const surface::ImplicitSurface& s, const Eigen::Vector3d& c, double tol_exact,
                              double tol_frame) {
  FingertipContactOptions o;
  const FingertipContact f0 = fingertip_contact(s, c, o, true);
  ASSERT_TRUE(f0.has_derivatives);
  ASSERT_TRUE(f0.frame_derivative_valid);
  const double h = 1e-6;
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d e = Eigen::Vector3d::Zero();
    e[k] = h;
    FingertipContact fp = fingertip_contact(s, c + e, o, false);
    FingertipContact fm = fingertip_contact(s, c - e, o, false);
    for (FingertipContact* f : {&fp, &fm})
      if (f->t1.dot(f0.t1) < 0) {
        f->t1 = -f->t1;
        f->t2 = -f->t2;
      }
    const auto fd = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return Eigen::Vector3d((a - b) / (2 * h)); };
    const auto scale = [](const Eigen::Vector3d& v) { return std::max(1.0, v.norm()); };
    const Eigen::Vector3d dp = fd(fp.point, fm.point), dn = fd(fp.normal, fm.normal);
    const Eigen::Vector3d dt1 = fd(fp.t1, fm.t1), dt2 = fd(fp.t2, fm.t2);
    EXPECT_LE((f0.dpoint.col(k) - dp).norm(), tol_exact * scale(dp)) << "dpoint col " << k;
    EXPECT_NEAR(f0.dvalue[k], (fp.surface_value - fm.surface_value) / (2 * h), tol_exact * std::max(1.0, std::abs(f0.dvalue[k])));
    EXPECT_LE((f0.dnormal.col(k) - dn).norm(), tol_exact * scale(dn)) << "dnormal col " << k;
    EXPECT_LE((f0.dt1.col(k) - dt1).norm(), tol_frame * scale(dt1)) << "dt1 col " << k;
    EXPECT_LE((f0.dt2.col(k) - dt2).norm(), tol_frame * scale(dt2)) << "dt2 col " << k;
    EXPECT_NEAR(f0.dsigma(0, k), (fp.sigma1 - fm.sigma1) / (2 * h), tol_frame * std::max(1.0, std::abs(f0.dsigma(0, k))));
    EXPECT_NEAR(f0.dsigma(1, k), (fp.sigma2 - fm.sigma2) / (2 * h), tol_frame * std::max(1.0, std::abs(f0.dsigma(1, k))));
  }
}

TEST(FingertipContact, DerivativesMatchFiniteDifferencesOnAnEllipsoid) {
  // A 10 cm x 6 cm x 4 cm ellipsoid, fingertips near and off the surface at several places.
  const EllipsoidLevelSet e(Eigen::Vector3d(0.05, 0.03, 0.02));
  for (const Eigen::Vector3d& dir : {Eigen::Vector3d(1, 0.4, 0.3), Eigen::Vector3d(-0.2, 1, 0.5), Eigen::Vector3d(0.3, -0.6, -1)}) {
    const Eigen::Vector3d u = dir.normalized();
    // Scale the direction onto the ellipsoid, then push the centre out by the radius and a gap.
    const Eigen::Vector3d on = u / std::sqrt(u.dot(Eigen::Vector3d(400, 1111.1111, 2500).asDiagonal() * u));
    Eigen::Vector3d g;
    e.evaluate(on, nullptr, &g, nullptr);
    const Eigen::Vector3d c = on + (0.012 + 0.004) * g.normalized();
    SCOPED_TRACE(c.transpose());
    expect_derivatives_match(e, c, 1e-6, 1e-4);
  }
}

TEST(FingertipContact, FrameDerivativeOnACylinderFollowsTheCircumference) {
  const surface::CylinderSurface cyl(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ(), 0.03);
  expect_derivatives_match(cyl, Eigen::Vector3d(0.045, 0.01, 0.02), 1e-6, 1e-4);
}

TEST(FingertipContact, UmbilicPointsReportNoFrameDerivative) {
  const surface::SphereSurface sphere(Eigen::Vector3d::Zero(), 0.05);
  const FingertipContact fc = fingertip_contact(sphere, Eigen::Vector3d(0.07, 0.0, 0.0), {}, true);
  // On a sphere every frame is principal: the covariance is isotropic, the frame is the reference one.
  EXPECT_NEAR(fc.sigma1, fc.sigma2, 1e-12);
  EXPECT_TRUE(fc.dsigma.allFinite());
  EXPECT_TRUE(fc.dt1.allFinite());
}

TEST(FingertipContact, NoNormalIsANumericalError) {
  const surface::SphereSurface sphere(Eigen::Vector3d::Zero(), 0.05);
  // The sphere's gradient at its centre is defined as +x, so use a non-finite centre for the error.
  EXPECT_THROW(fingertip_contact(sphere, Eigen::Vector3d(NAN, 0, 0), {}, false), NumericalError);
}

}  // namespace
}  // namespace pong::grasp
