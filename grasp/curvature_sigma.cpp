#include "grasp/curvature_sigma.h"

#include <cmath>
#include <string>

#include "datasets/core/error.h"

namespace pong::grasp {

void CurvatureSigmaOptions::check() const {
  if (!std::isfinite(k_curv) || k_curv <= 0.0) throw InputError("k_curv: must be > 0, got " + std::to_string(k_curv));
  if (model == CurvatureModel::AlwaysValid && (!std::isfinite(sigma0) || sigma0 <= 0.0))
    throw InputError("sigma0: must be > 0, got " + std::to_string(sigma0));
  if (model == CurvatureModel::Eq12 && (!std::isfinite(epsilon) || epsilon <= 0.0))
    throw InputError("epsilon: must be > 0, got " + std::to_string(epsilon));
}

double curvature_to_sigma(double kappa, const CurvatureSigmaOptions& o, double* ds) {
  if (!std::isfinite(kappa)) throw InputError("kappa: not a finite number");
  const double a = o.k_curv * std::abs(kappa);
  double s2, c;
  if (o.model == CurvatureModel::AlwaysValid) {
    c = 1.0;
    s2 = std::log1p(a) + o.sigma0 * o.sigma0;
  } else {
    c = o.epsilon;
    s2 = std::log(a + o.epsilon);
    if (!(s2 > 0.0))
      throw NumericalError("kappa: eq. 12 gives sigma^2 = log(K_curv |kappa| + epsilon) = " + std::to_string(s2) +
                           " <= 0 for kappa = " + std::to_string(kappa) + " (use the AlwaysValid model)");
  }
  const double s = std::sqrt(s2);
  if (ds) {
    const double sgn = kappa > 0 ? 1.0 : (kappa < 0 ? -1.0 : 0.0);
    *ds = o.k_curv * sgn / (2.0 * s * (a + c));
  }
  return s;
}

CurvatureSigma curvature_sigma(double kappa1, double kappa2, const CurvatureSigmaOptions& o) {
  o.check();
  CurvatureSigma out;
  out.sigma1 = curvature_to_sigma(kappa1, o, &out.dsigma1_dkappa1);
  out.sigma2 = curvature_to_sigma(kappa2, o, &out.dsigma2_dkappa2);
  return out;
}

}  // namespace pong::grasp
