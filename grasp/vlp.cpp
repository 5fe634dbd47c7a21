#include "grasp/vlp.h"

#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <memory>

#include "datasets/core/error.h"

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
  face_.reserve(n_);
  deg_tol_ = degeneracy_tol;
  have_basis_ = false;
  in_basis_.assign(n_, 0);
  d_.resize(n_);
  row_.resize(n_);
  total_pivots_ = cold_starts_ = 0;
  since_refactor_ = 0;
}

void RayShooter::refactor() {
  Eigen::Matrix<double, 6, 6> B;
  for (int r = 0; r < 6; ++r) B.col(r) = W_.col(basis_[r]);
  Binv_ = B.partialPivLu().inverse();
  y_ = Binv_.transpose() * Vector6d::Ones();
  d_.noalias() = -(W_.transpose() * y_);
  d_.array() += 1.0;
  for (int r = 0; r < 6; ++r) d_[basis_[r]] = 0.0;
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
  std::fill(in_basis_.begin(), in_basis_.end(), 0);
  for (int r = 0; r < 6; ++r) {
    basis_[r] = s.basis[r];
    in_basis_[basis_[r]] = 1;
  }
  refactor();
  have_basis_ = true;
  return true;
}

void RayShooter::pivot(int r, int q, const Vector6d& u) {
  // Dual simplex step: column q enters in row r (u = B^-1 W_q, u[r] = row r . W_q < 0).
  const double td = d_[q] / u[r];  // row_ holds row r of B^-1 W (set by shoot)
  d_ -= td * row_;
  y_ += td * Binv_.row(r).transpose();
  Binv_.row(r) /= u[r];
  xB_[r] /= u[r];
  for (int i = 0; i < 6; ++i) {
    if (i == r) continue;
    Binv_.row(i) -= u[i] * Binv_.row(r);
    xB_[i] -= u[i] * xB_[r];
  }
  in_basis_[basis_[r]] = 0;
  d_[basis_[r]] = -td;
  basis_[r] = q;
  in_basis_[q] = 1;
  d_[q] = 0.0;
  ++total_pivots_;
  ++since_refactor_;
}

RayStatus RayShooter::shoot(const Vector6d& v) {
  const Vector6d z = -v;
  degenerate_ = false;
  dual_nonunique_ = false;
  degeneracy_ = "";
  if (!have_basis_ && !cold_start(z)) return RayStatus::Infeasible;
  xB_.noalias() = Binv_ * z;
  int iter = 0;
  for (;;) {
    int r;
    const double xmin = xB_.minCoeff(&r);
    const double scale = 1.0 + xB_.cwiseAbs().maxCoeff();
    if (xmin >= -1e-13 * scale) break;
    // Entering column: ratio test on the reduced costs over the negative entries of row r.
    int q = -1;
    double best = std::numeric_limits<double>::infinity(), best_a = 0.0;
    row_.noalias() = (Binv_.row(r) * W_).transpose();
    for (int j = 0; j < n_; ++j) {
      if (in_basis_[j]) continue;
      const double a = row_[j];
      if (a >= -1e-12) continue;
      const double ratio = std::max(d_[j], 0.0) / -a;
      if (ratio < best - 1e-15 || (ratio <= best + 1e-15 && -a > best_a)) {
        best = ratio;
        best_a = -a;
        q = j;
      }
    }
    if (q < 0) {
      // Either z is not in cone(W) (impossible when 0 is interior) or rounding: retry from scratch once.
      if (!cold_start(z)) return RayStatus::Infeasible;
      xB_.noalias() = Binv_ * z;
      if (xB_.minCoeff() < -1e-9 * (1.0 + xB_.cwiseAbs().maxCoeff())) return RayStatus::Failed;
      break;
    }
    const Vector6d u = Binv_ * W_.col(q);
    pivot(r, q, u);
    if (since_refactor_ >= 24) {
      refactor();
      xB_.noalias() = Binv_ * z;
    }
    if (++iter > 100) {  // cycling guard: solve from scratch (Bland's rule inside)
      if (!cold_start(z)) return RayStatus::Failed;
      xB_.noalias() = Binv_ * z;
      break;
    }
  }
  const double gauge = xB_.sum();
  if (!(gauge > 0.0) || !std::isfinite(gauge)) return RayStatus::Failed;
  theta_ = 1.0 / gauge;
  return RayStatus::Ok;
}

void RayShooter::classify(const std::array<int, 6>& basis, const Vector6d& xB, const Eigen::VectorXd& d,
                          const Vector6d& z) {
  degenerate_ = dual_nonunique_ = false;
  degeneracy_ = "";
  const double gauge = xB.sum();
  // The wrenches on the facet hyperplane y.w = 1: the basis and the non-basic ones with ~0 reduced cost.
  face_.clear();
  on_face_.assign(n_, 0);
  for (int r = 0; r < 6; ++r) {
    face_.push_back(basis[r]);
    on_face_[basis[r]] = 1;
  }
  for (int j = 0; j < n_; ++j)
    if (!on_face_[j] && d[j] <= deg_tol_) face_.push_back(j);
  const int nf = static_cast<int>(face_.size());
  if (nf > 6 && nf - 6 > structural_dependencies(face_.data(), nf, n_s_)) {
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
  pivots = cold_starts = 0;
}

void solve_vlps(const ContactSet& c, const PyramidOptions& o, const Matrix6Xd& W, int K, double deg_tol,
                double tie_tol, RayShooter& shooter, VlpBatch& out, bool classify) {
  const int nf = c.size(), ns = o.n_s;
  out.resize(nf, ns, K);
  shooter.reset(W, ns, deg_tol);
  const DirectionTrig& dir = direction_trig(K);
  const GeneratorTrig gen(o);
  const double *ck = dir.c.data(), *sk = dir.s.data(), *cj = gen.c.data(), *sj = gen.s.data();
  thread_local Eigen::VectorXd best_d;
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
      for (int j = 0; j < ns; ++j) {
        // Rays of edges with the same sin(phi_k - phi_j) are identical: reuse the first one's theta.
        const double key = sk[k] * cj[j] - ck[k] * sj[j];
        int dup = -1;
        for (int jj = 0; jj < j && dup < 0; ++jj)
          if (std::abs(sk[k] * cj[jj] - ck[k] * sj[jj] - key) <= 1e-12) dup = jj;
        if (dup >= 0) {
          out.theta_all(k * ns + j, i) = out.theta_all(k * ns + dup, i);
          continue;
        }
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
          return;
        }
        const double th = shooter.theta();
        out.theta_all(k * ns + j, i) = th;
        if (th < e.theta) {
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
}

}  // namespace pong::grasp
