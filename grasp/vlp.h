// The batch of vertex LPs of PONG (eqs. 11, 26-27): for finger i and search direction d_ik, the
// longest step theta_ik >= 0 such that every random basis wrench stays admissible (eq. 9):
//
//   theta_ik = min_j theta_ijk                                                          (eq. 26)
//   theta_ijk = max theta  s.t.  theta T_ij d_ik = -W alpha, 1^T alpha = 1, alpha >= 0, theta >= 0  (eq. 27)
//
// With v = T_ij d_ik this is a ray-shooting query: theta_ijk = max{t : -t v in conv(W)}. When 0 is in
// the interior of conv(W) (the mean grasp is force closure), theta_ijk = 1 / gauge(-v) where
//   gauge(z) = min 1^T a  s.t.  W a = z, a >= 0      (dual: max z.y s.t. W^T y <= 1).
// The dual feasible set {y : W^T y <= 1} (the polar of conv(W); its vertices are the facets of conv(W))
// is the same for all n_f n_s K queries; only the objective changes. RayShooter keeps the optimal basis
// (a facet) of the previous query and restarts the dual simplex from it, so most queries cost one 6x6
// matrix-vector product and a sign check, and the others one or two pivots.
//
// Every answer carries a checked optimality certificate that does not trust the maintained B^-1: the
// weights satisfy W_B a_B = z and a_B >= 0 (residual against the basis columns themselves), y is dual
// feasible (W^T y <= 1, recomputed from W whenever y changed) and the duality gap z.y - 1^T a_B is ~0.
// Then 1^T a_B = gauge(z) to the tolerance. A query that fails the check is retried from a fresh
// factorisation of its basis and, if that basis is not dual feasible, solved from scratch (cold start).
// The ratio test only accepts pivot elements that are large against the rounding error of row r of
// B^-1 W: entries that are zero in exact arithmetic (columns in the span of the other basic columns,
// often with ~0 reduced cost because of the structural dependencies) otherwise come out as +-1e-12 once
// B^-1 has grown, win the ratio test with ratio 0, and make the basis singular.
//
// Sensitivities (envelope theorem), written in the variables of (27): with nu the duals of the six
// rows theta v + W alpha = 0 and alpha27 the optimal weights,
//   d theta = nu . (theta dv + dW alpha27);   here nu = theta y, alpha27 = theta a.
// Since g_j x d_k = sin(phi_k - phi_j) (t1 x t2) exactly, v_ijk = [u; r x u] with
// u = d_k + mu sin(phi_k - phi_j) (t1 x t2): edges with equal sin(phi_k - phi_j) give identical rays (as
// functions of every parameter), so each distinct ray is solved once and such duplicates are not ties.
//
// A query is degenerate (theta not differentiable, or its derivative not unique) when
//  - the ray meets the hull on a lower-dimensional face (y not unique): a basic weight is ~0. This is
//    often structural and harmless (see VlpEntry::dual_nonunique); pong_from_vlps then checks whether
//    the derivative along the dual's free directions vanishes;
//  - the optimal weights are not unique beyond the structural dependencies of each finger's wrenches
//    (contact_model.h: structural_dependencies): more than 6 + structural wrenches on the facet;
//  - two edges with different rays tie in eq. 26 (within tie_tol).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "grasp/contact_model.h"
#include "grasp/dense_simplex.h"

namespace pong::grasp {

enum class RayStatus { Ok, Infeasible, Failed };

constexpr int kMaxDirections = 256;  // upper bound on K and n_s

// cos and sin of the search-direction angles 2 pi k / K (contact_model.h), k < K.
struct DirectionTrig {
  std::array<double, kMaxDirections> c{}, s{};
};
// Computed once per K and thread; the reference stays valid for the thread's lifetime.
// Throws InputError unless 1 <= K <= kMaxDirections.
const DirectionTrig& direction_trig(int K);

// Warm-started dual simplex for theta = max{t >= 0 : -t v in conv(W)}, 6-row wrench space.
class RayShooter {
 public:
  // Sets the wrench matrix (0 must be in the interior of conv(W)); forgets the previous basis.
  // n_s: pyramid sides (columns finger-major), used to discount structural non-uniqueness of weights.
  void reset(const Matrix6Xd& W, int n_s, double degeneracy_tol = 1e-9);
  // Offers a starting basis (six columns of W, e.g. a facet from the min-weight LP): adopted if it is
  // non-singular and dual feasible (W^T y <= 1 to the certificate's tolerance), otherwise the first query
  // is solved from scratch as after reset. Returns whether it was adopted.
  bool start_from(const std::array<int, 6>& basis);
  // Solves one query. On Ok: theta(), y() (facet normal: W_B^T y = 1), weights a on basis().
  RayStatus shoot(const Vector6d& v);

