// Analytic checks of the implicit-surface interface: curvature of spheres, cylinders, planes and
// ellipsoids (including non-distance level-set functions), the tricubic B-spline's derivatives and
// extension off the grid, and the eq. 12 sigma field.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "datasets/core/error.h"
#include "surface/bspline_grid.h"
#include "surface/curvature.h"
#include "surface/curvature_sigma.h"
#include "surface/implicit_surface.h"

using namespace pong;
using namespace pong::surface;
using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

// A level-set function that is not a distance: s = (|x|^2/a^2 + y^2/b^2 + z^2/c^2 - 1) * scale.
class EllipsoidQuadric : public ImplicitSurface {
 public:
  EllipsoidQuadric(Vector3d radii, double scale) : r_(radii), k_(scale) {}
  void evaluate(const Vector3d& x, double* v, Vector3d* g, Matrix3d* h) const override {
    const Vector3d w = r_.cwiseProduct(r_).cwiseInverse();
    if (v) *v = k_ * (x.cwiseProduct(x).dot(w) - 1);
    if (g) *g = 2 * k_ * x.cwiseProduct(w);
    if (h) *h = (2 * k_ * w).asDiagonal();
  }
  Eigen::AlignedBox3d bounds() const override { return {-r_, r_}; }
  std::string description() const override { return "ellipsoid quadric"; }

 private:
  Vector3d r_;
  double k_;
};

}  // namespace

TEST(Curvature, SphereIsUmbilicWithRadialNormalAndPositiveCurvature) {
  const double r = 0.05;
  SphereSurface s({0.01, -0.02, 0.03}, r);
  std::mt19937 rng(3);
  std::normal_distribution<double> n01;
  for (int i = 0; i < 50; ++i) {
    const Vector3d d = Vector3d(n01(rng), n01(rng), n01(rng)).normalized();
    const Vector3d x = Vector3d(0.01, -0.02, 0.03) + r * d;
    const SurfacePoint p = s.point(x);
    EXPECT_NEAR(p.value, 0, 1e-15);
    EXPECT_LT((p.normal() - d).norm(), 1e-12);
    EXPECT_LT((p.inward_normal() + d).norm(), 1e-12);
    EXPECT_NEAR(p.curvature.kappa1, 1 / r, 1e-9);
    EXPECT_NEAR(p.curvature.kappa2, 1 / r, 1e-9);
    EXPECT_TRUE(p.curvature.umbilic);
    // Frame: orthonormal, right-handed, tangent, equal to the reference frame at an umbilic.
    EXPECT_NEAR(p.curvature.dir1.dot(d), 0, 1e-12);
    EXPECT_NEAR(p.curvature.dir1.cross(p.curvature.dir2).dot(d), 1, 1e-12);
    EXPECT_LT((p.curvature.dir1 - p.curvature.t1).norm(), 1e-15);
  }
  // Off the surface: the level set through x is a sphere of radius |x - c|.
  const SurfacePoint q = s.point(Vector3d(0.01, -0.02, 0.03) + Vector3d(0, 0, 0.1));
  EXPECT_NEAR(q.curvature.kappa1, 10, 1e-9);
  EXPECT_NEAR(q.value, 0.05, 1e-15);
}

TEST(Curvature, CylinderHasZeroAlongTheAxisAndInverseRadiusAround) {
  const double r = 0.02;
  const Vector3d axis = Vector3d(1, 2, -0.5).normalized();
  CylinderSurface s(Vector3d(0.1, 0, 0), axis, r);
  const Vector3d radial = axis.cross(Vector3d::UnitZ()).normalized();
  const Vector3d x = Vector3d(0.1, 0, 0) + 0.3 * axis + r * radial;
  const SurfacePoint p = s.point(x);
  EXPECT_NEAR(p.value, 0, 1e-15);
  EXPECT_NEAR(p.curvature.kappa1, 0, 1e-9);
  EXPECT_NEAR(p.curvature.kappa2, 1 / r, 1e-9);
  EXPECT_FALSE(p.curvature.umbilic);
  EXPECT_NEAR(std::abs(p.curvature.dir1.dot(axis)), 1, 1e-12);
  EXPECT_NEAR(std::abs(p.curvature.dir2.dot(axis.cross(radial))), 1, 1e-12);
  EXPECT_GE(p.curvature.dir2.dot(p.curvature.t1), 0);  // documented sign rule
  EXPECT_NEAR(p.curvature.dir1.cross(p.curvature.dir2).dot(p.normal()), 1, 1e-12);
}

