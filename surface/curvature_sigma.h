// Curvature -> normal-uncertainty field of PONG eq. 12: at a point x, the mean (inward) normal, the
// principal directions as the tangent basis, and one standard deviation per principal direction.
//
//   eq. 12 (paper, kPaperLog):  sigma_m^2 = log(K_curv |kappa_m| + epsilon)
//     negative (invalid) whenever K_curv |kappa_m| + epsilon < 1; we clamp sigma_m^2 to
//     sigma_min^2 there and report `clamped`, and the derivative is 0 on the clamped side.
//   always-valid variant (default, kShiftedLog; pong-math.md):
//                               sigma_m^2 = log(1 + K_curv |kappa_m|) + sigma0^2
//     sigma0 = prior uncertainty on a flat face, grows like sqrt(log) with curvature.
// sigma is dimensionless (the std of the tangent perturbation of the unit normal, paper eq. 4);
// K_curv is a length (m). Defaults (OPEN in the paper): K_curv = 0.002 m, sigma0 = 0.1: a flat face
// gets 0.1, a 5 cm sphere (kappa 20 1/m) 0.22, a 1 mm fillet (1000 1/m) 1.05, i.e. edges are very
// uncertain and the grasp optimiser avoids them (edge-seeking, Sec. IV).
// Derivatives: d sigma_m / d kappa_m (|kappa| is not differentiable at 0: there the derivative is
// taken as 0, the mean of the one-sided ones). Derivatives with respect to x would need third
// derivatives of s and are not provided.
// Defined off the surface too (the level set through x), as the paper requires for infeasible iterates.
#pragma once

#include <Eigen/Core>
#include <string>

#include "surface/curvature.h"

namespace pong::surface {

enum class SigmaModel { kShiftedLog, kPaperLog };

struct SigmaOptions {
  SigmaModel model = SigmaModel::kShiftedLog;
  double k_curv_m = 0.002;  // K_curv (m)
  double sigma0 = 0.1;      // kShiftedLog: prior sigma at zero curvature
  double epsilon = 1.0;     // kPaperLog: the paper's epsilon (sigma^2 = log(epsilon) at kappa = 0)
  double sigma_min = 1e-3;  // kPaperLog: clamp for sigma^2 < sigma_min^2

  // Throws InputError naming the field for a non-positive or non-finite constant.
  void validate() const;
};

SigmaModel parse_sigma_model(const std::string& name);  // "shifted_log" | "paper_log"
std::string sigma_model_name(SigmaModel model);

// sigma for one curvature, and d sigma / d kappa when `derivative` is given; `clamped` reports the
// kPaperLog clamp.
double curvature_sigma(double kappa, const SigmaOptions& options, double* derivative = nullptr, bool* clamped = nullptr);

// Everything eq. 12 gives at one point.
struct ContactUncertainty {
  Eigen::Vector3d mean_normal = Eigen::Vector3d::Zero();  // inward unit normal (paper's n-bar = -grad s, normalised)
  Eigen::Vector3d v1 = Eigen::Vector3d::Zero(), v2 = Eigen::Vector3d::Zero();  // principal directions
  double sigma1 = 0, sigma2 = 0;                 // per direction
  double dsigma1_dkappa1 = 0, dsigma2_dkappa2 = 0;
  bool clamped = false;                          // kPaperLog clamp used for either direction
};

ContactUncertainty contact_uncertainty(const Curvature& curvature, const SigmaOptions& options = {});

}  // namespace pong::surface
