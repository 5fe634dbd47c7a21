// The PONG lower bound on the probability of force closure (eq. 4):
//
//   L_fc = prod_i P_i,   P_i = P[eps_i in A_i],   eps_i ~ N(0, diag(sigma1_i^2, sigma2_i^2))
//
// where the random normal is n_i = nbar_i + t1_i eps_i1 + t2_i eps_i2 (Sec. III-A), A_i is the polygon
// with vertices theta_ik (cos phi_k, sin phi_k), phi_k = 2 pi k / K, in the (t1, t2) coordinates of the
// tangent plane (Sec. III-C, App. D: the vertices are joined in angular order, which may be smaller
// than their convex hull), theta_ik from the VLP batch (eqs. 26-27, grasp/vlp.h) and P_i from Prop. 1
// (grasp/gaussian_polygon.h). L_fc <= P_fc for the random wrenches w_ij = T_ij n_i (Prop. 2).
//
// Cases without a bound return L_fc = 0 with a reason, never NaN: the mean grasp is not force closure
// (lbar* <= force_closure_tol or rank W < 6; then no VLP is solved, as in the paper) or a VLP fails.
//
// Gradient (analytic): dL/dtheta_ik from the quadrature's derivative, d theta_ik by the envelope
// theorem on (27) (d theta = nu . (theta dv + dW alpha)), then through v_ijk = T_ij d_ik and W to the
// contact points, normals and tangent frames, and dL/dsigma_i from the quadrature. Returned as partial
// derivatives with respect to the raw vectors (ContactGradient). When a VLP optimum is degenerate or
// two pyramid edges tie in eq. 26, L_fc is not differentiable there: gradient_valid is false and
// gradient_note says where (the gradient then holds the one-sided value from the basis found).
#pragma once

#include <string>

#include "grasp/contact_model.h"
#include "grasp/min_weight.h"
#include "grasp/vlp.h"

namespace pong::grasp {

struct PongOptions {
  int K = 8;                        // search directions per finger (OPEN; K = 16 tightens the bound a little)
  int nodes = 16;                   // Gauss-Legendre nodes per polygon edge (OPEN; 8 ~1e-8, 16 ~machine precision)
  bool normalize_torques = true;    // scale torques by max_i |x_i - p| internally (L_fc unchanged; conditioning)
  double force_closure_tol = 1e-9;  // the mean grasp must have lbar* > this (and rank 6)
  double degeneracy_tol = 1e-9;     // LP degeneracy threshold (basic weights, reduced costs)
  double tie_tol = 1e-7;            // relative gap below which two edges tie in eq. 26
  // Throws InputError naming the field: K < 3 or > 256, nodes outside [2, 64], tolerances out of range.
  void check() const;
};

// sigmas: 2 x n_f, row 0 sigma1 (along t1), row 1 sigma2 (along t2). Throws InputError naming the entry
// ("sigmas[1][0]: must be > 0, got -0.1") for non-finite or non-positive values or a size mismatch.
void check_sigmas(const Eigen::Matrix2Xd& sigmas, int n_f);

enum class PongStatus { Ok, NotForceClosure, VlpFailure };
const char* to_string(PongStatus s);

struct PongResult {
  double L = 0.0;                    // L_fc in [0, 1]
  PongStatus status = PongStatus::Ok;
  std::string reason;                // empty when Ok
  double lbar_star = 0.0;            // of the mean grasp (the force-closure pre-check)
  Eigen::VectorXd per_finger;        // P_i (n_f); zeros when not Ok
  Eigen::MatrixXd theta;             // K x n_f: theta_ik (eq. 26)
  Eigen::MatrixXi active_edge;       // K x n_f: the minimising edge j
  bool has_gradient = false;         // a gradient was requested and filled
  bool gradient_valid = false;       // the optimum is non-degenerate: the gradient is the unique derivative
  std::string gradient_note;         // why not valid (degenerate VLP, ...)
  int degenerate_vlps = 0;          // VLPs whose optimum is degenerate (classified only with a gradient)
  ContactGradient gradient;          // dL/dx_i, dL/dn_i, dL/dt1_i, dL/dt2_i, dL/dsigma_i
  long lp_pivots = 0;                // dual simplex pivots in the VLP batch (diagnostics)
  long lp_cold_starts = 0;           // VLPs solved from scratch
};

// Reusable evaluator: keeps its buffers between calls, so repeated evaluations (grasp synthesis) do
// not allocate once sizes are fixed. Not thread-safe; use one per thread.
class PongEvaluator {
 public:
  explicit PongEvaluator(const PongOptions& options = {}, const PyramidOptions& pyramid = {});
  // Validates the inputs (InputError naming the field) and evaluates L_fc (and its gradient).
  const PongResult& evaluate(const ContactSet& contacts, const Eigen::Matrix2Xd& sigmas, bool gradient);
  const PongOptions& options() const { return options_; }
  const PyramidOptions& pyramid() const { return pyramid_; }
  const VlpBatch& vlps() const { return batch_; }

 private:
  PongOptions options_;
  PyramidOptions pyramid_;
  PongResult result_;
  Matrix6Xd W_;
  MinWeightLp mw_;
  MinWeightResult mw_result_;
  RayShooter shooter_;
  VlpBatch batch_;
};

// One-shot convenience wrapper around PongEvaluator.
PongResult pong_bound(const ContactSet& contacts, const Eigen::Matrix2Xd& sigmas,
                      const PyramidOptions& pyramid = {}, const PongOptions& options = {}, bool gradient = false);

// The second stage shared by the fast path and the GLPK reference: polygons, Prop. 1, the product and
// the gradient from a solved VLP batch. `pyramid_used` is the pyramid (incl. torque scale) that built W;
// `W`, if given, is that wrench matrix (otherwise rebuilt when the ridge check needs it).
void pong_from_vlps(const ContactSet& contacts, const Eigen::Matrix2Xd& sigmas, const PyramidOptions& pyramid_used,
                    const PongOptions& options, const VlpBatch& batch, bool gradient, PongResult& out,
                    const Matrix6Xd* W = nullptr);

}  // namespace pong::grasp