TEST(Curvature, PlaneFrameIsTheReferenceFrameAndContinuous) {
  const Vector3d z(1.2, 2.3, 3.4);
  for (const Vector3d& n : {Vector3d(0, 0, 1), Vector3d(1, 0, 0), Vector3d(0.3, -0.4, 0.5).normalized()}) {
    PlaneSurface s(n, 0.01);
    const SurfacePoint p = s.point(0.01 * n + Vector3d(0.0, 0.0, 0.0).cross(n));
    EXPECT_TRUE(p.curvature.umbilic);
    EXPECT_EQ(p.curvature.kappa1, 0);
    const Vector3d t1 = (z - n.dot(z) * n).normalized();  // FRoGGeR's frame
    EXPECT_LT((p.curvature.t1 - t1).norm(), 1e-12);
    EXPECT_LT((p.curvature.t2 - n.cross(t1)).norm(), 1e-12);
    // A tiny tilt of the normal moves the frame by a tiny amount (no flips).
    const Vector3d n2 = (n + 1e-6 * t1.cross(n) + 1e-6 * t1).normalized();
    const Curvature c2 = curvature_from_derivatives(n2, Matrix3d::Zero());
    EXPECT_LT((c2.t1 - p.curvature.t1).norm(), 1e-5);
    EXPECT_LT((c2.dir1 - p.curvature.dir1).norm(), 1e-5);
  }
  // The normal parallel to the reference: the second reference takes over, the frame stays valid.
  const Curvature c = curvature_from_derivatives(z.normalized(), Matrix3d::Zero());
  EXPECT_NEAR(c.t1.norm(), 1, 1e-12);
  EXPECT_NEAR(c.t1.dot(c.normal), 0, 1e-12);
}

TEST(Curvature, ProjectedNormalisedHessianHandlesNonDistanceFunctions) {
  // Ellipsoid x^2/a^2 + y^2/b^2 + z^2/c^2 = 1 at the pole (0, 0, c): kappa = c/a^2 and c/b^2,
  // directions x and y, whatever the scale of the function.
  const double a = 0.05, b = 0.03, c = 0.02;
  for (double scale : {1e-3, 1.0, 1e4}) {
    EllipsoidQuadric e({a, b, c}, scale);
    const SurfacePoint p = e.point({0, 0, c});
    EXPECT_NEAR(p.curvature.kappa1, c / (a * a), 1e-9 * c / (a * a));
    EXPECT_NEAR(p.curvature.kappa2, c / (b * b), 1e-9 * c / (b * b));
    EXPECT_NEAR(std::abs(p.curvature.dir1.x()), 1, 1e-12);
    EXPECT_NEAR(std::abs(p.curvature.dir2.y()), 1, 1e-12);
    // -Hess(s) alone would give the wrong (scaled) answer: the test is meaningful.
    EXPECT_GT(std::abs(p.hessian(0, 0) - c / (a * a)), 1e-3 * c / (a * a));
  }
  // Gaussian curvature at a general point: K = 1 / (a^2 b^2 c^2 (x^2/a^4 + y^2/b^4 + z^2/c^4)^2).
  EllipsoidQuadric e({a, b, c}, 7.0);
  const Vector3d u = Vector3d(0.3, -0.5, 0.4).normalized();
  const Vector3d x = u.cwiseProduct(Vector3d(a, b, c));  // on the ellipsoid
  const SurfacePoint p = e.point(x);
  const double q = x.x() * x.x() / std::pow(a, 4) + x.y() * x.y() / std::pow(b, 4) + x.z() * x.z() / std::pow(c, 4);
  const double K = 1 / (a * a * b * b * c * c * q * q);
  EXPECT_NEAR(p.curvature.gaussian(), K, 1e-9 * K);
  EXPECT_NEAR(p.curvature.dir1.dot(p.normal()), 0, 1e-12);
}

