// Fingertip forces that hold an object against gravity with the largest friction margin (grasp force
// optimisation, in the sense of Buss, Hashimoto & Moore 1996 / Boyd & Wegbreit 2007, linearised), for the
// `holding` squeeze (squeeze.h; ours, not the paper's).
//
// Why: eq. 14 moves every fingertip 1 cm along its inward normal. Under the joint P control of eq. 15 a
// blocked fingertip pushes with K_p (J J^T)^-1 times its displacement, which is not along the normal when
// the finger's stiffness is anisotropic, and the four pushes need not balance: on the heavy boxes the
// squeeze alone used 0.72 of the friction cone before the lift (README, Execute, "Session 8"), so the
// weight arriving at lift-off made the box pivot out. Here the forces are chosen first (statics), then the
// set-points that produce them.
//
// Problem (world frame, z up; contact i at p_i with inward unit normal n_i and tangents t1_i, t2_i;
// f_i = a_i n_i + b_i t1_i + c_i t2_i):
//     max s   s.t.  sum_i f_i = m g e_z                      (the fingers carry the weight)
//                   sum_i (p_i - c) x f_i = 0                 (no moment about the centre of mass c)
//                   sum_i a_i = A                             (the grip's total normal force, given)
//                   (cos th_j, sin th_j) . (b_i, c_i) <= mu cos(pi / m) a_i - s,  j = 1..m, a_i >= 0
// an LP (GLPK) whose pyramid of m facets lies inside the friction cone; s (newtons) is the smallest
// friction reserve over the contacts. s > 0: the grip holds the weight statically with every contact strictly
// inside its cone. The LP always has a solution when its equalities do (s may be negative).
#pragma once

#include <Eigen/Core>
#include <vector>

namespace pong::execute {

struct HoldingForcesSpec {
  double mass_kg = 0;                  // > 0
  double gravity_m_s2 = 9.81;
  double mu = 0.7;                     // friction coefficient of the contacts (the simulation's)
  double total_normal_N = 0;           // A > 0
  int facets = 16;                     // m >= 3
};

struct HoldingForces {
  bool solved = false;                 // GLPK found an optimum (false: the equalities have no solution)
  std::vector<Eigen::Vector3d> forces_world;  // f_i, N (on the object)
  std::vector<double> normal_N;        // a_i
  double margin_N = 0;                 // s
  bool holds = false;                  // solved and s > 0
  Eigen::Vector3d com_world = Eigen::Vector3d::Zero();  // the inputs the forces were planned for
  double mass_kg = 0, total_normal_N = 0;
};

// InputError for mismatched sizes, non-finite points / normals / centre, or a bad spec.
HoldingForces holding_forces(const std::vector<Eigen::Vector3d>& points_world, const std::vector<Eigen::Vector3d>& normals_world,
                             const Eigen::Vector3d& com_world, const HoldingForcesSpec& spec);

}  // namespace pong::execute
