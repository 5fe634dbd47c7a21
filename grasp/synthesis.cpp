#include "grasp/synthesis.h"

#include <nlopt.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <ctime>

#include "datasets/core/error.h"
#include "datasets/core/progress.h"

namespace pong::grasp {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// CPU time of the calling thread (s): solve times that do not grow with other processes' load.
double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void add_kind(std::vector<std::string>& kinds, const std::string& k) {
  if (std::find(kinds.begin(), kinds.end(), k) == kinds.end()) kinds.push_back(k);
}

const char* nlopt_status(nlopt_result r) {
  switch (r) {
    case NLOPT_SUCCESS: return "success";
    case NLOPT_STOPVAL_REACHED: return "stopval reached";
    case NLOPT_FTOL_REACHED: return "ftol reached";
    case NLOPT_XTOL_REACHED: return "xtol reached";
    case NLOPT_MAXEVAL_REACHED: return "max evaluations";
    case NLOPT_MAXTIME_REACHED: return "max time";
    case NLOPT_FAILURE: return "failure";
    case NLOPT_INVALID_ARGS: return "invalid arguments";
    case NLOPT_OUT_OF_MEMORY: return "out of memory";
    case NLOPT_ROUNDOFF_LIMITED: return "roundoff limited";
    case NLOPT_FORCED_STOP: return "forced stop";
    default: return "unknown";
  }
}

// Shared state of the NLopt callbacks of one solve.
struct SolveContext {
  GraspProblem* problem = nullptr;
  const SolverOptions* options = nullptr;
  nlopt_opt opt = nullptr;
  Clock::time_point start;
  bool timed_out = false;
  std::string error;  // a pong::Error raised inside a callback (NLopt's C API cannot carry it)
  // The best iterate that satisfies every constraint within the solver tolerances.
  bool have_best = false;
  double best_objective = -std::numeric_limits<double>::infinity();
  Eigen::VectorXd best_q;

  const Evaluation* eval(unsigned n, const double* x, bool gradients) {
    if (seconds_since(start) > options->time_limit_s) {
      timed_out = true;
      nlopt_force_stop(opt);
    }
    try {
      const Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(x, n);
      const Evaluation& e = problem->evaluate(q, gradients);
      track(e);
      return &e;
    } catch (const Error& ex) {
      error = ex.what();
      nlopt_force_stop(opt);
      return nullptr;
    }
  }

  // Within the solver tolerances (13c-e); the bounds (13b) hold for every SLSQP iterate.
  bool feasible(const Evaluation& e) const {
    if (e.max_surface_violation() > options->surface_tol_m) return false;
    if (e.inequality[0] > options->lbar_tol) return false;
    const int sb = problem->support_begin(), ni = static_cast<int>(e.inequality.size());
    if (sb > 1 && e.inequality.segment(1, sb - 1).maxCoeff() > options->collision_tol_m) return false;
    return !(ni > sb && e.inequality.tail(ni - sb).maxCoeff() > options->support_tol);
  }

  void track(const Evaluation& e) {
    if (!feasible(e)) return;
    if (!have_best || e.objective > best_objective) {
      have_best = true;
      best_objective = e.objective;
      best_q = e.q;
    }
  }

  // NLopt 2.7.1 (Debian) tests ftol/xtol after every line search even while the constraints are
  // violated (fixed upstream after 2.7.1, nlopt PR #465), so SLSQP stopped with "ftol reached" at
  // infeasible points: most failed attempts of the benchmark. NLopt's own ftol/xtol are therefore
  // off and the same tests (NLopt's relstop) are applied here between consecutive feasible iterates
  // at which SLSQP asks for gradients. Consecutive feasible ones, not consecutive ones: near a
  // force-closure boundary SLSQP alternates between a feasible iterate and a trial step where L_fc = 0
  // (zero gradient) and crawls there until the time limit (seen on the camera).
  bool have_prev = false;
  double prev_objective = 0;
  Eigen::VectorXd prev_q;
  std::string converged;  // "ftol reached" / "xtol reached" when this test stopped the solve

  static bool relstop(double old_v, double new_v, double rel, double abs) {
    const double d = std::abs(new_v - old_v);
    return d < abs || d < rel * 0.5 * (std::abs(new_v) + std::abs(old_v));
  }