TEST(Curvature, ZeroGradientIsAClearError) {
  try {
    curvature_from_derivatives(Vector3d::Zero(), Matrix3d::Identity());
    FAIL();
  } catch (const NumericalError& e) {
    EXPECT_NE(std::string(e.what()).find("zero gradient"), std::string::npos);
  }
}

TEST(Curvature, NewtonProjectionLandsOnTheSurfaceAndSqueezeTargetIsInside) {
  EllipsoidQuadric e({0.05, 0.03, 0.02}, 3.0);
  const Vector3d x = e.project({0.04, 0.02, 0.02});
  EXPECT_LT(std::abs(e.value(x)) / e.gradient(x).norm(), 1e-9);  // the documented distance tolerance
  // pong-math.md: the squeeze target 1 cm into the object is x - 0.01 grad s / |grad s|.
  const SurfacePoint p = e.point(x);
  EXPECT_LT(e.value(x - 0.01 * p.normal()), 0);
}

// ---- B-spline grid ----------------------------------------------------------------------------------

namespace {
ScalarGrid sample(const std::function<double(const Vector3d&)>& f, Vector3d origin, double h, Eigen::Vector3i dims) {
  ScalarGrid g;
  g.origin = origin;
  g.spacing = h;
  g.dims = dims;
  g.values.resize(g.num_points());
  for (int i = 0; i < dims.x(); ++i)
    for (int j = 0; j < dims.y(); ++j)
      for (int k = 0; k < dims.z(); ++k) g.values[g.index(i, j, k)] = f(g.position(i, j, k));
  return g;
}
double smooth_fn(const Vector3d& x) { return std::sin(20 * x.x()) * std::cos(13 * x.y()) + x.z() * x.z() * 30 + x.x() * x.y(); }
}  // namespace

TEST(BSplineGrid, InterpolatesSamplesAndConverges) {
  const ScalarGrid g = sample(smooth_fn, {-0.1, -0.1, -0.1}, 0.01, {21, 21, 21});
  const BSplineGrid s(g);
  for (int i = 0; i < 21; i += 3)
    for (int j = 0; j < 21; j += 4)
      for (int k = 0; k < 21; k += 5) EXPECT_NEAR(s.value(g.position(i, j, k)), g.at(i, j, k), 1e-12);
  // Between samples, in the interior: close to the function (O(h^4)).
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  double worst = 0;
  for (int n = 0; n < 200; ++n) {
    const Vector3d x(u(rng), u(rng), u(rng));
    worst = std::max(worst, std::abs(s.value(x) - smooth_fn(x)));
  }
  EXPECT_LT(worst, 2e-3);
}

