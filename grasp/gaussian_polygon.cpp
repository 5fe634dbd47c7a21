#include "grasp/gaussian_polygon.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <mutex>

#include "datasets/core/error.h"

namespace pong::grasp {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kClip = 8.5;                   // standard deviations beyond which terms vanish
const double kSqrt2 = std::sqrt(2.0);
const double kTwoOverSqrtPi = 2.0 / std::sqrt(kPi);

GaussLegendreRule compute_rule(int n) {
  GaussLegendreRule rule;
  rule.nodes.resize(n);
  rule.weights.resize(n);
  for (int i = 0; i < (n + 1) / 2; ++i) {
    double x = std::cos(kPi * (i + 0.75) / (n + 0.5));
    double dp = 0.0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1.0, p1 = x;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (x * p1 - p0) / (x * x - 1.0);
      const double dx = p1 / dp;
      x -= dx;
      if (std::abs(dx) < 1e-16) break;
    }
    // Recompute the derivative at the converged root for the weight.
    double p0 = 1.0, p1 = x;
    for (int k = 2; k <= n; ++k) {
      const double p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
      p0 = p1;
      p1 = p2;
    }
    dp = n * (x * p1 - p0) / (x * x - 1.0);
    const double w = 2.0 / ((1.0 - x * x) * dp * dp);
    // x is in descending order from +1; map to [0, 1] ascending.
    rule.nodes[n - 1 - i] = 0.5 * (1.0 + x);
    rule.nodes[i] = 0.5 * (1.0 - x);
    rule.weights[n - 1 - i] = 0.5 * w;
    rule.weights[i] = 0.5 * w;
  }
  return rule;
}

struct Accum {
  double P = 0.0;
  double da1 = 0, da2 = 0, db1 = 0, db2 = 0, ds1 = 0, ds2 = 0;
};

// Interval of r in [lo, hi] where |c0 + r c1| <= bound; returns false if empty.
bool band(double c0, double c1, double bound, double lo, double hi, double& r0, double& r1) {
  if (c1 == 0.0) {
    if (std::abs(c0) > bound) return false;
    r0 = lo;
    r1 = hi;
    return true;
  }
  double u = (-bound - c0) / c1, v = (bound - c0) / c1;
  if (u > v) std::swap(u, v);
  r0 = std::max(lo, u);
  r1 = std::min(hi, v);
  return r1 > r0;
}

// Closed form of  kappa D int_{ra}^{rb} A(r) dr  times sign (erf saturated at +-1):
//   sign/4 [erf(y2(rb)/(sqrt2 s2)) - erf(y2(ra)/(sqrt2 s2))].
void analytic_piece(double a2, double b2, double s2, double ra, double rb, double sign, bool want_grad,
                    Accum& acc) {
  const double ya = (1.0 - ra) * a2 + ra * b2, yb = (1.0 - rb) * a2 + rb * b2;
  const double za = ya / (kSqrt2 * s2), zb = yb / (kSqrt2 * s2);
  acc.P += 0.25 * sign * (std::erf(zb) - std::erf(za));
  if (!want_grad) return;
  const double ea = std::exp(-za * za), eb = std::exp(-zb * zb);
  const double k = 0.25 * sign * kTwoOverSqrtPi / (kSqrt2 * s2);
  acc.da2 += k * (eb * (1.0 - rb) - ea * (1.0 - ra));
  acc.db2 += k * (eb * rb - ea * ra);
  acc.ds2 += 0.25 * sign * kTwoOverSqrtPi * (-eb * zb + ea * za) / s2;
}

// Per-node values of one panel, in fixed-capacity arrays (no allocation: nodes <= kMaxQuadratureNodes).
using NodeArray = Eigen::Array<double, Eigen::Dynamic, 1, 0, kMaxQuadratureNodes, 1>;

// Gauss-Legendre on [q0, q1] split into `panels` panels. The transcendental functions are evaluated node
// by node (glibc's scalar exp/erf are faster than Eigen's SSE2 exp on generic x86-64); the sums over the
// nodes are array reductions. With A = exp(-y2^2 / (2 s2^2)), B = erf(y1 / (sqrt2 s1)) and
// E = exp(-y1^2 / (2 s1^2)) (so dB/dy1 = 2/sqrt(pi) E / (sqrt2 s1)):
//   dS/da2 = -1/s2^2 sum w A B y2 (1-r),  dS/db2 = -1/s2^2 sum w A B y2 r,  dS/ds2 = 1/s2^3 sum w A B y2^2,
//   dS/da1 = c sum w A E (1-r),  dS/db1 = c sum w A E r,  dS/ds1 = -c/s1 sum w A E y1,  c = 2/sqrt(pi)/(sqrt2 s1).
void quadrature_piece(double a1, double a2, double b1, double b2, double s1, double s2, double q0, double q1,
                      int panels, const GaussLegendreRule& rule, bool want_grad, Accum& acc) {
  const double D = b2 - a2, D1 = b1 - a1;
  const double kappa = 1.0 / (s2 * std::sqrt(8.0 * kPi));
  const double inv2s1 = 1.0 / (kSqrt2 * s1);
  const double inv_s2sq = 1.0 / (s2 * s2);
  const int n = static_cast<int>(rule.nodes.size());
  const Eigen::Map<const Eigen::ArrayXd> node(rule.nodes.data(), n), weight(rule.weights.data(), n);
  const double h = (q1 - q0) / panels;
  double S = 0, Sa1 = 0, Sb1 = 0, Sa2 = 0, Sb2 = 0, Ss1 = 0, Ss2 = 0;
  NodeArray r(n), y1(n), y2(n), A(n), B(n), E(n), wAB(n), wAE(n);
  for (int p = 0; p < panels; ++p) {
    r = (q0 + p * h) + h * node;
    y1 = a1 + r * D1;
    y2 = a2 + r * D;
    for (int q = 0; q < n; ++q) {
      A[q] = std::exp(-0.5 * y2[q] * y2[q] * inv_s2sq);
      B[q] = std::erf(y1[q] * inv2s1);
    }
    wAB = (h * weight) * A * B;
    S += wAB.sum();
    if (!want_grad) continue;
    for (int q = 0; q < n; ++q) {
      const double z1 = y1[q] * inv2s1;
      E[q] = std::exp(-z1 * z1);
    }
    wAE = (h * weight) * A * E;
    Sa2 += (wAB * y2 * (1.0 - r)).sum();
    Sb2 += (wAB * y2 * r).sum();
    Ss2 += (wAB * y2 * y2).sum();
    Sa1 += (wAE * (1.0 - r)).sum();
    Sb1 += (wAE * r).sum();
    Ss1 += (wAE * y1).sum();
  }
  const double E0 = kappa * D * S;
  acc.P += E0;
  if (!want_grad) return;
  const double c1 = kTwoOverSqrtPi * inv2s1;
  Sa2 *= -inv_s2sq;
  Sb2 *= -inv_s2sq;
  Ss2 *= inv_s2sq / s2;
  Sa1 *= c1;
  Sb1 *= c1;
  Ss1 *= -c1 / s1;
  acc.da2 += kappa * (-S + D * Sa2);
  acc.db2 += kappa * (S + D * Sb2);
  acc.da1 += kappa * D * Sa1;
  acc.db1 += kappa * D * Sb1;
  acc.ds2 += -E0 / s2 + kappa * D * Ss2;
  acc.ds1 += kappa * D * Ss1;
}

