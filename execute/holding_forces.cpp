#include "execute/holding_forces.h"

#include <glpk.h>

#include <Eigen/Geometry>
#include <cmath>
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
}

}  // namespace

HoldingForces holding_forces(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals_in,
                             const Eigen::Vector3d& com, const HoldingForcesSpec& spec) {
  check_inputs(points, normals_in, com, spec);
  const int nc = static_cast<int>(points.size()), m = spec.facets;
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
  // Rows: 3 force, 3 moment, 1 normal sum, nc * m pyramid facets.
  const int nrows = 7 + nc * m;
  glp_add_rows(lp, nrows);
  const double weight = spec.mass_kg * spec.gravity_m_s2;
  for (int k = 0; k < 3; ++k) glp_set_row_bnds(lp, 1 + k, GLP_FX, k == 2 ? weight : 0.0, k == 2 ? weight : 0.0);
  for (int k = 0; k < 3; ++k) glp_set_row_bnds(lp, 4 + k, GLP_FX, 0.0, 0.0);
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
    for (int j = 0; j < m; ++j) {
      const int row = 8 + i * m + j;
      const double th = 2 * M_PI * j / m;
      glp_set_row_bnds(lp, row, GLP_UP, 0.0, 0.0);  // cos b + sin c - mu a + s <= 0
      put(row, 3 * i + 2, std::cos(th));
      put(row, 3 * i + 3, std::sin(th));
      put(row, 3 * i + 1, -mu_in);
      put(row, s_col, 1.0);
    }
  }
  glp_load_matrix(lp, static_cast<int>(ia.size()) - 1, ia.data(), ja.data(), ar.data());
  glp_smcp p;
  glp_init_smcp(&p);
  p.msg_lev = GLP_MSG_OFF;
  p.presolve = GLP_ON;  // reports an infeasible problem instead of failing on it
  HoldingForces out;
  out.com_world = com;
  out.mass_kg = spec.mass_kg;
  out.total_normal_N = spec.total_normal_N;
  if (glp_simplex(lp, &p) == 0 && glp_get_status(lp) == GLP_OPT) {
    out.solved = true;
    out.margin_N = glp_get_col_prim(lp, s_col);
    for (int i = 0; i < nc; ++i) {
      const double a = glp_get_col_prim(lp, 3 * i + 1), b = glp_get_col_prim(lp, 3 * i + 2), c = glp_get_col_prim(lp, 3 * i + 3);
      out.normal_N.push_back(a);
      out.forces_world.push_back(a * n[i] + b * t1[i] + c * t2[i]);
    }
    out.holds = out.margin_N > 0;
  }
  glp_delete_prob(lp);
  return out;
}

}  // namespace pong::execute
