#include "grasp/vlp.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "datasets/core/error.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace pong::grasp {

const DirectionTrig& direction_trig(int K) {
  if (K < 1 || K > kMaxDirections)
    throw InputError("K: search directions must be in [1, " + std::to_string(kMaxDirections) + "], got " +
                     std::to_string(K));
  thread_local std::array<std::unique_ptr<DirectionTrig>, kMaxDirections + 1> cache;
  std::unique_ptr<DirectionTrig>& t = cache[K];
  if (!t) {
    constexpr double kTwoPi = 2.0 * 3.14159265358979323846;
    t = std::make_unique<DirectionTrig>();
    for (int k = 0; k < K; ++k) {
      t->c[k] = std::cos(kTwoPi * k / K);
      t->s[k] = std::sin(kTwoPi * k / K);
    }
  }
  return *t;
}

void RayShooter::reset(const Matrix6Xd& W, int n_s, double degeneracy_tol) {
  W_ = W;
  n_ = static_cast<int>(W.cols());
  n_s_ = std::max(1, n_s);
  wmax_ = std::max(W.cwiseAbs().maxCoeff(), std::numeric_limits<double>::min());
  face_.reserve(static_cast<size_t>(n_) + 6);
  basic_.assign(n_, 0);
  finger_.resize(n_);
  for (int j = 0; j < n_; ++j) finger_[j] = j / n_s_;
  finger_count_.assign(static_cast<size_t>(n_ / n_s_) + 1, 0);
  deg_tol_ = degeneracy_tol;
  have_basis_ = false;
  y_checked_ = false;
  d_.resize(n_);
  row_.resize(n_);
  ratio_.resize(n_);
  total_pivots_ = cold_starts_ = repairs_ = 0;
  since_refactor_ = 0;
}

// A fresh factorisation of the current basis: B^-1, y = B^-T 1 and the reduced costs from W.
void RayShooter::refactor() {
  for (int r = 0; r < 6; ++r) B_.col(r) = W_.col(basis_[r]);
  Binv_ = B_.partialPivLu().inverse();
  y_ = Binv_.transpose() * Vector6d::Ones();
  d_.noalias() = -(W_.transpose() * y_);
  d_.array() += 1.0;
  for (int r = 0; r < 6; ++r) d_[basis_[r]] = 0.0;
  y_checked_ = false;
  since_refactor_ = 0;
}

// Solves the gauge LP for z from scratch (two-phase simplex) and adopts its optimal basis.
bool RayShooter::cold_start(const Vector6d& z) {
  ++cold_starts_;
  c_.setOnes(n_);
  A_ = W_;
  LpOptions o;
  o.degeneracy_tol = deg_tol_;
  const LpSolution& s = lp_.solve(A_, z, c_, o);
  if (s.status != LpStatus::Optimal || s.redundant_rows > 0) return false;
  for (int r = 0; r < 6; ++r) basis_[r] = s.basis[r];
  refactor();
  have_basis_ = true;
  return true;
}

void RayShooter::pivot(int r, int q, const Vector6d& u) {
  // Dual simplex step: column q enters in row r (u = B^-1 W_q, u[r] = row r . W_q < 0).
  const double td = d_[q] / u[r];  // row_ holds row r of B^-1 W (set by dual_simplex)
  d_ -= td * row_;
  y_ += td * Binv_.row(r).transpose();
  // B^-1 <- E B^-1 (row r divided by u_r, u_i times it subtracted from the others) as one rank-one
  // update on a copy of the new row r (no aliasing), then row r itself.
  const Eigen::Matrix<double, 1, 6> nr = Binv_.row(r) / u[r];
  const double xr = xB_[r] / u[r];
  Binv_.noalias() -= u * nr;
  Binv_.row(r) = nr;
  xB_ -= xr * u;
  xB_[r] = xr;
  d_[basis_[r]] = -td;
  basis_[r] = q;
  B_.col(r) = W_.col(q);
  d_[q] = 0.0;
  y_checked_ = false;
  ++total_pivots_;
  ++since_refactor_;
}

