#include "grasp/monte_carlo.h"

#include <cmath>

#include "datasets/core/error.h"
#include "grasp/min_weight.h"
#include "grasp/pong_bound.h"

namespace pong::grasp {

void MonteCarloOptions::check() const {
  if (samples < 1) throw InputError("samples: must be >= 1, got " + std::to_string(samples));
  if (!(force_closure_tol >= 0.0 && force_closure_tol < 1.0))
    throw InputError("force_closure_tol: must be in [0, 1), got " + std::to_string(force_closure_tol));
}

MonteCarloResult monte_carlo_pfc(const ContactSet& contacts, const Eigen::Matrix2Xd& sigmas,
                                 const PyramidOptions& pyramid, const MonteCarloOptions& options,
                                 std::mt19937_64& rng) {
  pyramid.check();
  options.check();
  contacts.check(pyramid.unit_tolerance);
  check_sigmas(sigmas, contacts.size());
  const int nf = contacts.size(), ns = pyramid.n_s;
  PyramidOptions po = pyramid;
  if (options.normalize_torques) po.torque_scale *= torque_normalization(contacts, pyramid);
  // Mean generators g_ij and torque arms, fixed for all samples.
  Eigen::Matrix3Xd G(3, nf * ns), R(3, nf);
  for (int i = 0; i < nf; ++i) {
    R.col(i) = torque_arm(contacts.points.col(i), po);
    for (int j = 0; j < ns; ++j) G.col(i * ns + j) = generator(contacts.t1.col(i), contacts.t2.col(i), j, po);
  }
  MinWeightOptions mo;
  mo.force_closure_tol = options.force_closure_tol;
  MinWeightLp lp;
  MinWeightResult r;
  Matrix6Xd W(6, nf * ns);
  std::normal_distribution<double> normal(0.0, 1.0);
  MonteCarloResult out;
  out.samples = options.samples;
  for (int64_t s = 0; s < options.samples; ++s) {
    for (int i = 0; i < nf; ++i) {
      const double e1 = sigmas(0, i) * normal(rng);
      const double e2 = sigmas(1, i) * normal(rng);
      const Eigen::Vector3d n = contacts.normals.col(i) + e1 * contacts.t1.col(i) + e2 * contacts.t2.col(i);
      for (int j = 0; j < ns; ++j) {
        const Eigen::Vector3d f = n + po.mu * G.col(i * ns + j).cross(n);
        W.col(i * ns + j) << f, R.col(i).cross(f);
      }
    }
    lp.solve(W, mo, r);
    if (!r.feasible) {
      if (r.reason.find("infeasible") == std::string::npos) ++out.lp_failures;
      continue;
    }
    const bool hit = options.strict ? r.force_closure : r.lbar_star >= -options.force_closure_tol;
    if (hit) ++out.hits;
  }
  out.p = static_cast<double>(out.hits) / static_cast<double>(out.samples);
  out.standard_error = std::sqrt(out.p * (1.0 - out.p) / static_cast<double>(out.samples));
  return out;
}

}  // namespace pong::grasp