  // SLSQP also gets caught in 2-cycles: a line search back to iterate A, a trial step to B, again
  // (both feasible on the Rubik's cube), each a new gradient evaluation, so the consecutive-iterate
  // tests never fire and the solve runs into the time limit. Hence a progress test over a window of
  // accepted iterates: once a feasible point is known, stop when the best feasible objective has not
  // improved by ftol_rel (relative) in `stall_iterations`. (The same test on the constraint violation
  // before any feasible point, tried with a 40-iteration window, stopped slow but successful
  // restorations: PONG 40/40 -> 36/40, min-weight 39/40 -> 30/40 feasible on the benchmark.)
  int iteration = 0;
  int progress_iteration = 0;
  double progress_objective = -std::numeric_limits<double>::infinity();

  void stop(const char* why) {
    converged = why;
    nlopt_force_stop(opt);
  }

  void accepted_iterate(const Evaluation& e) {
    ++iteration;
    if (have_best && best_objective > progress_objective + options->ftol_rel * std::abs(best_objective)) {
      progress_objective = best_objective;
      progress_iteration = iteration;
    }
    if (have_best && iteration - progress_iteration >= options->stall_iterations) return stop("no progress");
    if (!feasible(e)) return;
    if (options->stop_when_feasible) return stop("feasible");
    if (have_prev) {
      if (options->ftol_rel > 0 && relstop(prev_objective, e.objective, options->ftol_rel, 0.0)) {
        stop("ftol reached");
      } else {
        bool small = true;
        for (Eigen::Index j = 0; j < e.q.size() && small; ++j) small = relstop(prev_q[j], e.q[j], options->xtol, options->xtol);
        if (small) stop("xtol reached");
      }
    }
    have_prev = true;
    prev_objective = e.objective;
    prev_q = e.q;
  }
};

double objective_cb(unsigned n, const double* x, double* grad, void* data) {
  auto* ctx = static_cast<SolveContext*>(data);
  const Evaluation* e = ctx->eval(n, x, grad != nullptr);
  if (!e) {
    if (grad) std::fill(grad, grad + n, 0.0);
    return 0.0;
  }
  if (grad) {
    for (unsigned j = 0; j < n; ++j) grad[j] = -e->objective_gradient[j];
    ctx->accepted_iterate(*e);
  }
  return -e->objective;
}

void inequality_cb(unsigned m, double* result, unsigned n, const double* x, double* grad, void* data) {
  auto* ctx = static_cast<SolveContext*>(data);
  const Evaluation* e = ctx->eval(n, x, grad != nullptr);
  for (unsigned i = 0; i < m; ++i) {
    result[i] = e ? e->inequality[i] : 0.0;
    if (grad)
      for (unsigned j = 0; j < n; ++j) grad[i * n + j] = e ? e->inequality_jacobian(i, j) : 0.0;
  }
}

void equality_cb(unsigned m, double* result, unsigned n, const double* x, double* grad, void* data) {
  auto* ctx = static_cast<SolveContext*>(data);
  const Evaluation* e = ctx->eval(n, x, grad != nullptr);
  for (unsigned i = 0; i < m; ++i) {
    result[i] = e ? e->equality[i] : 0.0;
    if (grad)
      for (unsigned j = 0; j < n; ++j) grad[i * n + j] = e ? e->equality_jacobian(i, j) : 0.0;
  }
}

}  // namespace

void SolverOptions::check() const {
  if (!(time_limit_s > 0)) throw InputError("solver.time_limit_s: must be > 0");
  if (max_evaluations < 1) throw InputError("solver.max_evaluations: must be >= 1");
  if (stall_iterations < 2) throw InputError("solver.stall_iterations: must be >= 2");
  if (!(xtol > 0)) throw InputError("solver.xtol: must be > 0");
  if (!(ftol_rel >= 0)) throw InputError("solver.ftol_rel: must be >= 0");
  if (!(surface_tol_m > 0 && collision_tol_m > 0 && lbar_tol > 0 && support_tol > 0 && accept_surface_m > 0))
    throw InputError("solver tolerances: must be > 0");
}