// The entering column for row_ (row r of B^-1 W): the smallest ratio max(d_j, 0) / -row_j over the entries
// -row_j > piv_tol, ties (within 1e-15) to the larger |entry|, scanning columns in order; -1 if none.
// Which entries qualify and win is unpredictable, so the scan in order (a branch per column) is replaced by
// branch-free passes: all ratios (packed divisions; +inf where the entry may not pivot or the ratio is
// NaN), their minimum, and the cluster of ratios chained to the minimum by gaps <= 1e-15. The in-order
// rule is then run on the cluster only (usually one column). It selects the same column as on all
// columns: a column outside the cluster exceeds every cluster ratio by more than 1e-15, so it can win only
// before the first cluster column is scanned, and that column then replaces it as it would replace +inf.
int RayShooter::ratio_test(double piv_tol) {
  const double inf = std::numeric_limits<double>::infinity();
  const double* row = row_.data();
  const double* dj = d_.data();
  double* ratio = ratio_.data();
  const int n = n_;
  double rmin = inf;
  int j = 0;
#if defined(__SSE2__)
  // Two columns at a time. max(0, d) with the zero first is std::max(d, 0.0) (maxpd returns its second
  // operand when one is NaN, and d for d = -0.0).
  const __m128d vzero = _mm_setzero_pd(), vtol = _mm_set1_pd(piv_tol), vinf = _mm_set1_pd(inf);
  __m128d vmin = vinf;
  for (; j + 2 <= n; j += 2) {
    const __m128d a = _mm_sub_pd(vzero, _mm_loadu_pd(row + j));
    const __m128d t = _mm_div_pd(_mm_max_pd(vzero, _mm_loadu_pd(dj + j)), a);
    const __m128d ok = _mm_and_pd(_mm_cmpgt_pd(a, vtol), _mm_cmpord_pd(t, t));
    const __m128d r = _mm_or_pd(_mm_and_pd(ok, t), _mm_andnot_pd(ok, vinf));
    _mm_storeu_pd(ratio + j, r);
    vmin = _mm_min_pd(vmin, r);
  }
  rmin = std::min(_mm_cvtsd_f64(vmin), _mm_cvtsd_f64(_mm_unpackhi_pd(vmin, vmin)));
#endif
  for (; j < n; ++j) {
    const double a = -row[j], t = std::max(dj[j], 0.0) / a;
    ratio[j] = (a > piv_tol && t == t) ? t : inf;
    rmin = std::min(rmin, ratio[j]);
  }
  if (rmin == inf) {
    // No finite ratio: the in-order rule on every column (it may select an entry whose ratio overflowed).
    int q = -1;
    double best_a = 0.0;
    for (int c = 0; c < n; ++c)
      if (-row[c] > piv_tol && std::max(dj[c], 0.0) / -row[c] == inf && -row[c] > best_a) {
        best_a = -row[c];
        q = c;
      }
    return q;
  }
  // The top of the cluster (ties are rare: usually one pass).
  double top = rmin;
  for (;;) {
    const double reach = top + 1e-15;
    double t = top;
    for (int c = 0; c < n; ++c)
      if (ratio[c] <= reach) t = std::max(t, ratio[c]);
    if (t == top) break;
    top = t;
  }
  int q = -1;
  double best = inf, best_a = 0.0;
  for (int c = 0; c < n; ++c) {
    if (!(ratio[c] <= top)) continue;
    const double a = -row[c];
    if (ratio[c] < best - 1e-15 || (ratio[c] <= best + 1e-15 && a > best_a)) {
      best = ratio[c];
      best_a = a;
      q = c;
    }
  }
  return q;
}

