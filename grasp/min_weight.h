// The min-weight metric of FRoGGeR and the force-closure test.
//
//   l* = max l  s.t.  W alpha = 0,  1^T alpha = 1,  alpha >= l        (W: 6 x n_w basis wrenches)
//   lbar* = n_w l* = n_f n_s l*  in (-inf, 1]
//
// l* > 0 means 0 is in the relative interior of conv(W) with every weight positive; together with
// rank W = 6 this is force closure (0 in the interior of conv(W)). l* is invariant to any invertible
// linear map of wrench space (torque reference point, torque scale).
//
// Gradient (envelope theorem): with nu the duals of the rows W alpha = 0 at the optimum,
// dl*/dW_rc = nu_r alpha*_c, then chained to x, n, t1, t2 through W (contact_model.h). Valid only at a
// non-degenerate optimum (unique primal and dual); degenerate optima (e.g. symmetric grasps such as a
// sphere grasped at a regular tetrahedron's vertices) are reported and no gradient is produced.
//
// LP form solved (dense two-phase simplex, dense_simplex.h): substitute l = 1/n_w - s, alpha = beta + l 1:
//   min s  s.t.  W beta - s W 1 = -(1/n_w) W 1,  1^T beta - n_w s = 0,  beta, s >= 0.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "grasp/contact_model.h"
#include "grasp/dense_simplex.h"

namespace pong::grasp {

struct MinWeightOptions {
  bool normalize_torques = true;   // divide torques by max_i |x_i - p| internally (conditioning; l* unchanged)
  double force_closure_tol = 1e-9; // force closure iff rank W = 6 and lbar* > force_closure_tol
  double degeneracy_tol = 1e-9;    // basic weights / reduced costs below this mark a degenerate optimum
  void check() const;              // throws InputError naming the field
};

struct MinWeightResult {
  bool feasible = false;        // the LP has a solution (0 is in the affine hull of the wrenches)
  bool force_closure = false;   // rank W = 6 and lbar* > force_closure_tol
  int rank_deficiency = 0;      // 6 - rank W (detected by the LP's redundant rows)
  double l_star = 0.0;          // l* (0 when infeasible)
  double lbar_star = 0.0;       // n_w l*
  bool degenerate = false;      // non-unique primal or dual at the optimum: no gradient
  std::string reason;           // empty, or why not force closure / why degenerate
  Eigen::VectorXd alpha;        // optimal weights (n_w), sum 1
  Vector6d nu = Vector6d::Zero();  // duals of W alpha = 0 in the wrench space used (see scale)
  double torque_normalization = 1.0;  // extra torque divisor applied internally
  bool has_gradient = false;
  ContactGradient gradient;     // dl*/dx_i, dl*/dn_i, dl*/dt1_i, dl*/dt2_i (sigma block zero)
};

// Reusable solver of the min-weight LP on a given wrench matrix (no scaling, no validation).
class MinWeightLp {
 public:
  // Fills l_star, lbar_star, feasible, force_closure, rank_deficiency, degenerate, reason, alpha, nu.
  // n_s > 0: columns are finger-major with n_s per finger, and non-unique weights that differ only along
  // the structural dependencies of a finger's wrenches (contact_model.h) are not reported as degenerate.
  void solve(const Matrix6Xd& W, const MinWeightOptions& o, MinWeightResult& out, int n_s = 0);
  // After an optimal solve whose slack s is basic (l* < 1/n_w): the six wrench columns of the optimal
  // basis. With nu, lambda the duals of the rows W alpha = 0 and 1^T alpha = 1 (lambda = l* > 0 under
  // force closure), y = nu / lambda satisfies W^T y <= 1 with equality on these columns: a facet of
  // conv(W), i.e. a dual feasible start for the VLPs' ray shooter (vlp.h), which checks it. False when
  // there is no such basis (s non-basic, redundant rows).
  bool wrench_basis(std::array<int, 6>& basis) const;

 private:
  std::vector<int> face_;
  Eigen::MatrixXd A_;
  Eigen::VectorXd b_, c_;
  DenseSimplex lp_;
};

// l*, lbar*, force closure and (optionally) the gradient for a grasp. Validates the inputs.
MinWeightResult min_weight(const ContactSet& contacts, const PyramidOptions& pyramid,
                           const MinWeightOptions& options = {}, bool gradient = false);

// Force-closure test: rank W = 6 and lbar* > options.force_closure_tol.
bool is_force_closure(const ContactSet& contacts, const PyramidOptions& pyramid,
                      const MinWeightOptions& options = {});

// The torque divisor used when normalize_torques is on: max_i |x_i - p| / torque_scale (1 if all zero).
double torque_normalization(const ContactSet& contacts, const PyramidOptions& pyramid);

}  // namespace pong::grasp
