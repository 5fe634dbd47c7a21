#include "grasp/glpk_reference.h"

#include <glpk.h>

#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <vector>

namespace pong::grasp {
namespace {

struct TermOff {
  TermOff() { glp_term_out(GLP_OFF); }
};
void quiet() { static TermOff once; }

glp_smcp simplex_params() {
  glp_smcp p;
  glp_init_smcp(&p);
  p.msg_lev = GLP_MSG_OFF;
  p.presolve = GLP_OFF;
  p.it_lim = 5000;  // GLPK can cycle on these degenerate LPs when warm-started; then we retry
  p.tm_lim = 2000;
  return p;
}

// Loads W (6 x n) into rows 1..6, columns first_col..first_col+n-1, plus a row of ones (row 7).
void load_w(glp_prob* lp, const Matrix6Xd& W, int first_col, std::vector<int>& ia, std::vector<int>& ja,
            std::vector<double>& ar) {
  for (int c = 0; c < W.cols(); ++c) {
    for (int r = 0; r < 6; ++r) {
      ia.push_back(r + 1);
      ja.push_back(first_col + c);
      ar.push_back(W(r, c));
    }
    ia.push_back(7);
    ja.push_back(first_col + c);
    ar.push_back(1.0);
  }
}

}  // namespace

GlpkLpResult glpk_min_weight(const Matrix6Xd& W) {
  quiet();
  const int nw = static_cast<int>(W.cols());
  glp_prob* lp = glp_create_prob();
  glp_set_obj_dir(lp, GLP_MAX);
  glp_add_rows(lp, 7 + nw);
  glp_add_cols(lp, 1 + nw);
  for (int r = 1; r <= 6; ++r) glp_set_row_bnds(lp, r, GLP_FX, 0.0, 0.0);
  glp_set_row_bnds(lp, 7, GLP_FX, 1.0, 1.0);
  for (int c = 0; c < nw; ++c) glp_set_row_bnds(lp, 8 + c, GLP_LO, 0.0, 0.0);  // alpha_c - l >= 0
  glp_set_col_bnds(lp, 1, GLP_FR, 0.0, 0.0);                                     // l
  glp_set_obj_coef(lp, 1, 1.0);
  for (int c = 0; c < nw; ++c) glp_set_col_bnds(lp, 2 + c, GLP_FR, 0.0, 0.0);  // alpha >= l only
  std::vector<int> ia{0}, ja{0};
  std::vector<double> ar{0.0};
  load_w(lp, W, 2, ia, ja, ar);
  for (int c = 0; c < nw; ++c) {
    ia.push_back(8 + c);
    ja.push_back(2 + c);
    ar.push_back(1.0);
    ia.push_back(8 + c);
    ja.push_back(1);
    ar.push_back(-1.0);
  }
  glp_load_matrix(lp, static_cast<int>(ia.size()) - 1, ia.data(), ja.data(), ar.data());
  glp_smcp p = simplex_params();
  GlpkLpResult out;
  out.alpha.setZero(nw);
  if (glp_simplex(lp, &p) == 0 && glp_get_status(lp) == GLP_OPT) {
    out.optimal = true;
    out.value = glp_get_obj_val(lp);
    for (int c = 0; c < nw; ++c) out.alpha[c] = glp_get_col_prim(lp, 2 + c);
    // GLPK's row dual is d objective / d rhs; perturbing W by dW moves the row activity by dW alpha,
    // i.e. the rhs by -dW alpha, so dl* = -pi . dW alpha.
    for (int r = 0; r < 6; ++r) out.nu[r] = -glp_get_row_dual(lp, r + 1);
  }
  glp_delete_prob(lp);
  return out;
}

bool glpk_contains_origin(const Matrix6Xd& W) {
  quiet();
  const int nw = static_cast<int>(W.cols());
  glp_prob* lp = glp_create_prob();
  glp_add_rows(lp, 7);
  glp_add_cols(lp, nw);
  for (int r = 1; r <= 6; ++r) glp_set_row_bnds(lp, r, GLP_FX, 0.0, 0.0);
  glp_set_row_bnds(lp, 7, GLP_FX, 1.0, 1.0);
  for (int c = 0; c < nw; ++c) glp_set_col_bnds(lp, 1 + c, GLP_LO, 0.0, 0.0);
  std::vector<int> ia{0}, ja{0};
  std::vector<double> ar{0.0};
  load_w(lp, W, 1, ia, ja, ar);
  glp_load_matrix(lp, static_cast<int>(ia.size()) - 1, ia.data(), ja.data(), ar.data());
  glp_smcp p = simplex_params();
  const bool ok = glp_simplex(lp, &p) == 0 && glp_get_status(lp) == GLP_OPT;
  glp_delete_prob(lp);
  return ok;
}

struct GlpkVlpSolver::Impl {
  glp_prob* lp = nullptr;
  int nw = 0;
};

GlpkVlpSolver::GlpkVlpSolver(const Matrix6Xd& W) : impl_(std::make_unique<Impl>()) {
  quiet();
  const int nw = static_cast<int>(W.cols());
  impl_->nw = nw;
  glp_prob* lp = glp_create_prob();
  impl_->lp = lp;
  glp_set_obj_dir(lp, GLP_MAX);
  glp_add_rows(lp, 7);
  glp_add_cols(lp, 1 + nw);
  for (int r = 1; r <= 6; ++r) glp_set_row_bnds(lp, r, GLP_FX, 0.0, 0.0);
  glp_set_row_bnds(lp, 7, GLP_FX, 1.0, 1.0);
  glp_set_col_bnds(lp, 1, GLP_LO, 0.0, 0.0);  // theta >= 0
  glp_set_obj_coef(lp, 1, 1.0);
  for (int c = 0; c < nw; ++c) glp_set_col_bnds(lp, 2 + c, GLP_LO, 0.0, 0.0);
  std::vector<int> ia{0}, ja{0};
  std::vector<double> ar{0.0};
  load_w(lp, W, 2, ia, ja, ar);
  glp_load_matrix(lp, static_cast<int>(ia.size()) - 1, ia.data(), ja.data(), ar.data());
}

GlpkVlpSolver::~GlpkVlpSolver() {
  if (impl_ && impl_->lp) glp_delete_prob(impl_->lp);
}

GlpkLpResult GlpkVlpSolver::solve(const Vector6d& v) {
  glp_prob* lp = impl_->lp;
  const int nw = impl_->nw;
  int ind[7];
  double val[7];
  for (int r = 0; r < 6; ++r) {
    ind[r + 1] = r + 1;
    val[r + 1] = v[r];
  }
  glp_set_mat_col(lp, 1, 6, ind, val);
  glp_std_basis(lp);
  glp_smcp p = simplex_params();
  GlpkLpResult out;
  out.alpha.setZero(nw);
  out.glpk_return = glp_simplex(lp, &p);
  out.glpk_status = glp_get_status(lp);
  if (out.glpk_return != 0 || out.glpk_status != GLP_OPT) {
    // GLPK occasionally reports a singular basis on these tiny LPs: retry scaled from the standard
    // basis, then in exact arithmetic.
    glp_scale_prob(lp, GLP_SF_AUTO);
    glp_std_basis(lp);
    out.glpk_return = glp_simplex(lp, &p);
    out.glpk_status = glp_get_status(lp);
    if (out.glpk_return != 0 || out.glpk_status != GLP_OPT) {
      glp_std_basis(lp);
      out.glpk_return = glp_exact(lp, &p);
      out.glpk_status = glp_get_status(lp);
    }
    glp_unscale_prob(lp);
    if (out.glpk_return != 0 || out.glpk_status != GLP_OPT) return out;
  }
  out.optimal = true;
  out.value = glp_get_obj_val(lp);
  for (int c = 0; c < nw; ++c) out.alpha[c] = glp_get_col_prim(lp, 2 + c);
  for (int r = 0; r < 6; ++r) out.nu[r] = -glp_get_row_dual(lp, r + 1);
  // Degeneracy: a basic structural at ~0 or a non-basic structural with ~0 reduced cost.
  const double tol = 1e-9;
  for (int c = 1; c <= nw + 1; ++c) {
    const int st = glp_get_col_stat(lp, c);
    if (st == GLP_BS && std::abs(glp_get_col_prim(lp, c)) <= tol * std::max(1.0, out.value)) out.degenerate = true;
    if (st != GLP_BS && std::abs(glp_get_col_dual(lp, c)) <= tol) out.degenerate = true;
  }
  return out;
}

PongResult pong_bound_glpk(const ContactSet& contacts, const Eigen::Matrix2Xd& sigmas, const PyramidOptions& pyramid,
                           const PongOptions& options, bool gradient, VlpBatch* batch_out) {
  options.check();
  pyramid.check();
  contacts.check(pyramid.unit_tolerance);
  check_sigmas(sigmas, contacts.size());
  const int nf = contacts.size(), ns = pyramid.n_s, K = options.K;
  PyramidOptions po = pyramid;
  if (options.normalize_torques) po.torque_scale *= torque_normalization(contacts, pyramid);
  const Matrix6Xd W = wrench_matrix(contacts, po);
  PongResult out;
  const GlpkLpResult mw = glpk_min_weight(W);
  Eigen::FullPivLU<Eigen::MatrixXd> lu(W);
  lu.setThreshold(1e-10);
  out.lbar_star = mw.optimal ? mw.value * W.cols() : 0.0;
  auto zero = [&](PongStatus st, const std::string& why) {
    out.status = st;
    out.reason = why;
    out.per_finger.setZero(nf);
    out.theta.setZero(K, nf);
    out.active_edge.setConstant(K, nf, -1);
    out.gradient.resize_zero(nf);
    out.has_gradient = gradient;
    return out;
  };
  if (!mw.optimal || lu.rank() < 6 || out.lbar_star <= options.force_closure_tol)
    return zero(PongStatus::NotForceClosure, "mean grasp is not force closure (GLPK)");
  VlpBatch batch;
  batch.resize(nf, ns, K);
  GlpkVlpSolver solver(W);
  constexpr double kTwoPi = 2.0 * 3.14159265358979323846;
  for (int i = 0; i < nf; ++i) {
    const Eigen::Vector3d r = torque_arm(contacts.points.col(i), po);
    const Eigen::Vector3d t1 = contacts.t1.col(i), t2 = contacts.t2.col(i);
    for (int k = 0; k < K; ++k) {
      batch.at(i, k).theta = batch.at(i, k).runner_up = std::numeric_limits<double>::infinity();
    }
    for (int j = 0; j < ns; ++j) {
      const Eigen::Vector3d g = generator(t1, t2, j, po);
      for (int k = 0; k < K; ++k) {
        const Eigen::Vector3d d = std::cos(kTwoPi * k / K) * t1 + std::sin(kTwoPi * k / K) * t2;
        const GlpkLpResult s = solver.solve(vlp_ray(r, g, d, po.mu));
        const double ak = kTwoPi * k / K, aj = generator_angle(j, po);
        const double key = std::sin(ak) * std::cos(aj) - std::cos(ak) * std::sin(aj);
        if (!s.optimal)
          return zero(PongStatus::VlpFailure, "GLPK VLP not optimal (finger " + std::to_string(i) + ", edge " +
                                                  std::to_string(j) + ", direction " + std::to_string(k) +
                                                  "; glp_simplex " + std::to_string(s.glpk_return) + ", status " +
                                                  std::to_string(s.glpk_status) + ")");
        batch.theta_all(k * ns + j, i) = s.value;
        VlpEntry& e = batch.at(i, k);
        const bool same_ray = e.edge >= 0 && std::abs(key - e.key) <= 1e-12;  // identical ray: not a tie
        if (same_ray) continue;
        // The dense path's degeneracy classification is not repeated here: GLPK's basis flags only.
        if (s.value < e.theta) {
          e.runner_up = e.theta;
          e.theta = s.value;
          e.edge = j;
          e.key = key;
          e.nu = s.nu;
          e.support = 0;
          for (int c = 0; c < W.cols() && e.support < 7; ++c)
            if (s.alpha[c] != 0.0) {
              e.idx[e.support] = c;
              e.alpha[e.support] = s.alpha[c];
              ++e.support;
            }
          e.degenerate = s.degenerate;
        } else if (s.value < e.runner_up) {
          e.runner_up = s.value;
        }
      }
    }
  }
  for (int i = 0; i < nf; ++i)
    for (int k = 0; k < K; ++k) {
      VlpEntry& e = batch.at(i, k);
      if (e.degenerate || e.runner_up - e.theta <= options.tie_tol * e.theta) {
        e.degenerate = true;
        if (batch.degenerate_count++ == 0)
          batch.reason = "degenerate VLP at finger " + std::to_string(i) + ", direction " + std::to_string(k);
      }
    }
  pong_from_vlps(contacts, sigmas, po, options, batch, gradient, out);
  if (batch_out) *batch_out = batch;
  return out;
}

}  // namespace pong::grasp