// Dual simplex iterations from the current (dual feasible) basis until x_B = B^-1 z >= 0.
RayShooter::Phase RayShooter::dual_simplex(const Vector6d& z) {
  for (int iter = 0;; ++iter) {
    int r = 0;
    double xmin = xB_[0], xabs = std::abs(xB_[0]);
    for (int i = 1; i < 6; ++i) {
      if (xB_[i] < xmin) {
        xmin = xB_[i];
        r = i;
      }
      xabs = std::max(xabs, std::abs(xB_[i]));
    }
    if (xmin >= -1e-13 * (1.0 + xabs)) return Phase::Feasible;
    if (iter >= 100) return Phase::IterationLimit;  // cycling guard
    // Entering column: ratio test on the reduced costs over the negative entries of row r. An entry
    // below the rounding error of the row (|B^-1_r|_1 max|W| eps) may be an exact zero: never a pivot.
    // The basic columns' entries are 1 (column r) or such rounding errors, so they never qualify.
    const Eigen::Matrix<double, 1, 6> br = Binv_.row(r);  // fixed-size dots: faster than a gemv at n ~ 16
    for (int j = 0; j < n_; ++j) row_[j] = br.dot(W_.col(j).transpose());
    const double piv_tol = pivot_tol_ * br.cwiseAbs().sum() * wmax_;
    const int q = ratio_test(piv_tol);
    // No column: z is not in cone(W) (impossible when 0 is interior) or rounding.
    if (q < 0) return Phase::NoEnteringColumn;
    const Vector6d u = Binv_ * W_.col(q);
    pivot(r, q, u);
    if (since_refactor_ >= 24) {
      refactor();
      xB_.noalias() = Binv_ * z;
    }
  }
}

// W^T y <= 1 + this certifies gauge >= z.y / (1 + this): kCertificateTol plus ~15 times the worst
// rounding error of computing W_j . y.
double RayShooter::dual_tolerance(double ynorm) const { return kCertificateTol + kRounding * wmax_ * ynorm; }

// The optimality certificate of the current basis for z (see the header), NaN-safe (any non-finite
// value fails). With d = 1 - W^T y and the residual e = W_B x_B - z:
//  - dual feasibility: d_j >= -delta for every column, basic ones included (checked whenever y changed;
//    the reduced costs are then recomputed from W, which also clears the drift of the rank-one updates),
//    so gauge(z) >= z.y / (1 + delta) (weak duality);
//  - primal: x_B >= 0 (the exit test of dual_simplex), so gauge(z + e) <= 1^T x_B, and to first order
//    gauge(z) <= 1^T x_B - y.e (y is the gradient of the gauge in z); e itself must be tiny;
//  - complementary slackness: 1^T x_B - y.e - z.y = d_B . x_B ~ 0.
// So 1^T x_B = gauge(z) to a relative kCertificateTol + O(kRounding max|W| |y|_1), the accuracy that
// rounding allows on the facet (|y| is large when the facet passes close to the origin).
bool RayShooter::certified(const Vector6d& z) {
  const double gauge = xB_.sum();
  if (!(gauge > 0.0)) return false;
  const double ynorm = y_.cwiseAbs().sum(), zmax = z.cwiseAbs().maxCoeff();
  const double delta = dual_tolerance(ynorm);
  if (!y_checked_) {
    double dmin = std::numeric_limits<double>::infinity();
    for (int j = 0; j < n_; ++j) {
      d_[j] = 1.0 - W_.col(j).dot(y_);
      dmin = std::min(dmin, d_[j]);
    }
    if (!(dmin >= -delta)) return false;
    for (int r = 0; r < 6; ++r) {
      dB_[r] = d_[basis_[r]];
      d_[basis_[r]] = 0.0;
    }
    y_checked_ = true;
  }
  if (!(dB_.cwiseAbs().dot(xB_) <= delta * gauge)) return false;
  const Vector6d e = B_ * xB_ - z;
  const double scale = zmax + wmax_ * gauge;  // of the rounding in e
  if (!(e.cwiseAbs().maxCoeff() <= 1e-8 * scale)) return false;
  return std::abs(y_.dot(e)) <= kCertificateTol * gauge + kRounding * ynorm * scale;
}

