// Problem (13) of the PONG paper, the FRoGGeR set-up it extends, as functions of the robot
// configuration q with analytic gradients:
//
//   maximise   M(q)                           (13a) M = L_fc (PONG, default), lbar* or Ferrari-Canny
//   subject to q_min <= q <= q_max            (13b) (solver bounds)
//              lbar*(q) >= lbar_min           (13c) lbar_min = 0.3
//              s(x_i(q)) = 0, i = 1..n_f      (13d) x_i: the fingertip sphere's closest point to the object
//              d_m(q) >= 0,  m = 1..n_p       (13e) signed distances minus margins (grasp/collision.h):
//                                                   hand/arm bodies vs the object's convex pieces, every
//                                                   body vs the table, self-collision pairs; fingertip
//                                                   spheres vs the pieces may penetrate by d_pen
//              c_i(q) >= margin, i = 1..n_f   (ours, optional, off by default: SupportOptions) every
//                                                   contact's friction cone holds an upward force
//
// Frames: q and the collision world are in the world (robot base) frame; the surface s, the contacts
// and the metrics are in the object frame, T_world_object maps object to world (the object rests on the
// table, z up). Contact i (grasp/fingertip_contact.h) is computed at the fingertip centre mapped into the
// object frame, c_i = T_world_object^-1 FK_i(q), so dc_i/dq = R^T J_i(q).
//
// Gradients: dM/dq = sum_i (R^T J_i)^T (dx_i/dc)^T dM/dx_i + ... (chain_to_centre), with dM/d(contact)
// from the metrics' envelope-theorem / quadrature derivatives (pong_bound.h, min_weight.h). Where a
// metric has no unique derivative (degenerate LP, or not force closure: L_fc = 0 with a zero gradient),
// the evaluation says so (`objective_gradient_valid`); the optimiser continues with the one-sided value.
// Ferrari-Canny has no analytic gradient here: its derivative with respect to each contact's point and
// normal is taken by central differences (slow; for comparisons only, as in the paper's baselines).
//
// All constraints are returned in NLopt's form c(q) <= 0 (inequalities) and h(q) = 0 (equalities).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "grasp/collision.h"
#include "grasp/contact_model.h"
#include "grasp/fingertip_contact.h"
#include "grasp/kinematics.h"
#include "grasp/min_weight.h"
#include "grasp/pong_bound.h"
#include "grasp/robot_model.h"
#include "surface/implicit_surface.h"

namespace pong::grasp {

enum class Objective { Pong, MinWeight, FerrariCanny };

// The support constraint (ours, not the paper's: problem (13) plus one row per fingertip). In the world
// frame (z up, gravity -z), the friction cone of contact i (inward unit normal n_i, coefficient mu_s =
// the synthesis pyramid's mu) reaches upward by at most
//
//     c_i = n_iz + mu_s sqrt(1 - n_iz^2)        (the cone's highest ray, per unit normal force)
//
// so a contact with c_i < 0 (n_iz < -mu_s / sqrt(1 + mu_s^2): its inward normal more than atan(mu_s) =
// 35 deg below horizontal for mu_s = 0.7) can only push the object down. The constraint asks
// c_i >= margin of EVERY contact, not of an aggregate such as sum_i c_i or a soft minimum:
// - the contact forces are not chosen by the planner: eq. 14's uniform 1 cm squeeze under the eq. 15 P
//   control gives every finger a similar normal force N_i, so a steep contact's N_i |c_i| is weight the
//   others must carry by friction in addition to m g; a sum would let one such contact be traded against
//   the others, and measured on the heavy boxes that is what fails (execute README, "Heavy objects": with
//   one or more steep contacts 10 of 42 simulations held, with none 18 of 32; the steep tip unloads first
//   when the hand rises and the others then slide);
// - it is not too strict for opposing contacts: c_i grows as the normal turns upward (c_i >= 1 for
//   n_iz >= 0.82), so a thumb opposing from below or the side satisfies it with room; only contacts
//   pushing down on a top face or a steep top edge are excluded. Such a contact never carries weight
//   (the load to resist, m (g + a) with the shake's |a| < g, always points up); what it can give, a
//   torque, the remaining cones must then give, and (13c) still demands force closure of them all;
// - each row is smooth in q (below), a min over the contacts would not be.
// Solved in the equivalent form n_iz >= z_min: for -1 < margin <= 1, c(n_z) is increasing in n_z up to
// n_z = 1 / sqrt(1 + mu_s^2) and >= 1 above it, so c_i >= margin <=> n_iz >= z_min(margin, mu_s) =
// sin(asin(margin / sqrt(1 + mu_s^2)) - atan(mu_s)). That row is linear in n_z, with none of the
// sqrt's infinite slope at n_z = +-1 (a contact on a horizontal face). Its gradient: dn_z/dq =
// (R^T e_z)^T dnbar/dc (R^T J_i), dnbar/dc from the surface Hessian (fingertip_contact.h).
struct SupportOptions {
  bool enabled = false;
  double margin = 0.0;  // c_i >= margin (dimensionless, per unit normal force), in (-1, 1]
  // z_min above for friction coefficient mu.
  double min_normal_z(double mu) const;
  void check() const;  // InputError naming "support.margin"
};
// c_i of a world-frame inward normal (the value the constraint bounds; recorded in grasps.json).
double support_value(const Eigen::Vector3d& normal_world, double mu);
const char* objective_name(Objective o);
Objective parse_objective(const std::string& name);  // "pong" | "min_weight" | "ferrari_canny"; InputError

struct ProblemOptions {
  Objective objective = Objective::Pong;
  double lbar_min = 0.3;            // (13c)
  double fingertip_penetration_m = 0.004;  // d_pen: fingertip spheres vs convex pieces (FRoGGeR 3-5 mm)
  PyramidOptions pyramid;           // mu = 0.7, n_s = 4
  PongOptions pong;                 // K = 8, 16 nodes
  MinWeightOptions min_weight;
  FingertipContactOptions contact;  // radius from the robot model; eq. 12 sigmas
  DistanceOptions distance;         // cutoff, self margin, which groups
  double fd_step = 1e-5;            // Ferrari-Canny: central-difference step (m, and unit-normal units)
  SupportOptions support;           // ours, off by default (above)
  void check() const;               // InputError naming the field
};

// Everything known at one configuration.
struct Evaluation {
  Eigen::VectorXd q;
  double objective = 0;                  // M(q) (to maximise)
  Eigen::VectorXd objective_gradient;    // dM/dq (filled when gradients were requested)
  bool objective_gradient_valid = true;
  std::string objective_note;            // why not valid / why zero
  double L_fc = 0, lbar_star = 0, ferrari_canny = -1;  // ferrari_canny only for that objective or when asked
  PongStatus pong_status = PongStatus::NotForceClosure;
  std::vector<FingertipContact> contacts;  // object frame
  std::vector<Eigen::Vector3d> fingertip_centres_world;
  Eigen::VectorXd inequality;            // c(q) <= 0
  Eigen::MatrixXd inequality_jacobian;   // rows: constraints, cols: dof
  std::vector<std::string> inequality_names;  // "lbar*", "object:<shape link>", "table:<link>", "self:a|b",
                                              // "support:<fingertip link>" (the last n_f rows, when enabled)
  std::vector<double> support;           // c_i of every contact (world frame, mu_s), enabled or not
  Eigen::VectorXd equality;              // h(q) = s(x_i) (m)
  Eigen::MatrixXd equality_jacobian;
  bool has_gradients = false;

