#include "surface/curvature_sigma.h"

#include <cmath>

#include "datasets/core/error.h"

namespace pong::surface {

void SigmaOptions::validate() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v)) throw InputError(std::string("sigma options: ") + name + " must be positive and finite");
  };
  positive(k_curv_m, "k_curv");
  if (model == SigmaModel::kShiftedLog) {
    if (!(sigma0 >= 0) || !std::isfinite(sigma0)) throw InputError("sigma options: sigma0 must be >= 0 and finite");
  } else {
    positive(epsilon, "epsilon");
    positive(sigma_min, "sigma_min");
  }
}

SigmaModel parse_sigma_model(const std::string& name) {
  if (name == "shifted_log") return SigmaModel::kShiftedLog;
  if (name == "paper_log") return SigmaModel::kPaperLog;
  throw InputError("sigma model: unknown '" + name + "' (expected shifted_log or paper_log)");
}

std::string sigma_model_name(SigmaModel m) { return m == SigmaModel::kShiftedLog ? "shifted_log" : "paper_log"; }

double curvature_sigma(double kappa, const SigmaOptions& o, double* derivative, bool* clamped) {
  const double a = std::abs(kappa), sgn = kappa > 0 ? 1.0 : kappa < 0 ? -1.0 : 0.0;
  const double K = o.k_curv_m;
  double s2, ds2 = 0;  // sigma^2 and d sigma^2 / d kappa
  bool clamp = false;
  if (o.model == SigmaModel::kShiftedLog) {
    s2 = std::log1p(K * a) + o.sigma0 * o.sigma0;
    ds2 = K * sgn / (1 + K * a);
  } else {
    s2 = std::log(K * a + o.epsilon);  // eq. 12
    ds2 = K * sgn / (K * a + o.epsilon);
    if (!(s2 >= o.sigma_min * o.sigma_min)) {
      s2 = o.sigma_min * o.sigma_min;
      ds2 = 0;
      clamp = true;
    }
  }
  const double s = std::sqrt(s2);
  if (derivative) *derivative = s > 0 ? ds2 / (2 * s) : 0.0;
  if (clamped) *clamped = clamp;
  return s;
}

ContactUncertainty contact_uncertainty(const Curvature& c, const SigmaOptions& o) {
  ContactUncertainty u;
  u.mean_normal = -c.normal;
  u.v1 = c.dir1;
  u.v2 = c.dir2;
  bool c1 = false, c2 = false;
  u.sigma1 = curvature_sigma(c.kappa1, o, &u.dsigma1_dkappa1, &c1);
  u.sigma2 = curvature_sigma(c.kappa2, o, &u.dsigma2_dkappa2, &c2);
  u.clamped = c1 || c2;
  return u;
}

}  // namespace pong::surface