bool RayShooter::start_from(const std::array<int, 6>& basis) {
  have_basis_ = false;
  for (int r = 0; r < 6; ++r)
    if (basis[r] < 0 || basis[r] >= n_) return false;
  basis_ = basis;
  refactor();
  if (!Binv_.allFinite() || !d_.allFinite() || !(d_.minCoeff() >= -dual_tolerance(y_.cwiseAbs().sum())))
    return false;
  have_basis_ = true;
  return true;
}

RayStatus RayShooter::shoot(const Vector6d& v) {
  const Vector6d z = -v;
  degenerate_ = false;
  dual_nonunique_ = false;
  degeneracy_ = "";
  if (!have_basis_ && !cold_start(z)) return RayStatus::Infeasible;
  xB_.noalias() = Binv_ * z;
  // Warm start; if its answer is not certified: the same basis freshly factorised, when that is dual
  // feasible (the maintained B^-1 had drifted), else (the basis itself is wrong) from scratch.
  bool cold = false;
  for (int attempt = 0;; ++attempt) {
    const Phase ph = dual_simplex(z);
    if (ph == Phase::Feasible && certified(z)) break;
    if (cold) return RayStatus::Failed;  // the cold answer failed its certificate too
    if (attempt == 0) ++repairs_;
    if (attempt == 0 && ph == Phase::Feasible) {
      refactor();
      if (d_.allFinite() && d_.minCoeff() >= -dual_tolerance(y_.cwiseAbs().sum())) {
        xB_.noalias() = Binv_ * z;
        continue;
      }
    }
    if (!cold_start(z)) return RayStatus::Infeasible;
    cold = true;
    xB_.noalias() = Binv_ * z;
  }
  theta_ = 1.0 / xB_.sum();
  if (!std::isfinite(theta_)) return RayStatus::Failed;
  return RayStatus::Ok;
}

// structural_dependencies(face_) (contact_model.h: sum over fingers of max(0, s_i - 3), s_i = the face's
// columns of finger i), counted with the column -> finger table instead of divisions and pair scans.
int RayShooter::face_dependencies() {
  for (int col : face_) ++finger_count_[finger_[col]];
  int total = 0;
  for (int col : face_) {
    int& c = finger_count_[finger_[col]];
    total += std::max(0, c - 3);
    c = 0;  // counted once; also leaves the table zeroed
  }
  return total;
}

void RayShooter::classify(const std::array<int, 6>& basis, const Vector6d& xB, const Eigen::VectorXd& d,
                          const Vector6d& z) {
  degenerate_ = dual_nonunique_ = false;
  degeneracy_ = "";
  const double gauge = xB.sum();
  // The wrenches on the facet hyperplane y.w = 1: the basis and the non-basic ones with ~0 reduced cost.
  // Branch-free scan (which columns have ~0 reduced cost is unpredictable): every column is written and
  // the count advances only for face columns; basic_ marks the basis columns during the scan.
  face_.resize(static_cast<size_t>(n_) + 6);
  int* face = face_.data();
  for (int r = 0; r < 6; ++r) {
    face[r] = basis[r];
    basic_[basis[r]] = 1;
  }
  const double* dj = d.data();
  const unsigned char* basic = basic_.data();
  const double tol = deg_tol_;
  int nf = 6;
  for (int j = 0; j < n_; ++j) {
    face[nf] = j;
    nf += static_cast<int>(dj[j] <= tol) & static_cast<int>(basic[j] == 0);
  }
  for (int r = 0; r < 6; ++r) basic_[basis[r]] = 0;
  face_.resize(nf);
  if (nf > 6 && nf - 6 > face_dependencies()) {
    degenerate_ = true;
    degeneracy_ = "more than 6 independent wrenches on the facet hit by the ray (non-unique weights)";
    return;
  }
  positive_.clear();
  for (int r = 0; r < 6; ++r)
    if (xB[r] > deg_tol_ * gauge) positive_.push_back(basis[r]);
  if (xB.minCoeff() > deg_tol_ * gauge) return;
  // A basic weight is ~0: the hit point may lie on a lower-dimensional face, where y is not unique
  // (or, on a non-simplicial facet, only this basis is degenerate). pong_from_vlps decides whether the
  // derivative depends on the choice of y (it evaluates it along the null space of the positive columns),
  // which is cheaper than an LP here and conservative.
  dual_nonunique_ = true;
  degeneracy_ = "ray meets the wrench hull on a lower-dimensional face (non-unique duals)";
}

