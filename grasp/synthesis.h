// Grasp synthesis: problem (13) (grasp/synthesis_problem.h) solved with NLopt's SLSQP from sampled
// initial guesses (grasp/initial_guess.h), each solve under an evaluation budget and a wall-clock
// safety limit enforced here (NLopt's own maxtime was reported flaky, pong-math.md), resampled on failure, every result re-checked
// against the constraints after the solver returns (the solver's own verdict is not trusted).
//
// Settings (pong-math.md, FRoGGeR): minimise -M(q); xtol_rel = xtol_abs = 1e-6, maxeval 1000, and
// ftol_rel 1e-5 (ours: SLSQP otherwise spends most of its time on the last digits of L_fc). ftol and
// xtol are tested by us between consecutive feasible iterates, not by NLopt: Debian's NLopt 2.7.1
// also stops on them at infeasible iterates (fixed upstream later, nlopt PR #465);
// constraint tolerances: surface 5e-4 m, collisions 1e-3 m, lbar* 1e-5, support (when enabled) 1e-3 in
// n_z. The independent check accepts a grasp when |s(x_i)| <= accept_surface_m (1e-3), lbar* >=
// lbar_min - 1e-5, every distance >= -1e-3 (fingertips: >= -d_pen - 1e-3), n_iz >= z_min - 1e-3 (the
// support constraint, synthesis_problem.h) and q within the joint limits.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "datasets/core/json_io.h"
#include "grasp/initial_guess.h"
#include "grasp/synthesis_problem.h"