void SynthesisOptions::check() const {
  if (grasps < 1) throw InputError("grasps: must be >= 1");
  if (resamples < 1) throw InputError("resamples: must be >= 1");
  solver.check();
  guess.check();
}

Json ConstraintCheck::to_json() const {
  return Json{{"feasible", feasible},       {"max_surface_violation_m", surface_m}, {"lbar_star", lbar_star},
              {"min_distance_m", min_distance_m}, {"worst_constraint", worst_constraint},
              {"joint_limit_violation", joint_limit}, {"min_support", min_support}, {"violations", violations},
              {"kinds", kinds}};
}

Json AttemptRecord::to_json() const {
  Json j{{"seed", std::to_string(seed)}, {"guess_ok", guess_ok}, {"guess_tries", guess_tries},
         {"warm_started", warm_started}, {"status", status}, {"kinds", kinds}, {"feasible", feasible},
         {"evaluations", evaluations}, {"seconds", seconds}, {"cpu_seconds", cpu_seconds}};
  if (!guess_ok) j["guess_reason"] = guess_reason;
  if (warm_started) {
    j["warm_status"] = warm_status;
    j["warm_kinds"] = warm_kinds;
  }
  return j;
}

std::string GraspCandidate::failure_kind() const {
  if (feasible) return "";
  if (history.empty()) return "none";
  const AttemptRecord& last = history.back();
  return last.kinds.empty() ? "unknown" : last.kinds.front();
}

ConstraintCheck check_constraints(GraspProblem& problem, const Eigen::VectorXd& q, const SolverOptions& o) {
  ConstraintCheck c;
  const Evaluation& e = problem.evaluate(q, false);
  const RobotModel& robot = problem.robot();
  c.joint_limit = std::max(0.0, std::max((robot.lower() - q).maxCoeff(), (q - robot.upper()).maxCoeff()));
  if (c.joint_limit > 1e-9) {
    c.violations.push_back("joint limits violated by " + std::to_string(c.joint_limit));
    add_kind(c.kinds, "joint_limits");
  }
  c.surface_m = e.max_surface_violation();
  for (int i = 0; i < e.equality.size(); ++i)
    if (std::abs(e.equality[i]) > o.accept_surface_m) {
      c.violations.push_back("fingertip " + std::to_string(i) + " off the surface: s = " + std::to_string(e.equality[i]) + " m");
      add_kind(c.kinds, "surface");
    }
  // s = 0 alone is not enough: a surface's interpolant may cross zero away from the object (seen:
  // contacts 0.3-0.6 m off the camera and the tape dispenser, |s| < 1e-5 m, before
  // MeshSdfSurface continued its grid by the distance). Every point of {s = 0} lies in bounds(), the
  // box containing the solid (implicit_surface.h), so a contact outside it is off the object.
  const Eigen::AlignedBox3d bounds = problem.surface().bounds();
  for (size_t i = 0; i < e.contacts.size(); ++i) {
    const double outside = bounds.exteriorDistance(e.contacts[i].point);
    if (outside > o.accept_surface_m) {
      c.violations.push_back("fingertip " + std::to_string(i) + " contact " + std::to_string(outside) +
                             " m outside the object's bounds");
      add_kind(c.kinds, "surface");
    }
  }
  c.lbar_star = e.lbar_star;
  if (e.inequality[0] > o.lbar_tol) {
    c.violations.push_back("lbar* = " + std::to_string(e.lbar_star) + " < " + std::to_string(problem.options().lbar_min));
    add_kind(c.kinds, "lbar");
  }
  std::vector<std::string> distance_kinds;
  c.min_distance_m = std::numeric_limits<double>::infinity();
  const int sb = problem.support_begin();
  for (int i = 1; i < sb; ++i) {
    const double d = -e.inequality[i];
    if (d < c.min_distance_m) {
      c.min_distance_m = d;
      c.worst_constraint = e.inequality_names[i];
    }
    if (e.inequality[i] > o.collision_tol_m) {
      c.violations.push_back(e.inequality_names[i] + " penetrates by " + std::to_string(e.inequality[i]) + " m");
      const std::string& name = e.inequality_names[i];
      const std::string group = name.substr(0, name.find(':'));
      add_kind(distance_kinds, group == "fingertip" ? "penetration" : group == "object" ? "collision" : group);
    }
  }
  for (const char* k : {"penetration", "collision", "table", "self"})
    if (std::find(distance_kinds.begin(), distance_kinds.end(), k) != distance_kinds.end()) c.kinds.push_back(k);
  c.min_support = e.support.empty() ? 0.0 : *std::min_element(e.support.begin(), e.support.end());
  for (int i = sb; i < e.inequality.size(); ++i)
    if (e.inequality[i] > o.support_tol) {
      const int f = i - sb;
      c.violations.push_back(e.inequality_names[i] + ": c = " + std::to_string(e.support[f]) + " < margin " +
                             std::to_string(problem.options().support.margin) + " (no upward friction to spare)");
      add_kind(c.kinds, "support");
    }
  c.feasible = c.violations.empty();
  return c;
}