void VlpBatch::resize(int nf, int ns, int k) {
  n_f = nf;
  n_s = ns;
  K = k;
  entries.assign(static_cast<size_t>(nf) * k, VlpEntry{});
  theta_all.resize(static_cast<Eigen::Index>(ns) * k, nf);
  status = RayStatus::Ok;
  reason.clear();
  degenerate_count = 0;
  dual_nonunique_count = 0;
  pivots = cold_starts = repairs = 0;
}

// The order in which solve_vlps shoots the edges of direction k: v_ijk = [u; r x u] with
// u = d_k + mu sin(phi_k - phi_j) n, so sorted by the key sin(phi_k - phi_j) the rays move along one
// segment and consecutive optima share most of their facet; odd directions run backwards, so that a
// direction starts next to where the previous one ended (15-25% fewer pivots at n_s >= 6 or K = 16,
// 3% at n_s = 4, K = 8). Edges whose keys agree to 1e-12 have identical rays (vlp.h): only the lowest
// such edge is shot, source[k n_s + j] names it (source = j for the shot ones). order[k n_s + t] is the
// t-th edge to shoot, -1 after the last.
static void edge_order(const DirectionTrig& dir, const GeneratorTrig& gen, int K, int ns, std::vector<int>& order,
                       std::vector<int>& source) {
  order.assign(static_cast<size_t>(K) * ns, -1);
  source.resize(static_cast<size_t>(K) * ns);
  std::array<int, kMaxDirections> idx;
  std::array<double, kMaxDirections> key;
  for (int k = 0; k < K; ++k) {
    for (int j = 0; j < ns; ++j) {
      key[j] = dir.s[k] * gen.c[j] - dir.c[k] * gen.s[j];
      idx[j] = j;
    }
    for (int a = 1; a < ns; ++a)  // insertion sort (stable, no allocation; n_s <= 64)
      for (int b = a; b > 0 && key[idx[b]] < key[idx[b - 1]]; --b) std::swap(idx[b], idx[b - 1]);
    int* ok = order.data() + static_cast<size_t>(k) * ns;
    int* sk = source.data() + static_cast<size_t>(k) * ns;
    int m = 0;
    for (int t = 0; t < ns;) {  // a group of equal keys: its lowest edge is shot
      int u = t + 1, lowest = idx[t];
      while (u < ns && std::abs(key[idx[u]] - key[idx[t]]) <= 1e-12) lowest = std::min(lowest, idx[u++]);
      for (int w = t; w < u; ++w) sk[idx[w]] = lowest;
      ok[m++] = lowest;
      t = u;
    }
    if (k % 2 == 1) std::reverse(ok, ok + m);
  }
}

