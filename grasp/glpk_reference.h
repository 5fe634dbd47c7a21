// The straightforward path, solved with GLPK: one LP per (finger, edge, direction) for the VLPs of
// eq. 27 and the min-weight LP as written. Used as the reference in tests and as the baseline in the
// benchmark. Results use the same second stage as the fast path (pong_from_vlps), so any difference
// comes from the LP solutions.
#pragma once

#include <memory>

#include "grasp/pong_bound.h"

namespace pong::grasp {

struct GlpkLpResult {
  bool optimal = false;
  double value = 0.0;              // l* or theta
  Vector6d nu = Vector6d::Zero();  // sensitivities: dl*/dW = nu alpha^T; d theta = nu . (theta dv + dW alpha)
  Eigen::VectorXd alpha;           // optimal weights (n_w)
  bool degenerate = false;         // a basic variable or a non-basic reduced cost at ~0
  int glpk_return = 0;             // glp_simplex return code
  int glpk_status = 0;             // glp_get_status
};

// l* = max l s.t. W alpha = 0, 1^T alpha = 1, alpha >= l (l free), solved by GLPK's primal simplex.
GlpkLpResult glpk_min_weight(const Matrix6Xd& W);

// The VLP (27) for one ray v: max theta s.t. theta v + W alpha = 0, 1^T alpha = 1, alpha, theta >= 0.
class GlpkVlpSolver {
 public:
  explicit GlpkVlpSolver(const Matrix6Xd& W);
  ~GlpkVlpSolver();
  GlpkVlpSolver(const GlpkVlpSolver&) = delete;
  GlpkVlpSolver& operator=(const GlpkVlpSolver&) = delete;
  // Each solve restarts from GLPK's standard basis (the straightforward path). Reusing GLPK's previous
  // basis after glp_set_mat_col was tried and returned a wrong optimum on rare LPs, so it is not offered.
  GlpkLpResult solve(const Vector6d& v);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// L_fc with every VLP solved by GLPK (n_f n_s K LPs) and the force-closure pre-check by GLPK's l*
// (plus a rank test). Validates the inputs like pong_bound.
PongResult pong_bound_glpk(const ContactSet& contacts, const Eigen::Matrix2Xd& sigmas,
                           const PyramidOptions& pyramid = {}, const PongOptions& options = {},
                           bool gradient = false, VlpBatch* batch_out = nullptr);

// 0 in conv(W)? (feasibility of W alpha = 0, 1^T alpha = 1, alpha >= 0), by GLPK.
bool glpk_contains_origin(const Matrix6Xd& W);

}  // namespace pong::grasp
