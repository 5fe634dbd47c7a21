// Monte Carlo estimate of the probability of force closure P_fc (eq. 2) under the same model as the
// PONG bound (Sec. III-A): each random normal is n_i = nbar_i + t1_i e1 + t2_i e2 with
// e ~ N(0, diag(sigma1_i^2, sigma2_i^2)) (not renormalised), and its pyramid is regenerated with the
// MEAN generators, w_ij = T_ij n_i = [f; r x f], f = n_i + mu (g_ij x n_i) (eqs. 5-7: these forces stay
// Coulomb-compliant). A sample counts as force closure when the min-weight LP on the sampled wrenches
// (dense simplex) gives rank 6 and lbar* > force_closure_tol (strict, the default), or, with
// strict = false, when 0 is in conv(W) (lbar* >= -force_closure_tol, the event of eq. 1).
// L_fc <= P_fc holds for both events (Prop. 2). The estimate is hits/N with standard error
// sqrt(p (1 - p) / N). The caller passes the random engine, so results are reproducible.
#pragma once

#include <cstdint>
#include <random>

#include "grasp/contact_model.h"

namespace pong::grasp {

struct MonteCarloOptions {
  int64_t samples = 10000;          // N, >= 1
  bool strict = true;               // count 0 in the interior (force closure) rather than 0 in conv(W)
  double force_closure_tol = 1e-9;  // on lbar* of each sample
  bool normalize_torques = true;    // same internal torque normalisation as the metrics (no effect on the event)
  void check() const;               // throws InputError naming the field
};

struct MonteCarloResult {
  double p = 0.0;               // estimate of P_fc
  double standard_error = 0.0;  // sqrt(p (1 - p) / N)
  int64_t hits = 0;
  int64_t samples = 0;
  int64_t lp_failures = 0;      // samples whose LP did not finish (counted as not force closure)
};

// Validates the inputs (InputError naming the field).
MonteCarloResult monte_carlo_pfc(const ContactSet& contacts, const Eigen::Matrix2Xd& sigmas,
                                 const PyramidOptions& pyramid, const MonteCarloOptions& options,
                                 std::mt19937_64& rng);

}  // namespace pong::grasp