SolveResult solve_slsqp(GraspProblem& problem, const Eigen::VectorXd& q0, const SolverOptions& o) {
  const unsigned n = static_cast<unsigned>(problem.dof());
  SolveContext ctx;
  ctx.problem = &problem;
  ctx.options = &o;
  ctx.opt = nlopt_create(NLOPT_LD_SLSQP, n);
  if (!ctx.opt) throw ResourceError("NLopt: cannot create the SLSQP optimiser");
  struct Guard {
    nlopt_opt o;
    ~Guard() { nlopt_destroy(o); }
  } guard{ctx.opt};

  const RobotModel& robot = problem.robot();
  nlopt_set_lower_bounds(ctx.opt, robot.lower().data());
  nlopt_set_upper_bounds(ctx.opt, robot.upper().data());
  nlopt_set_min_objective(ctx.opt, objective_cb, &ctx);
  const int mi = problem.num_inequalities(), me = problem.num_equalities();
  std::vector<double> tol_i(mi, o.collision_tol_m), tol_e(me, o.surface_tol_m);
  tol_i[0] = o.lbar_tol;
  for (int i = problem.support_begin(); i < mi; ++i) tol_i[i] = o.support_tol;
  nlopt_add_inequality_mconstraint(ctx.opt, mi, inequality_cb, &ctx, tol_i.data());
  nlopt_add_equality_mconstraint(ctx.opt, me, equality_cb, &ctx, tol_e.data());
  // ftol and xtol are tested in SolveContext::accepted_iterate (feasible iterates only), not by NLopt.
  nlopt_set_maxeval(ctx.opt, o.max_evaluations);

  std::vector<double> x(q0.data(), q0.data() + n);
  for (unsigned j = 0; j < n; ++j) x[j] = std::clamp(x[j], robot.lower()[j], robot.upper()[j]);
  double f = 0;
  const long evals0 = problem.evaluations();
  ctx.start = Clock::now();
  const nlopt_result r = nlopt_optimize(ctx.opt, x.data(), &f);

  SolveResult out;
  out.seconds = seconds_since(ctx.start);
  out.evaluations = static_cast<int>(problem.evaluations() - evals0);
  out.status = ctx.timed_out ? "time limit"
               : !ctx.error.empty() ? "error: " + ctx.error
               : !ctx.converged.empty() ? ctx.converged
                                        : nlopt_status(r);
  out.q = Eigen::Map<Eigen::VectorXd>(x.data(), n);
  // Prefer the final point when it is feasible; otherwise the best feasible iterate seen.
  ctx.track(problem.evaluate(out.q, false));
  if (ctx.have_best) {
    const Evaluation& fin = problem.evaluate(out.q, false);
    const bool final_ok = ctx.best_q == out.q || fin.objective >= ctx.best_objective;
    if (!final_ok) out.q = ctx.best_q;
  }
  return out;
}

double SynthesisResult::seconds_per_feasible() const {
  return feasible > 0 ? seconds / feasible : std::numeric_limits<double>::infinity();
}