TEST(BSplineGrid, GradientAndHessianMatchFiniteDifferencesOnAndOffTheGrid) {
  const ScalarGrid g = sample(smooth_fn, {-0.1, -0.1, -0.1}, 0.01, {21, 17, 19});
  const BSplineGrid s(g);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.2, 0.2);  // half the points are outside the grid box
  const double e = 1e-6;
  int outside = 0;
  for (int n = 0; n < 300; ++n) {
    const Vector3d x(u(rng), u(rng), u(rng));
    outside += !s.box().contains(x);
    double v;
    Vector3d gr;
    Matrix3d H;
    s.evaluate(x, &v, &gr, &H);
    for (int a = 0; a < 3; ++a) {
      const Vector3d d = e * Vector3d::Unit(a);
      const double fd = (s.value(x + d) - s.value(x - d)) / (2 * e);
      EXPECT_NEAR(gr[a], fd, 1e-6 * (1 + std::abs(fd))) << x.transpose();
      Vector3d gp, gm;
      s.evaluate(x + d, nullptr, &gp, nullptr);
      s.evaluate(x - d, nullptr, &gm, nullptr);
      const Vector3d hd = (gp - gm) / (2 * e);
      for (int b = 0; b < 3; ++b) EXPECT_NEAR(H(b, a), hd[b], 1e-4 * (1 + std::abs(hd[b]))) << x.transpose();
    }
    EXPECT_LT((H - H.transpose()).norm(), 1e-12);
  }
  EXPECT_GT(outside, 100);
}

TEST(BSplineGrid, IsC2AcrossTheGridBoundaryAndLinearFarOutside) {
  const ScalarGrid g = sample(smooth_fn, {-0.1, -0.1, -0.1}, 0.01, {21, 21, 21});
  const BSplineGrid s(g);
  for (const Vector3d& b : {Vector3d(0.1, 0.013, -0.02), Vector3d(-0.1, 0.05, 0.03), Vector3d(0.02, -0.03, 0.1)}) {
    const Vector3d off = b.normalized() * 0;  // placeholder to keep b as the crossing point
    (void)off;
    const int axis = std::abs(b.x()) == 0.1 ? 0 : std::abs(b.y()) == 0.1 ? 1 : 2;
    const Vector3d d = 1e-9 * Vector3d::Unit(axis);
    double v1, v2;
    Vector3d g1, g2;
    Matrix3d h1, h2;
    s.evaluate(b - d, &v1, &g1, &h1);
    s.evaluate(b + d, &v2, &g2, &h2);
    EXPECT_NEAR(v2 - v1, 2 * g1.dot(d), 1e-12);       // continuous value (difference = first order)
    EXPECT_LT((g2 - g1 - 2 * h1 * d).norm(), 1e-10);  // continuous gradient
    EXPECT_LT((h1 - h2).norm(), 1e-3 * (1 + h1.norm()));
  }
  // Far outside: finite, linear along the outside axis (second derivative 0 along it).
  for (double far : {0.5, 10.0, 1e4}) {
    const Vector3d x(far, 0.01, -0.02);
    double v;
    Vector3d gr;
    Matrix3d H;
    s.evaluate(x, &v, &gr, &H);
    EXPECT_TRUE(std::isfinite(v) && gr.allFinite() && H.allFinite());
    EXPECT_NEAR(H(0, 0), 0, 1e-9);
    const double v2 = s.value(x + Vector3d(1, 0, 0));
    EXPECT_NEAR(v2 - v, gr.x(), 1e-6 * (1 + std::abs(gr.x())));
  }
  double v;
  s.evaluate(Vector3d(NAN, 0, 0), &v, nullptr, nullptr);
  EXPECT_TRUE(std::isnan(v));
}

TEST(BSplineGrid, ReproducesLinearFunctionsEverywhere) {
  auto lin = [](const Vector3d& x) { return 0.3 + 2 * x.x() - x.y() + 0.5 * x.z(); };
  const BSplineGrid s(sample(lin, {0, 0, 0}, 0.02, {5, 6, 7}));
  // Rounding grows with the distance in grid spacings (the linear tail's weights grow like it):
  // 1e-9 relative up to ~100 spacings away, 1e-6 at 5000 spacings (100 m from a 0.1 m grid).
  for (const auto& [x, tol] : {std::pair{Vector3d(0.01, 0.02, 0.03), 1e-9}, std::pair{Vector3d(-1, 3, 0.5), 1e-9},
                               std::pair{Vector3d(100, -50, 7), 1e-6}}) {
    Vector3d gr;
    Matrix3d H;
    double v;
    s.evaluate(x, &v, &gr, &H);
    EXPECT_NEAR(v, lin(x), tol * (1 + std::abs(lin(x))));
    EXPECT_LT((gr - Vector3d(2, -1, 0.5)).norm(), tol);
    EXPECT_LT(H.norm(), 10 * tol);
  }
}

