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
//                   sum_i a_i = A                             (the grip's total normal force, given;
//                                                              <= A with joint torque limits, below)
//                   (cos th_j, sin th_j) . (b_i, c_i) <= mu cos(pi / m) a_i - s,  j = 1..m, a_i >= 0
// an LP (GLPK) whose pyramid of m facets lies inside the friction cone; s (newtons) is the smallest
// friction reserve over the contacts. s > 0: the grip holds the weight statically with every contact strictly
// inside its cone. The LP always has a solution when its equalities do (s may be negative).
//
// Shake-robust variant (ours; `accel_box_m_s2` non-zero): the hand also accelerates (the lift, the shaky
// pickup's perturbation) by any a in the box |a_k| <= h_k (world axes). With sticking contacts and the
// fingertips' Cartesian stiffnesses K_i (eq. 15's P control: K_p (J_i J_i^T)^-1), the extra load m a at the
// centre of mass moves the object by the twist delta = K^-1 (m a, 0), K = sum_i B_i^T K_i B_i with
// B_i = [I, -[r_i]x] (r_i = p_i - c), and contact i's force changes by df_i(a) = K_i B_i K^-1 (m a, 0)
// (the linear compliant-grasp model; sum_i df_i = m a, no moment about c). df_i does not depend on f, so the
// forces f_i + df_i(a_v) at the box's 8 vertices a_v must all lie in the pyramids with reserve s: the same LP
// with 8 x the facet rows (their bounds shifted by df_i). By convexity every a inside the box is covered.
// Only the relative stiffnesses matter (K_p cancels).
//
// Joint torque limits (ours; `torque_limit_Nm` non-empty): with J_i the contact's 3 x n_j joint Jacobian
// (the joints' columns), the joint torques tau = sum_i J_i^T f_i (and, robust, sum_i J_i^T (f_i + df_i(a_v)))
// must lie within +-torque_limit_Nm. The grip then becomes a cap, sum_i a_i <= A: a squeeze whose forces
// would saturate a finger joint (0.7 N m on the Allegro) makes that finger soft exactly where the plan
// needs it stiff.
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
  // The shake-robust variant above: half-widths of the hand's acceleration box (m/s^2, world axes, >= 0).
  // Zero: the static LP. Non-zero needs the contacts' stiffnesses.
  Eigen::Vector3d accel_box_m_s2 = Eigen::Vector3d::Zero();
  // Joint torque bounds (N m, > 0, one per Jacobian column); empty: none. Needs the joint Jacobians.
  std::vector<double> torque_limit_Nm;
};

struct HoldingForces {
  bool solved = false;                 // GLPK found an optimum, verified against every row (false: no solution)
  std::vector<Eigen::Vector3d> forces_world;  // f_i, N (on the object)
  std::vector<double> normal_N;        // a_i
  double margin_N = 0;                 // s (the smallest over the load cases: static, or the box's 8 vertices)
  double static_margin_N = 0;          // the reserve of f itself (no acceleration; = margin_N for the static LP)
  bool holds = false;                  // solved and s > 0
  Eigen::Vector3d com_world = Eigen::Vector3d::Zero();  // the inputs the forces were planned for
  double mass_kg = 0, total_normal_N = 0;   // total_normal_N: A (the equality, or the cap with torque limits)
  double planned_normal_N = 0;               // sum_i a_i of the solution
  Eigen::Vector3d accel_box_m_s2 = Eigen::Vector3d::Zero();
  std::vector<double> joint_torque_Nm;       // tau = sum_i J_i^T f_i (with torque limits; else empty)
};

// `stiffness_world`: per contact its Cartesian stiffness (3x3, symmetric positive definite, any common
// scale), needed when spec.accel_box_m_s2 is non-zero (else ignored). `joint_jacobians`: per contact its
// 3 x n_j joint Jacobian (world), needed when spec.torque_limit_Nm is non-empty (n_j = its size). InputError
// for mismatched sizes, non-finite points / normals / centre / stiffnesses / Jacobians, or a bad spec.
HoldingForces holding_forces(const std::vector<Eigen::Vector3d>& points_world, const std::vector<Eigen::Vector3d>& normals_world,
                             const Eigen::Vector3d& com_world, const HoldingForcesSpec& spec,
                             const std::vector<Eigen::Matrix3d>& stiffness_world = {},
                             const std::vector<Eigen::Matrix3Xd>& joint_jacobians = {});

// The linear compliant-grasp response above: per contact the force change df_i (N, on the object) when the
// hand accelerates by `accel` (m/s^2) with the object of `mass_kg` sticking to the fingertips.
std::vector<Eigen::Vector3d> compliant_load_response(const std::vector<Eigen::Vector3d>& points_world, const Eigen::Vector3d& com_world,
                                                     const std::vector<Eigen::Matrix3d>& stiffness_world, double mass_kg,
                                                     const Eigen::Vector3d& accel);

}  // namespace pong::execute