  double theta() const { return theta_; }
  const Vector6d& y() const { return y_; }
  const std::array<int, 6>& basis() const { return basis_; }
  const Vector6d& weights() const { return xB_; }  // gauge weights a_B (sum 1/theta)
  const Eigen::VectorXd& reduced_costs() const { return d_; }  // 1 - W_j . y
  // Degeneracy of the optimum described by (basis, weights, reduced costs) for the query z = -v, e.g. a
  // state saved after shoot(): sets degenerate() (weights not unique beyond structure), dual_nonunique()
  // (hit point on a lower-dimensional face: y not unique) and positive_support().
  void classify(const std::array<int, 6>& basis, const Vector6d& weights, const Eigen::VectorXd& reduced_costs,
                const Vector6d& z);
  bool degenerate() const { return degenerate_; }
  bool dual_nonunique() const { return dual_nonunique_; }
  const std::vector<int>& positive_support() const { return positive_; }
  const char* degeneracy() const { return degeneracy_; }
  long pivots() const { return total_pivots_; }     // dual simplex pivots since reset
  long cold_starts() const { return cold_starts_; } // queries solved from scratch since reset (incl. fallbacks)
  long repairs() const { return repairs_; }  // warm-started solves without a certified optimum since reset

  // Tolerances of the certificate (relative; see the header comment) and of the ratio test's pivot
  // element (relative to |row r of B^-1|_1 max|W|, the scale of its rounding error).
  static constexpr double kCertificateTol = 1e-10;
  static constexpr double kRounding = 1e-14;  // rounding allowance per unit of sum |terms| of a 6-term dot product (~15 u 6)
  static constexpr double kPivotTol = 1e-9;
  // Overrides kPivotTol until the next call (kept across reset). Tests set 0 (any negative entry may
  // pivot, the unsafe rule) to exercise the certificate and its fallbacks.
  void set_pivot_tolerance(double relative) { pivot_tol_ = relative; }

 private:
  enum class Phase { Feasible, NoEnteringColumn, IterationLimit };
  bool cold_start(const Vector6d& z);
  void refactor();
  void pivot(int r, int q, const Vector6d& u);
  Phase dual_simplex(const Vector6d& z);
  int ratio_test(double piv_tol);
  int face_dependencies();
  bool certified(const Vector6d& z);
  double dual_tolerance(double ynorm) const;

