#include "grasp/pong_bound.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "datasets/core/error.h"
#include "grasp/gaussian_polygon.h"

namespace pong::grasp {
namespace {

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}
}  // namespace

const char* to_string(PongStatus s) {
  switch (s) {
    case PongStatus::Ok: return "ok";
    case PongStatus::NotForceClosure: return "not force closure";
    case PongStatus::VlpFailure: return "vlp failure";
  }
  return "?";
}

void PongOptions::check() const {
  if (K < 3 || K > kMaxDirections)
    throw InputError("K: search directions must be in [3, " + std::to_string(kMaxDirections) + "], got " +
                     std::to_string(K));
  if (nodes < kMinQuadratureNodes || nodes > kMaxQuadratureNodes)
    throw InputError("nodes: Gauss-Legendre nodes per edge must be in [" + std::to_string(kMinQuadratureNodes) +
                     ", " + std::to_string(kMaxQuadratureNodes) + "], got " + std::to_string(nodes));
  if (!(force_closure_tol >= 0.0 && force_closure_tol < 1.0))
    throw InputError("force_closure_tol: must be in [0, 1), got " + fmt(force_closure_tol));
  if (!(degeneracy_tol > 0.0 && degeneracy_tol < 1e-2))
    throw InputError("degeneracy_tol: must be in (0, 0.01), got " + fmt(degeneracy_tol));
  if (!(tie_tol >= 0.0 && tie_tol < 1e-2)) throw InputError("tie_tol: must be in [0, 0.01), got " + fmt(tie_tol));
}

void check_sigmas(const Eigen::Matrix2Xd& sigmas, int n_f) {
  if (sigmas.cols() != n_f)
    throw InputError("sigmas: expected " + std::to_string(n_f) + " (one pair per contact), got " +
                     std::to_string(sigmas.cols()));
  for (int i = 0; i < n_f; ++i)
    for (int r = 0; r < 2; ++r) {
      const double s = sigmas(r, i);
      const std::string name = "sigmas[" + std::to_string(i) + "][" + std::to_string(r) + "]";
      if (!std::isfinite(s)) throw InputError(name + ": not a finite number");
      if (s <= 0.0) throw InputError(name + ": must be > 0, got " + fmt(s));
    }
}

namespace {

struct Trig {
  const double *ck, *sk, *cj, *sj;
};

double max_abs(const ContactGradient& g) {
  return std::max({g.x.cwiseAbs().maxCoeff(), g.n.cwiseAbs().maxCoeff(), g.t1.cwiseAbs().maxCoeff(),
                   g.t2.cwiseAbs().maxCoeff()});
}

// Adds the ray terms of scale * (d theta_ik / d parameters) for one VLP entry with sensitivity vector
// nu to g (x_i, t1_i, t2_i); the wrench-matrix terms are scale alpha_s nu on the support columns of W
// (added by the callers). d theta = nu . (theta dv + dW alpha)   (envelope theorem on eq. 27)
void accumulate_entry_ray(const ContactSet& c, const PyramidOptions& po, const Trig& t, int i, int k,
                          const VlpEntry& e, const Vector6d& nu, double scale, ContactGradient& g) {
  const Vector6d gv = (scale * e.theta) * nu;  // d/dv
  const int j = e.edge;
  const double mu = po.mu;
  const Eigen::Vector3d r = torque_arm(c.points.col(i), po);
  const Eigen::Vector3d t1 = c.t1.col(i), t2 = c.t2.col(i);
  const Eigen::Vector3d gen = t.cj[j] * t1 + t.sj[j] * t2;
  const Eigen::Vector3d d = t.ck[k] * t1 + t.sk[k] * t2;
  const Eigen::Vector3d u = d + mu * gen.cross(d);
  const Eigen::Vector3d lf = gv.head<3>(), lt = gv.tail<3>();
  // v = [u; r x u]: lt.(r x u) = r.(u x lt) = u.(lt x r).
  g.x.col(i) += u.cross(lt) / po.torque_scale;
  const Eigen::Vector3d h = lf + lt.cross(r);  // d/du
  // u = d + mu g x d: h.(g x d) = d.(h x g) = g.(d x h).
  const Eigen::Vector3d dd = h + mu * h.cross(gen);
  const Eigen::Vector3d dg = mu * d.cross(h);
  g.t1.col(i) += t.ck[k] * dd + t.cj[j] * dg;
  g.t2.col(i) += t.sk[k] * dd + t.sj[j] * dg;
}

}  // namespace