void solve_vlps(const ContactSet& c, const PyramidOptions& o, const Matrix6Xd& W, int K, double deg_tol,
                double tie_tol, RayShooter& shooter, VlpBatch& out, bool classify, const std::array<int, 6>* start) {
  const int nf = c.size(), ns = o.n_s;
  out.resize(nf, ns, K);
  shooter.reset(W, ns, deg_tol);
  if (start != nullptr) shooter.start_from(*start);
  const DirectionTrig& dir = direction_trig(K);
  const GeneratorTrig gen(o);
  const double *ck = dir.c.data(), *sk = dir.s.data(), *cj = gen.c.data(), *sj = gen.s.data();
  thread_local Eigen::VectorXd best_d;
  // The order depends on K and the generator angles only: recomputed when they change.
  thread_local std::vector<int> order, source;
  thread_local int order_K = 0, order_ns = 0;
  thread_local GeneratorTrig order_gen(PyramidOptions{});
  if (order_K != K || order_ns != ns || order_gen.c != gen.c || order_gen.s != gen.s) {
    edge_order(dir, gen, K, ns, order, source);
    order_K = K;
    order_ns = ns;
    order_gen = gen;
  }
  for (int i = 0; i < nf; ++i) {
    const Eigen::Vector3d r = torque_arm(c.points.col(i), o);
    const Eigen::Vector3d t1 = c.t1.col(i), t2 = c.t2.col(i);
    for (int k = 0; k < K; ++k) {
      VlpEntry& e = out.at(i, k);
      e.theta = std::numeric_limits<double>::infinity();
      e.runner_up = std::numeric_limits<double>::infinity();
      const Eigen::Vector3d d = ck[k] * t1 + sk[k] * t2;
      std::array<int, 6> best_basis{};
      Vector6d best_xB = Vector6d::Zero(), best_z = Vector6d::Zero();
      for (int t = 0; t < ns; ++t) {
        const int j = order[k * ns + t];
        if (j < 0) break;  // the distinct rays are done
        const double key = sk[k] * cj[j] - ck[k] * sj[j];
        const Eigen::Vector3d g = cj[j] * t1 + sj[j] * t2;
        const Vector6d v = vlp_ray(r, g, d, o.mu);
        const RayStatus st = shooter.shoot(v);
        if (st != RayStatus::Ok) {
          out.status = st;
          out.reason = std::string(st == RayStatus::Infeasible ? "VLP infeasible" : "VLP solver failed") +
                       " (finger " + std::to_string(i) + ", edge " + std::to_string(j) + ", direction " +
                       std::to_string(k) + ")";
          out.pivots = shooter.pivots();
          out.cold_starts = shooter.cold_starts();
          out.repairs = shooter.repairs();
          return;
        }
        const double th = shooter.theta();
        out.theta_all(k * ns + j, i) = th;
        if (th < e.theta || (th == e.theta && j < e.edge)) {  // exact ties: the lowest edge, as in index order
          e.runner_up = e.theta;
          e.theta = th;
          e.edge = j;
          e.key = key;
          e.nu = th * shooter.y();
          e.support = 6;
          for (int b = 0; b < 6; ++b) {
            e.idx[b] = shooter.basis()[b];
            e.alpha[b] = th * shooter.weights()[b];
          }
          if (classify) {
            best_basis = shooter.basis();
            best_xB = shooter.weights();
            best_d = shooter.reduced_costs();
            best_z = -v;
          }
        } else if (th < e.runner_up) {
          e.runner_up = th;
        }
      }
      for (int j = 0; j < ns; ++j)  // rays identical to an earlier edge's
        if (source[k * ns + j] != j) out.theta_all(k * ns + j, i) = out.theta_all(k * ns + source[k * ns + j], i);
      e.degenerate = e.dual_nonunique = false;
      e.positive_count = 0;
      if (classify) {
        shooter.classify(best_basis, best_xB, best_d, best_z);
        e.degenerate = shooter.degenerate();
        e.dual_nonunique = shooter.dual_nonunique();
        for (int col : shooter.positive_support())
          if (e.positive_count < 7) e.positive[e.positive_count++] = col;
      }
    }
  }
  for (int i = 0; i < nf; ++i)
    for (int k = 0; k < K; ++k) {
      VlpEntry& e = out.at(i, k);
      const bool tie = e.runner_up - e.theta <= tie_tol * e.theta;
      if (e.dual_nonunique && !tie && !e.degenerate) ++out.dual_nonunique_count;
      if (tie || e.degenerate) {
        e.degenerate = true;
        if (out.degenerate_count == 0)
          out.reason = "degenerate VLP at finger " + std::to_string(i) + ", direction " + std::to_string(k) +
                       (tie ? ": two pyramid edges tie in eq. 26" : ": degenerate LP optimum");
        ++out.degenerate_count;
      }
    }
  out.pivots = shooter.pivots();
  out.cold_starts = shooter.cold_starts();
  out.repairs = shooter.repairs();
}

}  // namespace pong::grasp
