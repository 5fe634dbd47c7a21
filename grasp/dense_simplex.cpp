#include "grasp/dense_simplex.h"

#include <algorithm>
#include <cmath>

#include "datasets/core/error.h"

namespace pong::grasp {

const char* to_string(LpStatus s) {
  switch (s) {
    case LpStatus::Optimal: return "optimal";
    case LpStatus::Infeasible: return "infeasible";
    case LpStatus::Unbounded: return "unbounded";
    case LpStatus::IterationLimit: return "iteration limit";
  }
  return "?";
}

// Tableau layout: rows 0..m-1 are the constraints, row m the reduced costs (minimisation); columns
// 0..n-1 structural, n..n+m-1 artificial, n+m the right-hand side (the cost row holds -objective).
void DenseSimplex::pivot(int r, int c) {
  const int cols = n_ + m_ + 1;
  const double p = T_(r, c);
  T_.row(r) /= p;
  T_(r, c) = 1.0;
  for (int i = 0; i <= m_; ++i) {
    if (i == r) continue;
    const double f = T_(i, c);
    if (f == 0.0) continue;
    T_.row(i).head(cols) -= f * T_.row(r).head(cols);
    T_(i, c) = 0.0;
  }
  basis_[r] = c;
}

LpStatus DenseSimplex::iterate(int allowed_cols, const LpOptions& o, int& iterations, int bland_after) {
  const int rhs = n_ + m_;
  for (;;) {
    if (iterations >= o.max_iterations) return LpStatus::IterationLimit;
    const bool bland = iterations >= bland_after;
    // Entering column: most negative reduced cost (Dantzig) or the first negative one (Bland).
    int enter = -1;
    double best = -o.optimality_tol;
    for (int j = 0; j < allowed_cols; ++j) {
      const double r = T_(m_, j);
      if (r < best) {
        enter = j;
        if (bland) break;
        best = r;
      }
    }
    if (enter < 0) return LpStatus::Optimal;
    // Ratio test; ties go to the larger pivot (Dantzig) or the smallest basic index (Bland).
    int leave = -1;
    double best_ratio = 0.0, best_piv = 0.0;
    for (int i = 0; i < m_; ++i) {
      const double a = T_(i, enter);
      if (a <= o.pivot_tol) continue;
      const double ratio = std::max(T_(i, rhs), 0.0) / a;
      if (leave < 0 || ratio < best_ratio - 1e-14 ||
          (ratio <= best_ratio + 1e-14 && (bland ? basis_[i] < basis_[leave] : a > best_piv))) {
        leave = i;
        best_ratio = ratio;
        best_piv = a;
      }
    }
    if (leave < 0) return LpStatus::Unbounded;
    pivot(leave, enter);
    ++iterations;
  }
}

const LpSolution& DenseSimplex::solve(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                      const Eigen::Ref<const Eigen::VectorXd>& b,
                                      const Eigen::Ref<const Eigen::VectorXd>& c, const LpOptions& o) {
  m_ = static_cast<int>(A.rows());
  n_ = static_cast<int>(A.cols());
  const int rhs = n_ + m_;
  T_.setZero(m_ + 1, n_ + m_ + 1);
  sign_.resize(m_);
  basis_.assign(m_, 0);
  double bmax = 0.0;
  for (int i = 0; i < m_; ++i) {
    sign_[i] = b[i] < 0 ? -1.0 : 1.0;
    T_.row(i).head(n_) = sign_[i] * A.row(i);
    T_(i, n_ + i) = 1.0;
    T_(i, rhs) = sign_[i] * b[i];
    basis_[i] = n_ + i;
    bmax = std::max(bmax, std::abs(b[i]));
  }
  // Phase I: minimise the sum of the artificial variables.
  for (int i = 0; i < m_; ++i) {
    T_.row(m_).head(n_) -= T_.row(i).head(n_);
    T_(m_, rhs) -= T_(i, rhs);
  }
  const int bland_after = o.bland_after >= 0 ? o.bland_after : 3 * (m_ + n_);
  int iterations = 0;
  sol_.redundant_rows = 0;
  sol_.primal_degenerate = sol_.dual_degenerate = false;
  LpStatus st = iterate(n_, o, iterations, bland_after);
  sol_.x.setZero(n_);
  sol_.y.setZero(m_);
  sol_.reduced_costs.setZero(n_);
  sol_.objective = 0.0;
  if (st == LpStatus::IterationLimit) {
    sol_.status = st;
    sol_.iterations = iterations;
    return sol_;
  }
  if (-T_(m_, rhs) > o.feasibility_tol * (1.0 + bmax)) {
    sol_.status = LpStatus::Infeasible;
    sol_.iterations = iterations;
    sol_.basis = basis_;
    return sol_;
  }
  // Drive the remaining (zero-valued) artificials out of the basis; a row without a usable structural
  // entry is linearly dependent on the others.
  for (int i = 0; i < m_; ++i) {
    if (basis_[i] < n_) continue;
    int best = -1;
    double bestv = 1e-9;
    for (int j = 0; j < n_; ++j)
      if (std::abs(T_(i, j)) > bestv) {
        bestv = std::abs(T_(i, j));
        best = j;
      }
    if (best >= 0) {
      pivot(i, best);
    } else {
      ++sol_.redundant_rows;
      T_.row(i).head(n_).setZero();
    }
  }
  // Phase II: the real costs (artificials cost 0 and never re-enter).
  T_.row(m_).setZero();
  T_.row(m_).head(n_) = c.transpose();
  for (int i = 0; i < m_; ++i) {
    const int bj = basis_[i];
    const double cb = bj < n_ ? c[bj] : 0.0;
    if (cb != 0.0) T_.row(m_) -= cb * T_.row(i);
  }
  st = iterate(n_, o, iterations, iterations + bland_after);
  sol_.status = st;
  sol_.iterations = iterations;
  sol_.basis = basis_;
  for (int i = 0; i < m_; ++i) {
    const int bj = basis_[i];
    if (bj < n_) {
      sol_.x[bj] = std::max(T_(i, rhs), 0.0);
      if (T_(i, rhs) <= o.degeneracy_tol) sol_.primal_degenerate = true;
    } else {
      sol_.basis[i] = -1;
    }
    sol_.y[i] = -T_(m_, n_ + i) * sign_[i];
  }
  if (st != LpStatus::Optimal) return sol_;
  sol_.objective = c.dot(sol_.x);
  sol_.reduced_costs = T_.row(m_).head(n_).transpose();
  std::vector<char> is_basic(n_, 0);
  for (int i = 0; i < m_; ++i)
    if (basis_[i] < n_) is_basic[basis_[i]] = 1;
  for (int j = 0; j < n_; ++j)
    if (!is_basic[j] && T_(m_, j) <= o.degeneracy_tol) sol_.dual_degenerate = true;
  return sol_;
}

LpResult solve_lp(const LpProblem& p, const LpOptions& o) {
  const int n = static_cast<int>(p.c.size());
  const int mu = static_cast<int>(p.A_ub.rows()), me = static_cast<int>(p.A_eq.rows());
  if (n == 0) throw InputError("c: empty objective");
  if (mu > 0 && p.A_ub.cols() != n) throw InputError("A_ub: expected " + std::to_string(n) + " columns");
  if (me > 0 && p.A_eq.cols() != n) throw InputError("A_eq: expected " + std::to_string(n) + " columns");
  if (p.b_ub.size() != mu) throw InputError("b_ub: expected " + std::to_string(mu) + " entries");
  if (p.b_eq.size() != me) throw InputError("b_eq: expected " + std::to_string(me) + " entries");
  if (!p.c.allFinite() || !p.A_ub.allFinite() || !p.b_ub.allFinite() || !p.A_eq.allFinite() || !p.b_eq.allFinite())
    throw InputError("LP data: not finite");
  // Standard form with slacks s >= 0: [A_ub I; A_eq 0] [x; s] = [b_ub; b_eq], minimise -c.x.
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(mu + me, n + mu);
  Eigen::VectorXd b(mu + me), c = Eigen::VectorXd::Zero(n + mu);
  if (mu > 0) {
    A.topLeftCorner(mu, n) = p.A_ub;
    A.block(0, n, mu, mu).setIdentity();
    b.head(mu) = p.b_ub;
  }
  if (me > 0) {
    A.bottomLeftCorner(me, n) = p.A_eq;
    b.tail(me) = p.b_eq;
  }
  c.head(n) = -p.c;
  DenseSimplex s;
  const LpSolution& r = s.solve(A, b, c, o);
  LpResult out;
  out.status = r.status;
  out.x = r.x.head(n);
  out.objective = p.c.dot(out.x);
  out.dual_ub = -r.y.head(mu);
  out.dual_eq = -r.y.tail(me);
  return out;
}

}  // namespace pong::grasp