void pong_from_vlps(const ContactSet& c, const Eigen::Matrix2Xd& sigmas, const PyramidOptions& po,
                    const PongOptions& opt, const VlpBatch& batch, bool gradient, PongResult& out,
                    const Matrix6Xd* W) {
  const int nf = c.size(), K = opt.K, ns = po.n_s;
  thread_local Eigen::Matrix2Xd Y;
  thread_local PolygonGradient pg;
  thread_local Eigen::MatrixXd dP_dtheta;
  thread_local Eigen::Matrix2Xd dP_dsigma;
  thread_local Eigen::VectorXd others;
  thread_local Matrix6Xd GW;
  const DirectionTrig& dir = direction_trig(K);
  const GeneratorTrig gen(po);
  const double *ck = dir.c.data(), *sk = dir.s.data(), *cj = gen.c.data(), *sj = gen.s.data();
  Y.resize(2, K);
  dP_dtheta.resize(K, nf);
  dP_dsigma.resize(2, nf);
  out.per_finger.resize(nf);
  out.theta.resize(K, nf);
  out.active_edge.resize(K, nf);
  double L = 1.0;
  for (int i = 0; i < nf; ++i) {
    for (int k = 0; k < K; ++k) {
      const VlpEntry& e = batch.at(i, k);
      out.theta(k, i) = e.theta;
      out.active_edge(k, i) = e.edge;
      Y(0, k) = e.theta * ck[k];
      Y(1, k) = e.theta * sk[k];
    }
    const double P = gaussian_polygon_probability(Y, sigmas(0, i), sigmas(1, i), opt.nodes, gradient ? &pg : nullptr);
    out.per_finger[i] = P;
    L *= P;
    if (gradient) {
      for (int k = 0; k < K; ++k) dP_dtheta(k, i) = pg.vertices(0, k) * ck[k] + pg.vertices(1, k) * sk[k];
      dP_dsigma(0, i) = pg.sigma1;
      dP_dsigma(1, i) = pg.sigma2;
    }
  }
  out.L = L;
  out.degenerate_vlps = batch.degenerate_count + batch.dual_nonunique_count;  // refined below with a gradient
  if (!gradient) return;
  out.has_gradient = true;
  out.gradient.resize_zero(nf);
  // prod_{i' != i} P_i' without dividing (P_i may be 0).
  others.setOnes(nf);
  double pre = 1.0;
  for (int i = 0; i < nf; ++i) {
    others[i] = pre;
    pre *= out.per_finger[i];
  }
  double suf = 1.0;
  for (int i = nf - 1; i >= 0; --i) {
    others[i] *= suf;
    suf *= out.per_finger[i];
  }
  GW.setZero(6, static_cast<Eigen::Index>(nf) * ns);
  const Trig trig{ck, sk, cj, sj};
  for (int i = 0; i < nf; ++i) {
    for (int k = 0; k < K; ++k) {
      const double gth = others[i] * dP_dtheta(k, i);
      if (gth == 0.0) continue;
      const VlpEntry& e = batch.at(i, k);
      for (int s = 0; s < e.support; ++s) GW.col(e.idx[s]) += (gth * e.alpha[s]) * e.nu;
      accumulate_entry_ray(c, po, trig, i, k, e, e.nu, gth, out.gradient);
    }
    out.gradient.sigma.col(i) = others[i] * dP_dsigma.col(i);
  }
  accumulate_wrench_gradient(c, po, GW, out.gradient);
  // Entries whose dual is not unique: degenerate only if the derivative along the dual's free
  // directions does not vanish.
  int bad = batch.degenerate_count;
  std::string note = batch.reason;
  if (batch.dual_nonunique_count > 0) {
    thread_local Matrix6Xd W_local;
    thread_local ContactGradient g_real, g_free;
    if (W == nullptr) {
      wrench_matrix(c, po, W_local);
      W = &W_local;
    }
    for (int i = 0; i < nf; ++i)
      for (int k = 0; k < K; ++k) {
        const VlpEntry& e = batch.at(i, k);
        if (!e.dual_nonunique || e.degenerate) continue;
        Eigen::Matrix<double, Eigen::Dynamic, 6, 0, 7, 6> P(e.positive_count, 6);
        for (int a = 0; a < e.positive_count; ++a) P.row(a) = W->col(e.positive[a]).transpose();
        Eigen::FullPivLU<Eigen::Matrix<double, Eigen::Dynamic, 6, 0, 7, 6>> lu(P);
        lu.setThreshold(1e-10);
        const Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, 6> ker = lu.kernel();
        // The entry's derivative touches finger i (the ray) and its support columns (through W): chain
        // only those columns; the other partials are exactly zero.
        auto derivative = [&](const Vector6d& nu, ContactGradient& g) {
          g.resize_zero(nf);
          accumulate_entry_ray(c, po, trig, i, k, e, nu, 1.0, g);
          for (int s = 0; s < e.support; ++s)
            accumulate_column_wrench_gradient(c, po, gen, e.idx[s], e.alpha[s] * nu, g);
        };
        derivative(e.nu, g_real);
        const double ref = max_abs(g_real);
        bool ok = true;
        for (int q = 0; q < ker.cols() && ok; ++q) {
          const Vector6d delta = ker.col(q).normalized() * e.nu.norm();
          derivative(delta, g_free);
          ok = max_abs(g_free) <= 1e-7 * ref + 1e-14;
        }
        if (!ok) {
          if (bad == 0)
            note = "degenerate VLP at finger " + std::to_string(i) + ", direction " + std::to_string(k) +
                   ": the ray meets the wrench hull on a ridge and the derivative depends on the facet";
          ++bad;
        }
      }
  }
  out.degenerate_vlps = bad;
  out.gradient_valid = bad == 0;
  if (!out.gradient_valid) out.gradient_note = note;
}

