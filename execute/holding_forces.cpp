#include "execute/holding_forces.h"

#include <glpk.h>

#include <Eigen/QR>
#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <string>

#include "datasets/core/error.h"

namespace pong::execute {
namespace {

// A tangent basis of n (unit), chosen deterministically from the axis n is least aligned with.
void tangents(const Eigen::Vector3d& n, Eigen::Vector3d& t1, Eigen::Vector3d& t2) {
  Eigen::Index axis = 0;
  n.cwiseAbs().minCoeff(&axis);
  t1 = n.cross(Eigen::Vector3d::Unit(axis)).normalized();
  t2 = n.cross(t1);
}

void check_inputs(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                  const Eigen::Vector3d& com, const HoldingForcesSpec& spec) {
  if (points.size() != normals.size() || points.empty())
    throw InputError("holding forces: " + std::to_string(points.size()) + " contact points for " +
                     std::to_string(normals.size()) + " normals");
  for (size_t i = 0; i < points.size(); ++i)
    if (!points[i].allFinite() || !normals[i].allFinite() || !(normals[i].norm() > 1e-9))
      throw InputError("holding forces: contact " + std::to_string(i) + " has a non-finite point or normal");
  if (!com.allFinite()) throw InputError("holding forces: the centre of mass is not finite");
  if (!(spec.mass_kg > 0) || !std::isfinite(spec.mass_kg)) throw InputError("holding forces: mass must be finite and > 0");
  if (!(spec.gravity_m_s2 > 0) || !std::isfinite(spec.gravity_m_s2)) throw InputError("holding forces: gravity must be > 0");
  if (!(spec.mu > 0) || !std::isfinite(spec.mu)) throw InputError("holding forces: mu must be finite and > 0");
  if (!(spec.total_normal_N > 0) || !std::isfinite(spec.total_normal_N))
    throw InputError("holding forces: the total normal force must be finite and > 0");
  if (spec.facets < 3) throw InputError("holding forces: the friction pyramid needs >= 3 facets");
  if (!spec.accel_box_m_s2.allFinite() || spec.accel_box_m_s2.minCoeff() < 0)
    throw InputError("holding forces: the acceleration box must be finite and >= 0");
}

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

// B_i = [I, -[r_i]x]: the displacement of contact i under the object twist (dx, dtheta) about c.
Eigen::Matrix<double, 3, 6> twist_to_point(const Eigen::Vector3d& r) {
  Eigen::Matrix<double, 3, 6> b;
  b << Eigen::Matrix3d::Identity(), -skew(r);
  return b;
}

// The load cases the reserve is taken over: a = 0 when the box is zero, else its 8 vertices (sign patterns).
std::vector<Eigen::Vector3d> load_cases(const Eigen::Vector3d& box) {
  if (box.isZero()) return {Eigen::Vector3d::Zero()};
  std::vector<Eigen::Vector3d> v;
  for (int k = 0; k < 8; ++k)
    v.emplace_back((k & 1 ? 1 : -1) * box.x(), (k & 2 ? 1 : -1) * box.y(), (k & 4 ? 1 : -1) * box.z());
  return v;
}

// The solver's point against every row and column bound (absolute tolerance tol), recomputing the row
// activities from the matrix rather than trusting the solver's.
bool lp_point_is_feasible(glp_prob* lp, double tol) {
  const int nrows = glp_get_num_rows(lp), ncols = glp_get_num_cols(lp);
  std::vector<double> x(ncols + 1);
  auto within = [tol](int type, double lb, double ub, double v) {
    switch (type) {
      case GLP_LO: return v >= lb - tol;
      case GLP_UP: return v <= ub + tol;
      case GLP_DB:
      case GLP_FX: return v >= lb - tol && v <= ub + tol;
      default: return true;  // GLP_FR
    }
  };
  for (int c = 1; c <= ncols; ++c) {
    x[c] = glp_get_col_prim(lp, c);
    if (!std::isfinite(x[c]) || !within(glp_get_col_type(lp, c), glp_get_col_lb(lp, c), glp_get_col_ub(lp, c), x[c])) return false;
  }
  std::vector<int> ind(ncols + 1);
  std::vector<double> val(ncols + 1);
  for (int r = 1; r <= nrows; ++r) {
    const int len = glp_get_mat_row(lp, r, ind.data(), val.data());
    double act = 0;
    for (int k = 1; k <= len; ++k) act += val[k] * x[ind[k]];
    if (!within(glp_get_row_type(lp, r), glp_get_row_lb(lp, r), glp_get_row_ub(lp, r), act)) return false;
  }
  return true;
}

// Per contact the 3x3 matrix M_i with df_i(a) = M_i a: K (and its factorisation) once for all load cases.
std::vector<Eigen::Matrix3d> compliant_load_matrices(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& com,
                                                     const std::vector<Eigen::Matrix3d>& stiffness, double mass_kg) {
  if (stiffness.size() != points.size())
    throw InputError("holding forces: " + std::to_string(stiffness.size()) + " contact stiffnesses for " +
                     std::to_string(points.size()) + " contacts");
  std::vector<Eigen::Matrix<double, 3, 6>> b;
  Eigen::Matrix<double, 6, 6> K = Eigen::Matrix<double, 6, 6>::Zero();
  for (size_t i = 0; i < points.size(); ++i) {
    if (!stiffness[i].allFinite() || !(stiffness[i].trace() > 0))
      throw InputError("holding forces: contact " + std::to_string(i) + " has a non-finite or non-positive stiffness");
    b.push_back(twist_to_point(points[i] - com));
    K += b[i].transpose() * stiffness[i] * b[i];
  }
  // Collinear contacts leave the rotation about their line free (K singular): the minimum-norm solution
  // gives that rotation no load, which is what such contacts can do.
  Eigen::Matrix<double, 6, 3> load = Eigen::Matrix<double, 6, 3>::Zero();
  load.topRows<3>() = mass_kg * Eigen::Matrix3d::Identity();
  const Eigen::Matrix<double, 6, 3> twist_per_accel = K.completeOrthogonalDecomposition().solve(load);
  std::vector<Eigen::Matrix3d> m;
  for (size_t i = 0; i < points.size(); ++i) m.push_back(stiffness[i] * b[i] * twist_per_accel);
  return m;
}

}  // namespace

std::vector<Eigen::Vector3d> compliant_load_response(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& com,
                                                     const std::vector<Eigen::Matrix3d>& stiffness, double mass_kg,
                                                     const Eigen::Vector3d& accel) {
  std::vector<Eigen::Vector3d> df;
  for (const Eigen::Matrix3d& m : compliant_load_matrices(points, com, stiffness, mass_kg)) df.push_back(m * accel);
  return df;
}

HoldingForces holding_forces(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals_in,
                             const Eigen::Vector3d& com, const HoldingForcesSpec& spec,
                             const std::vector<Eigen::Matrix3d>& stiffness, const std::vector<Eigen::Matrix3Xd>& jacobians) {
  check_inputs(points, normals_in, com, spec);
  const int nc = static_cast<int>(points.size()), m = spec.facets;
  const int nj = static_cast<int>(spec.torque_limit_Nm.size());
  if (nj > 0) {
    if (static_cast<int>(jacobians.size()) != nc)
      throw InputError("holding forces: " + std::to_string(jacobians.size()) + " joint Jacobians for " + std::to_string(nc) + " contacts");
    for (int i = 0; i < nc; ++i)
      if (jacobians[i].cols() != nj || !jacobians[i].allFinite())
        throw InputError("holding forces: contact " + std::to_string(i) + "'s joint Jacobian is not finite or not 3 x " + std::to_string(nj));
    for (double t : spec.torque_limit_Nm)
      if (!(t > 0) || !std::isfinite(t)) throw InputError("holding forces: joint torque limits must be finite and > 0");
  }
  // Per load case and contact the force change the LP's f_i must absorb (zero for the static LP).
  const std::vector<Eigen::Vector3d> cases = load_cases(spec.accel_box_m_s2);
  std::vector<std::vector<Eigen::Vector3d>> df(cases.size(), std::vector<Eigen::Vector3d>(nc, Eigen::Vector3d::Zero()));
  if (!spec.accel_box_m_s2.isZero()) {
    const std::vector<Eigen::Matrix3d> response = compliant_load_matrices(points, com, stiffness, spec.mass_kg);
    for (size_t v = 0; v < cases.size(); ++v)
      for (int i = 0; i < nc; ++i) df[v][i] = response[i] * cases[v];
  }
  const int ncase = static_cast<int>(cases.size());
  std::vector<Eigen::Vector3d> n(nc), t1(nc), t2(nc), r(nc);
  double length = 0;
  for (int i = 0; i < nc; ++i) {
    n[i] = normals_in[i].normalized();
    tangents(n[i], t1[i], t2[i]);
    r[i] = points[i] - com;
    length = std::max(length, r[i].norm());
  }
  // Moment rows are divided by a length of the grasp so that all equalities are in newtons (conditioning).
  const double inv_l = length > 1e-9 ? 1.0 / length : 1.0;
  const double mu_in = spec.mu * std::cos(M_PI / m);  // the pyramid inscribed in the cone

  glp_term_out(GLP_OFF);
  glp_prob* lp = glp_create_prob();
  glp_set_obj_dir(lp, GLP_MAX);
  // Columns: (a_i, b_i, c_i) for each contact, then s.
  const int ncols = 3 * nc + 1, s_col = 3 * nc + 1;
  glp_add_cols(lp, ncols);
  for (int i = 0; i < nc; ++i) {
    glp_set_col_bnds(lp, 3 * i + 1, GLP_LO, 0.0, 0.0);  // a_i >= 0
    glp_set_col_bnds(lp, 3 * i + 2, GLP_FR, 0.0, 0.0);
    glp_set_col_bnds(lp, 3 * i + 3, GLP_FR, 0.0, 0.0);
  }
  glp_set_col_bnds(lp, s_col, GLP_FR, 0.0, 0.0);
  glp_set_obj_coef(lp, s_col, 1.0);
  // Rows: 3 force, 3 moment, 1 normal sum, ncase * nc * m pyramid facets, ncase * nj joint torques.
  const int facet_rows = ncase * nc * m;
  const int nrows = 7 + facet_rows + ncase * nj;
  glp_add_rows(lp, nrows);
  const double weight = spec.mass_kg * spec.gravity_m_s2;
  for (int k = 0; k < 3; ++k) glp_set_row_bnds(lp, 1 + k, GLP_FX, k == 2 ? weight : 0.0, k == 2 ? weight : 0.0);
  for (int k = 0; k < 3; ++k) glp_set_row_bnds(lp, 4 + k, GLP_FX, 0.0, 0.0);
  if (nj > 0)
    glp_set_row_bnds(lp, 7, GLP_UP, 0.0, spec.total_normal_N);
  else
    glp_set_row_bnds(lp, 7, GLP_FX, spec.total_normal_N, spec.total_normal_N);
  std::vector<int> ia{0}, ja{0};
  std::vector<double> ar{0.0};
  auto put = [&](int row, int col, double v) {
    if (v == 0.0) return;
    ia.push_back(row);
    ja.push_back(col);
    ar.push_back(v);
  };
  for (int i = 0; i < nc; ++i) {
    const Eigen::Vector3d dirs[3] = {n[i], t1[i], t2[i]};
    for (int d = 0; d < 3; ++d) {
      const Eigen::Vector3d moment = r[i].cross(dirs[d]) * inv_l;
      for (int k = 0; k < 3; ++k) {
        put(1 + k, 3 * i + 1 + d, dirs[d][k]);
        put(4 + k, 3 * i + 1 + d, moment[k]);
      }
    }
    put(7, 3 * i + 1, 1.0);
    for (int v = 0; v < ncase; ++v)
      for (int j = 0; j < m; ++j) {
        const int row = 8 + (v * nc + i) * m + j;
        const double th = 2 * M_PI * j / m;
        // cos (b + t1.df) + sin (c + t2.df) - mu (a + n.df) + s <= 0, the constant df part moved right.
        const Eigen::Vector3d& d = df[v][i];
        const double shift = std::cos(th) * t1[i].dot(d) + std::sin(th) * t2[i].dot(d) - mu_in * n[i].dot(d);
        glp_set_row_bnds(lp, row, GLP_UP, 0.0, -shift);
        put(row, 3 * i + 2, std::cos(th));
        put(row, 3 * i + 3, std::sin(th));
        put(row, 3 * i + 1, -mu_in);
        put(row, s_col, 1.0);
      }
  }
  // Joint torques tau_j = sum_i J_i[:, j] . (f_i + df_i(a_v)) within +-limit_j, the df part moved to the bounds.
  for (int v = 0; v < ncase; ++v)
    for (int j = 0; j < nj; ++j) {
      const int row = 8 + facet_rows + v * nj + j;
      double shift = 0;
      for (int i = 0; i < nc; ++i) {
        const Eigen::Vector3d col = jacobians[i].col(j);
        shift += col.dot(df[v][i]);
        put(row, 3 * i + 1, col.dot(n[i]));
        put(row, 3 * i + 2, col.dot(t1[i]));
        put(row, 3 * i + 3, col.dot(t2[i]));
      }
      const double lim = spec.torque_limit_Nm[j];
      glp_set_row_bnds(lp, row, GLP_DB, -lim - shift, lim - shift);
    }
  glp_load_matrix(lp, static_cast<int>(ia.size()) - 1, ia.data(), ja.data(), ar.data());
  glp_smcp p;
  glp_init_smcp(&p);
  p.msg_lev = GLP_MSG_OFF;
  // No presolver: GLPK 5.0's (Debian 12) returned "optimal" points violating the moment rows by newton-metres
  // on a shake-robust camera grasp (checked with glpsol --exact on the written LP). Every answer is verified
  // against the rows below anyway.
  p.presolve = GLP_OFF;
  HoldingForces out;
  out.com_world = com;
  out.mass_kg = spec.mass_kg;
  out.total_normal_N = spec.total_normal_N;
  out.accel_box_m_s2 = spec.accel_box_m_s2;
  if (glp_simplex(lp, &p) == 0 && glp_get_status(lp) == GLP_OPT && lp_point_is_feasible(lp, 1e-6 * (1 + spec.total_normal_N))) {
    out.solved = true;
    out.margin_N = glp_get_col_prim(lp, s_col);
    for (int i = 0; i < nc; ++i) {
      const double a = glp_get_col_prim(lp, 3 * i + 1), b = glp_get_col_prim(lp, 3 * i + 2), c = glp_get_col_prim(lp, 3 * i + 3);
      out.normal_N.push_back(a);
      out.forces_world.push_back(a * n[i] + b * t1[i] + c * t2[i]);
    }
    // The reserve of f itself: its smallest facet slack.
    out.static_margin_N = std::numeric_limits<double>::infinity();
    for (int i = 0; i < nc; ++i)
      for (int j = 0; j < m; ++j) {
        const double th = 2 * M_PI * j / m;
        const Eigen::Vector3d& f = out.forces_world[i];
        out.static_margin_N = std::min(out.static_margin_N, mu_in * n[i].dot(f) - std::cos(th) * t1[i].dot(f) - std::sin(th) * t2[i].dot(f));
      }
    for (double a : out.normal_N) out.planned_normal_N += a;
    if (nj > 0) {
      out.joint_torque_Nm.assign(nj, 0.0);
      for (int i = 0; i < nc; ++i)
        for (int j = 0; j < nj; ++j) out.joint_torque_Nm[j] += jacobians[i].col(j).dot(out.forces_world[i]);
    }
    out.holds = out.margin_N > 0;
  }
  glp_delete_prob(lp);
  return out;
}

}  // namespace pong::execute