  // Worst violations, for reports and the independent check.
  double max_surface_violation() const;  // max |s(x_i)|
  double max_inequality() const;         // max c (<= 0 when satisfied)
  ContactSet contact_set() const;        // the contacts as the metrics take them
  Eigen::Matrix2Xd sigmas() const;
};

class GraspProblem {
 public:
  // References must outlive the problem. `world` must hold the object's pieces (and the table) placed
  // at T_world_object. Throws InputError when the robot has no fingertips or options are bad.
  GraspProblem(const RobotModel& robot, const surface::ImplicitSurface& surface, const CollisionWorld& world,
               const Eigen::Isometry3d& T_world_object, const ProblemOptions& options);

  int dof() const { return robot_.dof(); }
  int num_inequalities() const { return num_inequalities_; }
  // Rows [support_begin(), num_inequalities()) are the support constraint (none when disabled); the
  // rows 1..support_begin()-1 are collision distances (m).
  int support_begin() const { return num_inequalities_ - num_support_; }
  int num_equalities() const { return robot_.num_fingertips(); }
  const ProblemOptions& options() const { return options_; }
  // Switches the objective (13a) and drops the cached evaluation (the constraints are unchanged).
  void set_objective(Objective objective);
  const RobotModel& robot() const { return robot_; }
  const surface::ImplicitSurface& surface() const { return surface_; }
  const Eigen::Isometry3d& T_world_object() const { return T_world_object_; }

  // Evaluates everything at q (cached: a second call with the same q and no more gradients is free).
  // Throws NumericalError only when the surface has no normal at a fingertip (grad s = 0).
  const Evaluation& evaluate(const Eigen::VectorXd& q, bool gradients);
  long evaluations() const { return evaluations_; }

 private:
  void metrics(Evaluation& e, bool gradients);
  void ferrari_canny_metric(Evaluation& e, bool gradients);
  void collisions(Evaluation& e, bool gradients);
  void support(Evaluation& e, bool gradients);

  const RobotModel& robot_;
  const surface::ImplicitSurface& surface_;
  const CollisionWorld& world_;
  Eigen::Isometry3d T_world_object_;
  ProblemOptions options_;
  Kinematics kin_;
  PongEvaluator pong_;
  DistanceReport report_;
  Evaluation eval_;
  bool cached_ = false;
  int num_inequalities_ = 0;
  int num_support_ = 0;
  long evaluations_ = 0;
  Eigen::Matrix3Xd J_;
};

}  // namespace pong::grasp