namespace pong::grasp {

struct SolverOptions {
  // Budgets per solve. The evaluation budget is the one that binds (deterministic: the same inputs
  // and seed give the same grasps on any machine, at any load); the wall-clock limit is a safety net
  // against a pathologically slow solve, reported as status "time limit", the one stop that depends
  // on the machine. Before, a 1 s wall-clock limit was the main stop and runs of the same inputs
  // differed with the machine's load.
  double time_limit_s = 5.0;
  int max_evaluations = 1000;
  double xtol = 1e-6;
  double ftol_rel = 1e-5;        // stop when the objective improves by less than this (relative)
  // Stop when the best feasible objective gained less than ftol_rel (relative) in this many SLSQP
  // iterations ("no progress"): SLSQP can 2-cycle between two iterates until the time limit.
  int stall_iterations = 30;
  bool stop_when_feasible = false;  // stop at the first iterate satisfying every constraint ("feasible")
  double surface_tol_m = 5e-4;
  double collision_tol_m = 1e-3;
  double lbar_tol = 1e-5;
  double support_tol = 1e-3;       // n_iz below z_min (dimensionless; 1e-3 is ~0.07 deg at 35 deg)
  double accept_surface_m = 1e-3;  // independent check
  void check() const;
};

struct SynthesisOptions {
  int grasps = 4;        // grasps to synthesise (independent starts)
  int resamples = 3;     // solves per grasp before giving up ("within 3 resamples")
  uint64_t seed = 0;
  SolverOptions solver;
  InitialGuessOptions guess;
  // PONG and Ferrari-Canny are 0, with a zero gradient, wherever the grasp is not force closure, so
  // from such a start SLSQP sees a flat objective and stops (ftol) before (13c) holds. Then a first
  // solve maximises lbar* (FRoGGeR's objective, informative everywhere) under the same constraints,
  // and the requested objective is maximised from its result.
  bool min_weight_warm_start = true;
  // The warm start stops at its first feasible iterate (lbar* >= lbar_min: force closure, so PONG is
  // no longer flat) instead of maximising lbar*, an objective the PONG solve then leaves anyway. On the
  // benchmark (8 starts x 5 objects, seeds 0 and 1, deterministic budgets) it cut the median CPU time
  // per feasible grasp from 0.494 / 0.438 s to 0.253 / 0.348 s, every start still feasible, mean L_fc
  // 0.137 / 0.085 -> 0.112 / 0.084 (the seed-to-seed spread is larger). false: maximise lbar* first.
  bool warm_start_until_feasible = true;
  bool quiet = false;    // progress on stderr
  void check() const;
};

// The independent post-solve check of one configuration.
struct ConstraintCheck {
  bool feasible = false;
  double surface_m = 0;      // max |s(x_i)|
  double lbar_star = 0;
  double min_distance_m = 0; // worst collision constraint value (>= -tolerance when satisfied)
  std::string worst_constraint;
  double joint_limit = 0;    // max violation of q's bounds (rad or m)
  double min_support = 0;    // min_i c_i (world frame, mu_s), whether the constraint is enabled or not
  std::vector<std::string> violations;  // one line per violated constraint
  // The violated constraint classes, each once, in this order: "joint_limits", "surface" (a fingertip
  // off the surface, 13d), "lbar" (13c), "penetration" (a fingertip deeper than d_pen in a piece),
  // "collision" (a hand/arm body in an object piece), "table", "self" (13e), "support" (a contact whose
  // friction cone has too little upward reach, synthesis_problem.h). Empty when feasible.
  std::vector<std::string> kinds;
  Json to_json() const;
};
ConstraintCheck check_constraints(GraspProblem& problem, const Eigen::VectorXd& q, const SolverOptions& options);

// What one solve attempt of a grasp did (for failure analysis: bench JSON, grasps.json).
struct AttemptRecord {
  uint64_t seed = 0;
  bool guess_ok = false;
  int guess_tries = 0;            // initial-guess samples drawn (IK runs)
  std::string guess_reason;       // why no guess was found ("ik" failure)
  bool warm_started = false;
  std::string warm_status;        // the min-weight solve's status
  std::vector<std::string> warm_kinds;  // its independent check's violated classes (empty: feasible)
  std::string status;             // the final solve's status
  std::vector<std::string> kinds; // the final independent check's violated classes; {"ik"} without a guess
  bool feasible = false;
  int evaluations = 0;
  double seconds = 0, cpu_seconds = 0;  // wall clock and this thread's CPU time, sampling included
  Json to_json() const;
};

struct GraspCandidate {
  int index = 0;           // which start (0..grasps-1)
  int attempts = 0;        // solves used (1..resamples)
  uint64_t seed = 0;       // the seed of the successful (or last) attempt's sampler
  bool feasible = false;
  Eigen::VectorXd q, q_initial;
  Evaluation evaluation;   // at q (no gradients)
  ConstraintCheck check;
  std::string solver_status;  // NLopt's result, "time limit", or why no start was found
  bool warm_started = false;  // a min-weight solve ran first (SynthesisOptions::min_weight_warm_start)
  int solver_evaluations = 0;
  double solve_seconds = 0;   // all attempts of this grasp, incl. sampling
  double cpu_seconds = 0;     // the same, CPU time of the solving thread (robust to machine load)
  std::vector<AttemptRecord> history;  // one record per attempt
  // The failure class of an infeasible candidate: its last attempt's first violated class ("ik" when no
  // initial guess was found); empty when feasible.
  std::string failure_kind() const;
};

struct SynthesisResult {
  std::vector<GraspCandidate> grasps;  // ranked: feasible first, then by objective (descending)
  double seconds = 0;
  int feasible = 0;
  // total seconds / feasible grasps (infinite when none).
  double seconds_per_feasible() const;
};

// Runs the synthesis. `box` is the object's upright bounding box (object frame). Deterministic for
// given options.
SynthesisResult synthesize(GraspProblem& problem, const surface::ImplicitSurface& surface, const ObjectBox& box,
                           const SynthesisOptions& options);

// One SLSQP solve from q0 (exposed for tests and benchmarks).
struct SolveResult {
  Eigen::VectorXd q;
  std::string status;
  int evaluations = 0;
  double seconds = 0;
};
SolveResult solve_slsqp(GraspProblem& problem, const Eigen::VectorXd& q0, const SolverOptions& options);

}  // namespace pong::grasp
