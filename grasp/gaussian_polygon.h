// Probability that a planar Gaussian Z ~ N(0, diag(sigma1^2, sigma2^2)) falls in a polygon (Prop. 1):
//
//   P[Z in poly] = 1/(sigma2 sqrt(8 pi)) sum_m D^m int_0^1 A^m(r) B^m(r) dr                   (eq. 3)
//   D^m = y2^{m+1} - y2^m,  A^m(r) = exp(-y2(r)^2 / (2 sigma2^2)),  B^m(r) = erf(y1(r) / (sigma1 sqrt 2))
//
// with y(r) = (1-r) y^m + r y^{m+1} and the vertices y^1..y^M counter-clockwise (any simple polygon).
// The line integrals use Gauss-Legendre quadrature (OPEN rule; 8 nodes reach ~1e-8 on PONG polygons,
// 16 nodes machine precision). Guards for small sigma (the 1/sigma2 factor and sharp integrands):
//  - parts of an edge with |y2| > 8.5 sigma2 are dropped (their contribution is < 3e-16 per edge);
//  - where |y1| >= 8.5 sigma1, erf = +-1 to double precision and the integral of A is done in closed form;
//  - the remaining piece is split into panels no longer than nodes/4 sigma in y1 and y2, so each panel
//    spans a few standard deviations and the rule stays accurate for any sigma > 0.
// For polygons of size comparable to sigma (the usual PONG regime) none of this changes the plain rule.
//
// Derivatives of the quadrature (with respect to every vertex coordinate and both sigmas) are exact
// derivatives of the computed sum, except for breakpoint motion, whose contribution is below 1e-15.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace pong::grasp {

constexpr int kMinQuadratureNodes = 2;
constexpr int kMaxQuadratureNodes = 64;

struct GaussLegendreRule {
  std::vector<double> nodes;    // on [0, 1], ascending
  std::vector<double> weights;  // sum 1
};

// Nodes and weights on [0, 1] (computed once, by Newton's method on the Legendre polynomial).
// Throws pong::InputError("nodes: ...") unless kMinQuadratureNodes <= n <= kMaxQuadratureNodes.
const GaussLegendreRule& gauss_legendre(int n);

struct PolygonGradient {
  Eigen::Matrix2Xd vertices;  // dP/dy^m (2 x M)
  double sigma1 = 0.0;        // dP/dsigma1
  double sigma2 = 0.0;        // dP/dsigma2
};

// P[Z in polygon]; `vertices` is 2 x M (M >= 3) counter-clockwise. If `grad` is non-null it receives the
// derivatives. sigma1, sigma2 > 0 (not checked here; see pong_bound's checks).
double gaussian_polygon_probability(const Eigen::Ref<const Eigen::Matrix2Xd>& vertices, double sigma1,
                                    double sigma2, int nodes, PolygonGradient* grad = nullptr);

}  // namespace pong::grasp