PongEvaluator::PongEvaluator(const PongOptions& options, const PyramidOptions& pyramid)
    : options_(options), pyramid_(pyramid) {
  options_.check();
  pyramid_.check();
}

const PongResult& PongEvaluator::evaluate(const ContactSet& contacts, const Eigen::Matrix2Xd& sigmas, bool gradient) {
  contacts.check(pyramid_.unit_tolerance);
  check_sigmas(sigmas, contacts.size());
  const int nf = contacts.size();
  PongResult& out = result_;
  out.L = 0.0;
  out.status = PongStatus::Ok;
  out.reason.clear();
  out.gradient_note.clear();
  out.has_gradient = false;
  out.gradient_valid = false;
  out.degenerate_vlps = 0;
  out.lp_pivots = out.lp_cold_starts = 0;
  PyramidOptions po = pyramid_;
  if (options_.normalize_torques) po.torque_scale *= torque_normalization(contacts, pyramid_);
  wrench_matrix(contacts, po, W_);
  MinWeightOptions mo;
  mo.force_closure_tol = options_.force_closure_tol;
  mo.degeneracy_tol = options_.degeneracy_tol;
  mw_.solve(W_, mo, mw_result_);
  out.lbar_star = mw_result_.lbar_star;
  auto zero_result = [&](PongStatus st, const std::string& why) -> const PongResult& {
    out.status = st;
    out.reason = why;
    out.L = 0.0;
    out.per_finger.setZero(nf);
    out.theta.setZero(options_.K, nf);
    out.active_edge.setConstant(options_.K, nf, -1);
    out.gradient.resize_zero(nf);
    if (gradient) {
      out.has_gradient = true;
      out.gradient_valid = st == PongStatus::NotForceClosure && mw_result_.lbar_star < -options_.force_closure_tol;
      out.gradient_note = "L_fc = 0 here (" + why + "): zero gradient";
    }
    return out;
  };
  if (!mw_result_.force_closure)
    return zero_result(PongStatus::NotForceClosure, "mean grasp is not force closure: " + mw_result_.reason);
  // The min-weight LP's optimal basis is a facet of conv(W): the shooter starts there instead of solving
  // its first query from scratch.
  std::array<int, 6> facet;
  const bool have_facet = mw_.wrench_basis(facet);
  solve_vlps(contacts, po, W_, options_.K, options_.degeneracy_tol, options_.tie_tol, shooter_, batch_, gradient,
             have_facet ? &facet : nullptr);
  out.lp_pivots = batch_.pivots;
  out.lp_cold_starts = batch_.cold_starts;
  if (batch_.status != RayStatus::Ok) return zero_result(PongStatus::VlpFailure, batch_.reason);
  pong_from_vlps(contacts, sigmas, po, options_, batch_, gradient, out, &W_);
  return out;
}

PongResult pong_bound(const ContactSet& contacts, const Eigen::Matrix2Xd& sigmas, const PyramidOptions& pyramid,
                      const PongOptions& options, bool gradient) {
  PongEvaluator ev(options, pyramid);
  return ev.evaluate(contacts, sigmas, gradient);
}

}  // namespace pong::grasp