TEST(BSplineGrid, BadGridsAreRejected) {
  ScalarGrid g = sample(smooth_fn, {0, 0, 0}, 0.01, {4, 4, 4});
  g.values[g.index(1, 2, 3)] = NAN;
  try {
    BSplineGrid s(g);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("non-finite"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("(1, 2, 3)"), std::string::npos);
  }
  ScalarGrid flat = sample(smooth_fn, {0, 0, 0}, 0.01, {4, 1, 4});
  EXPECT_THROW(BSplineGrid{flat}, InputError);
}

// ---- eq. 12 -----------------------------------------------------------------------------------------

TEST(CurvatureSigma, ShiftedLogValuesAndDerivative) {
  SigmaOptions o;  // shifted log, K = 0.002 m, sigma0 = 0.1
  EXPECT_NEAR(curvature_sigma(0, o), 0.1, 1e-15);
  EXPECT_NEAR(curvature_sigma(20, o), std::sqrt(std::log(1.04) + 0.01), 1e-15);
  EXPECT_NEAR(curvature_sigma(-20, o), curvature_sigma(20, o), 0);  // |kappa|
  for (double k : {-300.0, -5.0, 3.0, 50.0, 1000.0}) {
    double d;
    curvature_sigma(k, o, &d);
    const double fd = (curvature_sigma(k + 1e-4, o) - curvature_sigma(k - 1e-4, o)) / 2e-4;
    EXPECT_NEAR(d, fd, 1e-8);
  }
}

TEST(CurvatureSigma, PaperLogIsEq12AndClampsInvalidValues) {
  SigmaOptions o;
  o.model = SigmaModel::kPaperLog;
  o.k_curv_m = 0.01;
  o.epsilon = 2.0;
  EXPECT_NEAR(curvature_sigma(100, o), std::sqrt(std::log(0.01 * 100 + 2.0)), 1e-15);
  for (double k : {-800.0, -20.0, 0.3, 50.0, 1000.0}) {  // where eq. 12 is valid: analytic = central difference
    double dk;
    curvature_sigma(k, o, &dk);
    const double h = 1e-6 * std::max(1.0, std::abs(k));
    const double fd = (curvature_sigma(k + h, o) - curvature_sigma(k - h, o)) / (2 * h);
    EXPECT_NEAR(dk, fd, 1e-6 * std::abs(fd) + 1e-12) << k;
  }
  o.epsilon = 0.5;  // log(K|kappa| + eps) < 0 for small kappa: clamped, reported
  bool clamped = false;
  double d = 1;
  EXPECT_NEAR(curvature_sigma(1, o, &d, &clamped), o.sigma_min, 1e-15);
  EXPECT_TRUE(clamped);
  EXPECT_EQ(d, 0);
  o.k_curv_m = -1;
  EXPECT_THROW(o.validate(), InputError);
}

TEST(CurvatureSigma, CylinderContactUncertaintyUsesPrincipalDirections) {
  CylinderSurface s(Vector3d::Zero(), Vector3d::UnitZ(), 0.02);
  const SurfacePoint p = s.point({0.02, 0, 0.01});
  const ContactUncertainty u = contact_uncertainty(p.curvature);
  EXPECT_LT((u.mean_normal - Vector3d(-1, 0, 0)).norm(), 1e-12);  // inward
  EXPECT_NEAR(std::abs(u.v1.z()), 1, 1e-12);                        // along the axis: flat
  EXPECT_NEAR(u.sigma1, 0.1, 1e-12);
  EXPECT_NEAR(u.sigma2, std::sqrt(std::log(1 + 0.002 * 50) + 0.01), 1e-12);
}
