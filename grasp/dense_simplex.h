// A small dense linear-programming solver for the grasp metrics: a two-phase tableau simplex
// (Phase I with artificial variables, Dantzig pricing with a switch to Bland's rule so that it cannot
// cycle). It is meant for LPs with a handful of rows (the min-weight LP has 7, the VLPs 7) where a
// general sparse solver spends more time in setup than in pivoting. GLPK remains the reference
// (grasp/glpk_reference.h, tests/grasp).
//
// The solver reports degeneracy at the optimum: a basic variable at (near) zero means the duals may be
// non-unique; a non-basic reduced cost at (near) zero means the primal solution may be non-unique.
// Gradients built from duals (envelope theorem) are only valid when neither holds.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace pong::grasp {

enum class LpStatus { Optimal, Infeasible, Unbounded, IterationLimit };
const char* to_string(LpStatus s);

struct LpOptions {
  double feasibility_tol = 1e-9;  // Phase I: infeasible if the artificial sum exceeds this (scaled by 1+|b|)
  double optimality_tol = 1e-11;  // a column may enter when its reduced cost is below -optimality_tol
  double pivot_tol = 1e-11;       // smallest pivot element accepted in the ratio test
  double degeneracy_tol = 1e-9;   // basic values / non-basic reduced costs below this flag degeneracy
  int max_iterations = 10000;     // total pivots (both phases)
  int bland_after = -1;           // switch to Bland's rule after this many pivots (-1: 3 (m + n))
};

// Result of minimise c.x s.t. A x = b, x >= 0.
struct LpSolution {
  LpStatus status = LpStatus::Infeasible;
  double objective = 0.0;       // c.x
  Eigen::VectorXd x;            // primal solution (n)
  Eigen::VectorXd y;            // equality duals (m): c - A^T y >= 0 at the optimum, d objective / d b = y
  Eigen::VectorXd reduced_costs;  // c - A^T y (n); 0 on basic columns
  std::vector<int> basis;       // basic column of each row; -1 for a redundant (linearly dependent) row
  int redundant_rows = 0;
  bool primal_degenerate = false;  // some basic variable <= degeneracy_tol
  bool dual_degenerate = false;    // some non-basic reduced cost <= degeneracy_tol
  int iterations = 0;
};

// Reusable solver: buffers are kept between calls, so repeated solves of the same size do not allocate
// (the solution vectors are resized only when the size changes).
class DenseSimplex {
 public:
  // minimise c.x s.t. A x = b, x >= 0 (A is m x n, any m, n >= 1).
  const LpSolution& solve(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::VectorXd>& b,
                          const Eigen::Ref<const Eigen::VectorXd>& c, const LpOptions& options = {});
  const LpSolution& solution() const { return sol_; }

 private:
  void pivot(int row, int col);
  // Runs simplex iterations on the current cost row; columns >= allowed_cols never enter.
  LpStatus iterate(int allowed_cols, const LpOptions& o, int& iterations, int bland_after);

  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> T_;  // (m+1) x (n+m+1)
  Eigen::VectorXd sign_;
  std::vector<int> basis_;
  int m_ = 0, n_ = 0;
  LpSolution sol_;
};

// The textbook form used by the LP regression cases (QuantEcon's tests):
// maximise c.x s.t. A_ub x <= b_ub, A_eq x = b_eq, x >= 0. Either block may be empty (0 rows).
struct LpProblem {
  Eigen::VectorXd c;
  Eigen::MatrixXd A_ub;
  Eigen::VectorXd b_ub;
  Eigen::MatrixXd A_eq;
  Eigen::VectorXd b_eq;
};

struct LpResult {
  LpStatus status = LpStatus::Infeasible;
  double objective = 0.0;  // c.x (maximised)
  Eigen::VectorXd x;
  Eigen::VectorXd dual_ub;  // d objective / d b_ub (>= 0)
  Eigen::VectorXd dual_eq;  // d objective / d b_eq
};

// Throws pong::InputError on mismatched sizes or non-finite data.
LpResult solve_lp(const LpProblem& p, const LpOptions& options = {});

}  // namespace pong::grasp