SynthesisResult synthesize(GraspProblem& problem, const surface::ImplicitSurface& surface, const ObjectBox& box,
                           const SynthesisOptions& o) {
  o.check();
  SynthesisResult result;
  const auto t0 = Clock::now();
  Kinematics kin(problem.robot());
  Progress progress("grasp", "grasps", o.grasps, o.quiet);
  for (int g = 0; g < o.grasps; ++g) {
    GraspCandidate cand;
    cand.index = g;
    const auto tg = Clock::now();
    const double cg = thread_cpu_seconds();
    for (int attempt = 0; attempt < o.resamples; ++attempt) {
      const auto ta = Clock::now();
      const double ca = thread_cpu_seconds();
      AttemptRecord rec;
      cand.attempts = attempt + 1;
      cand.seed = mix64(o.seed ^ mix64(static_cast<uint64_t>(g) * 1000003ULL + static_cast<uint64_t>(attempt)));
      rec.seed = cand.seed;
      Rng rng(cand.seed);
      const InitialGuess guess = sample_initial_guess(problem.robot(), kin, surface, box, problem.T_world_object(), o.guess, rng);
      rec.guess_ok = guess.ok;
      rec.guess_tries = guess.tries;
      if (!guess.ok) {
        cand.solver_status = guess.reason;
        rec.guess_reason = guess.reason;
        rec.status = "no initial guess";
        rec.kinds = {"ik"};
        rec.seconds = seconds_since(ta);
        rec.cpu_seconds = thread_cpu_seconds() - ca;
        cand.history.push_back(std::move(rec));
        continue;
      }
      cand.q_initial = guess.q;
      Eigen::VectorXd start = guess.q;
      const Objective objective = problem.options().objective;
      cand.warm_started = false;
      const int evals0 = cand.solver_evaluations;
      if (o.min_weight_warm_start && objective != Objective::MinWeight && problem.evaluate(start, false).objective <= 0) {
        problem.set_objective(Objective::MinWeight);
        SolverOptions warm = o.solver;
        warm.stop_when_feasible = o.warm_start_until_feasible;
        const SolveResult w = solve_slsqp(problem, start, warm);
        problem.set_objective(objective);
        cand.solver_evaluations += w.evaluations;
        cand.warm_started = true;
        start = w.q;
        rec.warm_started = true;
        rec.warm_status = w.status;
        rec.warm_kinds = check_constraints(problem, start, o.solver).kinds;
      }
      const SolveResult s = solve_slsqp(problem, start, o.solver);
      cand.q = s.q;
      cand.solver_status = s.status;
      cand.solver_evaluations += s.evaluations;
      cand.check = check_constraints(problem, s.q, o.solver);
      rec.status = s.status;
      rec.kinds = cand.check.kinds;
      if (!cand.check.feasible && cand.warm_started) {
        // The second solve left the feasible set it started from: keep the warm start's grasp (feasible,
        // with a lower objective) rather than report none.
        const ConstraintCheck warm = check_constraints(problem, start, o.solver);
        if (warm.feasible) {
          cand.q = start;
          cand.check = warm;
          cand.solver_status = s.status + " (infeasible; the min-weight warm start's grasp is kept)";
        }
      }
      cand.evaluation = problem.evaluate(cand.q, false);
      cand.feasible = cand.check.feasible;
      rec.feasible = cand.feasible;
      rec.evaluations = cand.solver_evaluations - evals0;
      rec.seconds = seconds_since(ta);
      rec.cpu_seconds = thread_cpu_seconds() - ca;
      cand.history.push_back(std::move(rec));
      if (cand.feasible) break;
    }
    cand.solve_seconds = seconds_since(tg);
    cand.cpu_seconds = thread_cpu_seconds() - cg;
    if (cand.feasible) ++result.feasible;
    char extra[160];
    std::snprintf(extra, sizeof extra, "feasible %d, last: %s, %s %.3g", result.feasible, cand.solver_status.c_str(),
                  objective_name(problem.options().objective), cand.feasible ? cand.evaluation.objective : 0.0);
    result.grasps.push_back(std::move(cand));
    progress.update(g + 1, extra);
  }
  result.seconds = seconds_since(t0);
  std::stable_sort(result.grasps.begin(), result.grasps.end(), [](const GraspCandidate& a, const GraspCandidate& b) {
    if (a.feasible != b.feasible) return a.feasible;
    return a.feasible && a.evaluation.objective > b.evaluation.objective;
  });
  return result;
}

}  // namespace pong::grasp
