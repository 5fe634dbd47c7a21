#include "grasp/min_weight.h"

#include <Eigen/LU>
#include <cmath>

#include "datasets/core/error.h"

namespace pong::grasp {

void MinWeightOptions::check() const {
  if (!(force_closure_tol >= 0.0 && force_closure_tol < 1.0))
    throw InputError("force_closure_tol: must be in [0, 1), got " + std::to_string(force_closure_tol));
  if (!(degeneracy_tol > 0.0 && degeneracy_tol < 1e-2))
    throw InputError("degeneracy_tol: must be in (0, 0.01), got " + std::to_string(degeneracy_tol));
}

double torque_normalization(const ContactSet& c, const PyramidOptions& o) {
  double r = 0.0;
  for (int i = 0; i < c.size(); ++i) r = std::max(r, torque_arm(c.points.col(i), o).norm());
  return r > 0.0 ? r : 1.0;
}

void MinWeightLp::solve(const Matrix6Xd& W, const MinWeightOptions& o, MinWeightResult& out, int n_s) {
  const int nw = static_cast<int>(W.cols());
  A_.resize(7, nw + 1);
  b_.resize(7);
  c_.setZero(nw + 1);
  const Vector6d w1 = W.rowwise().sum();
  A_.topLeftCorner(6, nw) = W;
  A_.block(0, nw, 6, 1) = -w1;
  A_.row(6).head(nw).setOnes();
  A_(6, nw) = -nw;
  b_.head<6>() = -w1 / nw;
  b_[6] = 0.0;
  c_[nw] = 1.0;
  LpOptions lo;
  lo.degeneracy_tol = o.degeneracy_tol;
  const LpSolution& s = lp_.solve(A_, b_, c_, lo);
  out.alpha.setZero(nw);
  out.nu.setZero();
  out.degenerate = false;
  out.reason.clear();
  out.rank_deficiency = 0;
  if (s.status != LpStatus::Optimal) {
    out.feasible = false;
    out.force_closure = false;
    out.l_star = out.lbar_star = 0.0;
    out.reason = s.status == LpStatus::Infeasible
                     ? "min-weight LP infeasible: 0 is not in the affine hull of the wrenches"
                     : std::string("min-weight LP failed: ") + to_string(s.status);
    return;
  }
  out.feasible = true;
  const double s_opt = s.x[nw];
  out.l_star = 1.0 / nw - s_opt;
  out.lbar_star = nw * out.l_star;
  out.alpha = s.x.head(nw).array() + out.l_star;
  out.nu = s.y.head<6>();
  out.rank_deficiency = s.redundant_rows;
  out.force_closure = s.redundant_rows == 0 && out.lbar_star > o.force_closure_tol;
  if (s.redundant_rows > 0) {
    out.reason = "wrenches do not span wrench space (rank " + std::to_string(6 - s.redundant_rows) + " < 6)";
  } else if (!out.force_closure) {
    out.reason = "0 is not in the interior of the wrench hull (lbar* = " + std::to_string(out.lbar_star) + ")";
  }
  bool weights_nonunique = s.dual_degenerate && n_s <= 0;
  if (s.dual_degenerate && n_s > 0) {
    // Columns that can be loose (alpha > l*) at an optimum: basic ones and non-basic ones with ~0 reduced
    // cost. The optimal weights are unique up to the null space of [W_F; 1^T]; only dimensions beyond the
    // structural dependencies change the gradient.
    face_.clear();
    std::vector<char> basic(nw + 1, 0);
    for (int b : s.basis)
      if (b >= 0) basic[b] = 1;
    for (int j = 0; j < nw; ++j)
      if (basic[j] || s.reduced_costs[j] <= o.degeneracy_tol) face_.push_back(j);
    const int nfc = static_cast<int>(face_.size());
    Eigen::MatrixXd M(7, nfc);
    for (int a = 0; a < nfc; ++a) {
      M.col(a).head<6>() = W.col(face_[a]);
      M(6, a) = 1.0;
    }
    Eigen::FullPivLU<Eigen::MatrixXd> lu(M);
    lu.setThreshold(1e-9);
    const int null_dim = nfc - static_cast<int>(lu.rank());
    weights_nonunique = null_dim > structural_dependencies(face_.data(), nfc, n_s);
  }
  if (s.primal_degenerate || weights_nonunique || s.redundant_rows > 0) {
    out.degenerate = true;
    const std::string why = s.redundant_rows > 0 ? "rank-deficient wrenches"
                            : s.primal_degenerate ? "degenerate optimum (non-unique duals)"
                                                  : "degenerate optimum (non-unique weights)";
    out.reason = out.reason.empty() ? why : out.reason + "; " + why;
  }
}

MinWeightResult min_weight(const ContactSet& contacts, const PyramidOptions& pyramid,
                           const MinWeightOptions& options, bool gradient) {
  pyramid.check();
  options.check();
  contacts.check(pyramid.unit_tolerance);
  PyramidOptions po = pyramid;
  MinWeightResult out;
  if (options.normalize_torques) {
    out.torque_normalization = torque_normalization(contacts, pyramid);
    po.torque_scale *= out.torque_normalization;
  }
  const Matrix6Xd W = wrench_matrix(contacts, po);
  MinWeightLp lp;
  lp.solve(W, options, out, po.n_s);
  out.gradient.resize_zero(contacts.size());
  if (gradient && out.feasible && !out.degenerate) {
    // dl*/dW = nu alpha^T (envelope theorem). The internal torque scale is a constant here: l* does not
    // depend on it, so its dependence on x contributes nothing.
    const Matrix6Xd G = out.nu * out.alpha.transpose();
    accumulate_wrench_gradient(contacts, po, G, out.gradient);
    out.has_gradient = true;
  }
  return out;
}

bool MinWeightLp::wrench_basis(std::array<int, 6>& basis) const {
  const LpSolution& s = lp_.solution();
  if (s.status != LpStatus::Optimal || s.redundant_rows > 0) return false;
  const int nw = static_cast<int>(A_.cols()) - 1;  // the last column is s
  int m = 0;
  bool has_s = false;
  for (int b : s.basis) {
    if (b == nw) {
      has_s = true;
    } else if (b >= 0 && b < nw && m < 6) {
      basis[m++] = b;
    }
  }
  return has_s && m == 6;
}

bool is_force_closure(const ContactSet& contacts, const PyramidOptions& pyramid, const MinWeightOptions& options) {
  return min_weight(contacts, pyramid, options, false).force_closure;
}

}  // namespace pong::grasp