void edge_integral(double a1, double a2, double b1, double b2, double s1, double s2, const GaussLegendreRule& rule,
                   bool want_grad, Accum& acc) {
  // Part of the edge where the Gaussian factor in y2 is not negligible.
  double p0, p1;
  if (!band(a2, b2 - a2, kClip * s2, 0.0, 1.0, p0, p1)) return;
  // Within it, the part where erf(y1/(sqrt2 s1)) is not saturated.
  double q0, q1;
  const bool inner = band(a1, b1 - a1, kClip * s1, p0, p1, q0, q1);
  if (!inner) {
    const double rm = 0.5 * (p0 + p1);
    const double sign = (a1 + rm * (b1 - a1)) >= 0 ? 1.0 : -1.0;
    analytic_piece(a2, b2, s2, p0, p1, sign, want_grad, acc);
    return;
  }
  if (q0 > p0) {
    const double rm = 0.5 * (p0 + q0);
    const double sign = (a1 + rm * (b1 - a1)) >= 0 ? 1.0 : -1.0;
    analytic_piece(a2, b2, s2, p0, q0, sign, want_grad, acc);
  }
  if (q1 < p1) {
    const double rm = 0.5 * (q1 + p1);
    const double sign = (a1 + rm * (b1 - a1)) >= 0 ? 1.0 : -1.0;
    analytic_piece(a2, b2, s2, q1, p1, sign, want_grad, acc);
  }
  const double panel = 0.25 * static_cast<double>(rule.nodes.size());
  const double span = q1 - q0;
  const double n1 = std::abs(b1 - a1) * span / (panel * s1);
  const double n2 = std::abs(b2 - a2) * span / (panel * s2);
  const int panels = std::max(1, static_cast<int>(std::ceil(std::max(n1, n2) - 1e-9)));
  quadrature_piece(a1, a2, b1, b2, s1, s2, q0, q1, std::min(panels, 64), rule, want_grad, acc);
}

}  // namespace

const GaussLegendreRule& gauss_legendre(int n) {
  if (n < kMinQuadratureNodes || n > kMaxQuadratureNodes)
    throw InputError("nodes: Gauss-Legendre nodes per edge must be in [" + std::to_string(kMinQuadratureNodes) +
                     ", " + std::to_string(kMaxQuadratureNodes) + "], got " + std::to_string(n));
  static const auto table = [] {
    auto t = std::make_unique<std::array<GaussLegendreRule, kMaxQuadratureNodes + 1>>();
    for (int k = kMinQuadratureNodes; k <= kMaxQuadratureNodes; ++k) (*t)[k] = compute_rule(k);
    return t;
  }();
  return (*table)[n];
}

double gaussian_polygon_probability(const Eigen::Ref<const Eigen::Matrix2Xd>& Y, double s1, double s2, int nodes,
                                    PolygonGradient* grad) {
  const GaussLegendreRule& rule = gauss_legendre(nodes);
  const int M = static_cast<int>(Y.cols());
  const bool want = grad != nullptr;
  if (want) {
    grad->vertices.setZero(2, M);
    grad->sigma1 = grad->sigma2 = 0.0;
  }
  double P = 0.0;
  for (int m = 0; m < M; ++m) {
    const int m1 = (m + 1) % M;
    Accum acc;
    edge_integral(Y(0, m), Y(1, m), Y(0, m1), Y(1, m1), s1, s2, rule, want, acc);
    P += acc.P;
    if (want) {
      grad->vertices(0, m) += acc.da1;
      grad->vertices(1, m) += acc.da2;
      grad->vertices(0, m1) += acc.db1;
      grad->vertices(1, m1) += acc.db2;
      grad->sigma1 += acc.ds1;
      grad->sigma2 += acc.ds2;
    }
  }
  return P;
}

}  // namespace pong::grasp
