// Curvature-based uncertainty (Sec. IV-A): principal curvatures -> the sigmas of the normal
// perturbation along the principal directions (t1 = v1, t2 = v2).
//
//   Eq12:         sigma_m^2 = log(K_curv |kappa_m| + epsilon)          (the paper, eq. 12)
//                 Only defined when K_curv |kappa_m| + epsilon > 1: below that sigma^2 <= 0 and
//                 curvature_sigma throws NumericalError naming the value.
//   AlwaysValid:  sigma_m^2 = log(1 + K_curv |kappa_m|) + sigma0^2      (the default)
//                 sigma >= sigma0 > 0 everywhere (flat faces get the prior sigma0), grows like the paper's
//                 eq. 12 for large curvature.
// Scale (kappa in 1/m): a 5 cm sphere has kappa = 20, a 1 mm fillet 1000. With the defaults below a
// flat face gets sigma = 0.1, a 2 cm sphere 0.32, a 1 mm fillet 1.05.
// Derivative: d sigma/d kappa = K_curv sign(kappa) / (2 sigma (K_curv |kappa| + c)), c = 1 (AlwaysValid)
// or epsilon (Eq12); at kappa = 0 the one-sided derivatives differ and 0 is returned.
#pragma once

namespace pong::grasp {

enum class CurvatureModel { AlwaysValid, Eq12 };

struct CurvatureSigmaOptions {
  CurvatureModel model = CurvatureModel::AlwaysValid;
  double k_curv = 0.002;   // K_curv (m): curvature to uncertainty (OPEN)
  double sigma0 = 0.1;     // prior sigma on flat surfaces (AlwaysValid)
  double epsilon = 1.0;    // eq. 12's epsilon (Eq12 only; > 0, the paper leaves it open)
  void check() const;      // throws InputError naming the field
};

struct CurvatureSigma {
  double sigma1 = 0.0, sigma2 = 0.0;
  double dsigma1_dkappa1 = 0.0, dsigma2_dkappa2 = 0.0;
};

// Throws InputError for non-finite curvatures, NumericalError when Eq12 gives sigma^2 <= 0.
CurvatureSigma curvature_sigma(double kappa1, double kappa2, const CurvatureSigmaOptions& options = {});

// One principal curvature -> sigma and d sigma / d kappa.
double curvature_to_sigma(double kappa, const CurvatureSigmaOptions& options, double* dsigma_dkappa = nullptr);

}  // namespace pong::grasp