  Matrix6Xd W_;
  int n_ = 0, n_s_ = 1;
  double deg_tol_ = 1e-9;
  double wmax_ = 1.0;      // max |W_ij| (scale of the rounding errors)
  double pivot_tol_ = kPivotTol;
  std::vector<int> face_;  // columns on the facet hit by the ray
  std::vector<unsigned char> basic_;  // 1 on the columns of the basis being classified (all 0 between calls)
  std::vector<int> finger_;        // finger of each column (column / n_s)
  std::vector<int> finger_count_;  // per-finger counts of face_dependencies (all 0 between calls)
  bool have_basis_ = false;
  bool y_checked_ = false;  // y_ was checked dual feasible (and d_ recomputed from W) since it last changed
  std::array<int, 6> basis_{};
  Eigen::Matrix<double, 6, 6> B_;     // basis columns W_B (the certificate's residual does not use Binv_)
  Eigen::Matrix<double, 6, 6> Binv_;  // maintained by rank-one (product-form) updates, refactored every 24
  Vector6d y_, xB_;
  Vector6d dB_ = Vector6d::Zero();  // 1 - W_B^T y from the last check of y (~0; rounding and drift)
  Eigen::VectorXd d_;  // reduced costs 1 - W_j . y
  Eigen::VectorXd row_;
  Eigen::ArrayXd ratio_;  // the ratio test's ratios (+inf: the column may not enter)
  double theta_ = 0.0;
  bool degenerate_ = false, dual_nonunique_ = false;
  const char* degeneracy_ = "";
  std::vector<int> positive_;
  int since_refactor_ = 0;
  long total_pivots_ = 0, cold_starts_ = 0, repairs_ = 0;
  DenseSimplex lp_;
  Eigen::MatrixXd A_;
  Eigen::VectorXd c_;
};

// The VLP data PONG needs for finger i, direction k (the active edge j of eq. 26).
struct VlpEntry {
  double theta = 0.0;          // theta_ik
  int edge = -1;               // the minimising j
  double key = 0.0;            // sin(phi_k - phi_j): v_ijk depends on j only through it (exact duplicates)
  double runner_up = 0.0;      // second smallest theta_ijk (tie detection)
  Vector6d nu = Vector6d::Zero();  // duals of (27) for the active j
  int support = 0;             // number of weights in alpha27
  std::array<int, 7> idx{};    // columns of W with non-zero weight
  std::array<double, 7> alpha{};
  bool degenerate = false;     // non-unique weights (beyond structure) or a tie in eq. 26
  // The hit point lies on a ridge of conv(W), so the dual y is not unique. This happens structurally
  // (the ray v_ijk lies in the 3-D subspace of wrenches at contact i; with two of finger i's wrenches and
  // a whole pyramid of another finger on the facet, that subspace lies in the ridge's span) and then does
  // not change the derivative with respect to the contact parameters. pong_from_vlps decides: it
  // evaluates the derivative along the dual's free directions (the null space of the positive-weight
  // wrenches) and reports a degenerate VLP only if that is not ~0.
  bool dual_nonunique = false;
  int positive_count = 0;
  std::array<int, 7> positive{};  // columns with positive weight (their null space gives the free directions)
};

struct VlpBatch {
  int n_f = 0, n_s = 0, K = 0;
  std::vector<VlpEntry> entries;   // index i*K + k
  Eigen::MatrixXd theta_all;       // (n_s K) x n_f: theta_ijk at row k*n_s + j (for tests/diagnostics)
  RayStatus status = RayStatus::Ok;
  std::string reason;              // why not Ok, or the first degenerate query
  int degenerate_count = 0;        // entries with degenerate = true (ties, non-unique weights)
  int dual_nonunique_count = 0;    // entries with dual_nonunique = true (resolved by pong_from_vlps)
  long pivots = 0, cold_starts = 0;
  long repairs = 0;                // warm-started answers that failed the optimality certificate (then
                                   // refactored or solved cold; cold starts are in cold_starts)

  VlpEntry& at(int i, int k) { return entries[static_cast<size_t>(i) * K + k]; }
  const VlpEntry& at(int i, int k) const { return entries[static_cast<size_t>(i) * K + k]; }
  void resize(int nf, int ns, int k);
};

// The ray v_ijk = T_ij d_ik = [u; r x u], u = d + mu g_j x d (eq. 27's left-hand side direction).
inline Vector6d vlp_ray(const Eigen::Vector3d& r, const Eigen::Vector3d& g, const Eigen::Vector3d& d, double mu) {
  const Eigen::Vector3d u = d + mu * g.cross(d);
  Vector6d v;
  v << u, r.cross(u);
  return v;
}

// Solves all n_f n_s K VLPs with the warm-started RayShooter (for each finger, direction by direction,
// the distinct rays of the edges sorted by sin(phi_k - phi_j), odd directions backwards, so consecutive
// rays are close). With classify,
// the optimum of each active entry (the minimising edge of eq. 26) is classified for degeneracy (needed
// for a gradient); ties in eq. 26 are always detected. W is the mean wrench matrix built with
// `pyramid` (its torque scale must match). 0 must be in the interior of conv(W).
// Queries whose theta values for two edges differ by less than tie_tol * theta are flagged as ties.
// K <= kMaxDirections, pyramid.n_s <= kMaxDirections.
// start: optional starting basis for the shooter (RayShooter::start_from; if not adopted, the first query
// is a cold start).
void solve_vlps(const ContactSet& c, const PyramidOptions& pyramid, const Matrix6Xd& W, int K,
                double degeneracy_tol, double tie_tol, RayShooter& shooter, VlpBatch& out, bool classify = true,
                const std::array<int, 6>* start = nullptr);

}  // namespace pong::grasp
