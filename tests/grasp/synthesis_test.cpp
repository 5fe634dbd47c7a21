// Grasp synthesis (problem 13) end to end on small analytic objects: gradients of the problem in q
// against finite differences, feasible grasps that pass the independent check, determinism, bad input.
#include "grasp/synthesis.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "datasets/core/json_io.h"
#include "datasets/object.h"
#include "grasp/synthesis_stage.h"

#include "datasets/core/error.h"
#include <unistd.h>
#include "surface/mesh_sdf_surface.h"
#include "tests/capture/test_meshes.h"
#include "tests/grasp/table_box_scene.h"

namespace pong::grasp {
namespace {

struct SphereScene {
  // A 4 cm radius ball resting on the table, 0.5 m in front of the arm.
  surface::SphereSurface surface{Eigen::Vector3d(0, 0, 0.04), 0.04};
  TriangleMesh mesh = capture::testing::icosphere(Eigen::Vector3d(0, 0, 0.04), 0.0405, 3);
  Eigen::Isometry3d T_world_object = Eigen::Isometry3d(Eigen::Translation3d(0.5, 0.0, 0.0));
};

using testing::evaluate_around;
using testing::load_robot;

// The arm + hand, the ball and the table, and quiet synthesis options for `grasps` starts.
struct ArmSphere {
  SphereScene scene;
  RobotModel robot = load_robot(RobotMode::ArmHand);
  CollisionWorld world{robot};
  ArmSphere() {
    world.set_object({scene.mesh}, scene.T_world_object);
    world.set_default_table();
  }
};
SynthesisOptions quiet_options(int grasps) {
  SynthesisOptions so;
  so.grasps = grasps;
  so.quiet = true;
  return so;
}

TEST(Synthesis, FindsFeasibleGraspsOnASphere) {
  SphereScene scene;
  const RobotModel robot = load_robot(RobotMode::ArmHand);
  CollisionWorld world(robot);
  world.set_object({scene.mesh}, scene.T_world_object);
  world.set_default_table();
  ProblemOptions po;
  GraspProblem problem(robot, scene.surface, world, scene.T_world_object, po);
  SynthesisOptions so;
  so.grasps = 4;
  so.quiet = true;
  const SynthesisResult r = synthesize(problem, scene.surface, object_box(scene.mesh), so);
  for (const GraspCandidate& g : r.grasps) {
    std::fprintf(stderr, "grasp %d: feasible %d attempts %d status %s L %.4g lbar %.3f surf %.2g mind %.3g (%s) %.3f s evals %d\n",
                 g.index, g.feasible, g.attempts, g.solver_status.c_str(), g.evaluation.L_fc, g.evaluation.lbar_star,
                 g.check.surface_m, g.check.min_distance_m, g.check.worst_constraint.c_str(), g.solve_seconds,
                 g.solver_evaluations);
    for (const auto& v : g.check.violations) std::fprintf(stderr, "   %s\n", v.c_str());
  }
  EXPECT_GE(r.feasible, 3);
  // Every grasp reported feasible passes the independent check, which is re-run here from scratch.
  for (const GraspCandidate& g : r.grasps) {
    if (!g.feasible) continue;
    GraspProblem fresh(robot, scene.surface, world, scene.T_world_object, po);
    const ConstraintCheck c = check_constraints(fresh, g.q, so.solver);
    EXPECT_TRUE(c.feasible);
    EXPECT_LE(c.surface_m, so.solver.accept_surface_m);
    EXPECT_GE(c.lbar_star, po.lbar_min - so.solver.lbar_tol);
    EXPECT_GT(g.evaluation.L_fc, 0.05);  // a ball is easy: the bound is well above zero
  }
  // Ranked: feasible first, by objective.
  for (size_t i = 1; i < r.grasps.size(); ++i) {
    if (r.grasps[i].feasible) {
      EXPECT_GE(r.grasps[i - 1].evaluation.objective, r.grasps[i].evaluation.objective);
    }
  }
}

TEST(Synthesis, ProblemGradientsMatchFiniteDifferences) {
  SphereScene scene;
  const RobotModel robot = load_robot(RobotMode::FreeHand);
  RobotModel hand = robot;
  hand.set_nominal_palm_pose(scene.T_world_object);
  CollisionWorld world(hand);
  world.set_object({scene.mesh}, scene.T_world_object);
  world.set_default_table();
  GraspProblem problem(hand, scene.surface, world, scene.T_world_object, ProblemOptions{});
  Kinematics kin(hand);
  Rng rng(7);
  const InitialGuess guess = sample_initial_guess(hand, kin, scene.surface, object_box(scene.mesh), scene.T_world_object, {}, rng);
  ASSERT_TRUE(guess.ok) << guess.reason;
  // Solve a little so the grasp is force closure (L_fc > 0 and differentiable), then differentiate.
  SolverOptions so;
  so.max_evaluations = 60;
  const Eigen::VectorXd q = solve_slsqp(problem, guess.q, so).q;
  const Evaluation e = problem.evaluate(q, true);
  ASSERT_GT(e.L_fc, 0.0);
  ASSERT_TRUE(e.objective_gradient_valid) << e.objective_note;
  const double h = 1e-6;
  for (int j = 0; j < problem.dof(); ++j) {
    const auto [em, ep] = evaluate_around(problem, q, j, h);
    const double fd = (ep.objective - em.objective) / (2 * h);
    EXPECT_NEAR(e.objective_gradient[j], fd, 1e-4 * std::max(1.0, std::abs(fd))) << "dL_fc/dq_" << j;
    for (int i = 0; i < e.equality.size(); ++i) {
      const double fe = (ep.equality[i] - em.equality[i]) / (2 * h);
      EXPECT_NEAR(e.equality_jacobian(i, j), fe, 1e-6 * std::max(1.0, std::abs(fe))) << "ds(x_" << i << ")/dq_" << j;
    }
    const double fl = (ep.inequality[0] - em.inequality[0]) / (2 * h);
    EXPECT_NEAR(e.inequality_jacobian(0, j), fl, 1e-4 * std::max(1.0, std::abs(fl))) << "d(0.3 - lbar*)/dq_" << j;
  }
}

// NLopt 2.7.1 stops SLSQP on ftol/xtol even at infeasible iterates (nlopt PR #465); from a start that
// is not force closure the PONG objective is flat, so it stopped there at once with "ftol reached".
// The convergence tests now run in our callbacks at feasible iterates only: a solve may end
// infeasible (time, evaluations), but never with a convergence status.
TEST(Synthesis, SolverReportsConvergenceOnlyAtFeasiblePoints) {
  // A 6 cm cube on the table (ground-truth SDF of its mesh, smoothed edges): the case where SLSQP used
  // to stop early, like the Rubik's cube of the benchmark.
  const testing::TableBoxScene scene(Eigen::Vector3d(-0.03, -0.03, 0), Eigen::Vector3d(0.03, 0.03, 0.06));
  const TriangleMesh& cube = scene.mesh;
  const surface::MeshSdfSurface& surface = scene.surface;
  const Eigen::Isometry3d& T = scene.T;
  const RobotModel& robot = scene.robot;
  const CollisionWorld& world = scene.world;
  GraspProblem problem(robot, surface, world, T, ProblemOptions{});
  Kinematics kin(robot);
  SolverOptions so;
  so.time_limit_s = 60;  // deterministic: evaluations bound the solve
  so.max_evaluations = 200;
  int converged = 0, infeasible_converged = 0;
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    Rng rng(seed);
    const InitialGuess guess = sample_initial_guess(robot, kin, surface, object_box(cube), T, {}, rng);
    if (!guess.ok) continue;
    const SolveResult r = solve_slsqp(problem, guess.q, so);
    const ConstraintCheck c = check_constraints(problem, r.q, so);
    std::fprintf(stderr, "seed %d: %s after %d evaluations, feasible %d\n", static_cast<int>(seed), r.status.c_str(),
                 r.evaluations, c.feasible);
    if (r.status == "ftol reached" || r.status == "xtol reached") {
      ++converged;
      if (!c.feasible) ++infeasible_converged;
    }
  }
  EXPECT_EQ(infeasible_converged, 0) << "solves reported converged at infeasible points";
  EXPECT_GE(converged, 3);
}

// A solve that passed through a feasible iterate returns a feasible point, whatever x NLopt hands back
// when the budget or a forced stop ends it (before, an infeasible final x with a higher objective than
// the best feasible iterate was kept: seen on the support-constrained warm starts). Cube on the table,
// support constraint at margin 0.45, short budgets so that many solves end mid-way.
TEST(Synthesis, SolveThatSawAFeasibleIterateReturnsAFeasiblePoint) {
  const testing::TableBoxScene scene(Eigen::Vector3d(-0.03, -0.03, 0), Eigen::Vector3d(0.03, 0.03, 0.06));
  ProblemOptions po;
  po.support.enabled = true;
  po.support.margin = 0.45;
  GraspProblem problem(scene.robot, scene.surface, scene.world, scene.T, po);
  Kinematics kin(scene.robot);
  int saw_feasible = 0;
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    Rng rng(seed);
    const InitialGuess guess = sample_initial_guess(scene.robot, kin, scene.surface, object_box(scene.mesh), scene.T, {}, rng);
    if (!guess.ok) continue;
    for (const Objective objective : {Objective::MinWeight, Objective::Pong})
      for (const int budget : {40, 90, 160}) {
        problem.set_objective(objective);
        SolverOptions so;
        so.time_limit_s = 60;
        so.max_evaluations = budget;
        const SolveResult r = solve_slsqp(problem, guess.q, so);
        if (r.first_feasible_iteration < 0) continue;
        ++saw_feasible;
        const ConstraintCheck c = check_constraints(problem, r.q, so);
        EXPECT_TRUE(c.feasible) << "seed " << seed << " " << objective_name(objective) << " budget " << budget << ": "
                                << r.status << ", first feasible iteration " << r.first_feasible_iteration
                                << (c.violations.empty() ? "" : ", " + c.violations.front());
      }
  }
  EXPECT_GE(saw_feasible, 6) << "too few solves reached a feasible iterate: nothing is tested";
}

// The warm start's early stop and the progress test end a solve at a feasible point (kept as the result).
TEST(Synthesis, EarlyStopsEndAtFeasiblePoints) {
  SphereScene scene;
  const RobotModel robot = load_robot(RobotMode::ArmHand);
  CollisionWorld world(robot);
  world.set_object({scene.mesh}, scene.T_world_object);
  world.set_default_table();
  GraspProblem problem(robot, scene.surface, world, scene.T_world_object, ProblemOptions{});
  Kinematics kin(robot);
  Rng rng(3);
  const InitialGuess guess = sample_initial_guess(robot, kin, scene.surface, object_box(scene.mesh), scene.T_world_object, {}, rng);
  ASSERT_TRUE(guess.ok) << guess.reason;
  SolverOptions so;
  so.time_limit_s = 60;
  so.stop_when_feasible = true;
  const SolveResult first = solve_slsqp(problem, guess.q, so);
  EXPECT_EQ(first.status, "feasible");
  EXPECT_TRUE(check_constraints(problem, first.q, so).feasible);
  so.stop_when_feasible = false;
  so.stall_iterations = 2;  // stops at the first iterate that does not improve on the best feasible one
  const SolveResult stalled = solve_slsqp(problem, first.q, so);
  EXPECT_TRUE(check_constraints(problem, stalled.q, so).feasible) << stalled.status;
  EXPECT_GE(problem.evaluate(stalled.q, false).objective, problem.evaluate(first.q, false).objective - 1e-12);
}

// Failed attempts say which constraint class is violated (bench and grasps.json failure analysis).
TEST(Synthesis, CheckNamesTheViolatedConstraintClasses) {
  SphereScene scene;
  const RobotModel robot = load_robot(RobotMode::ArmHand);
  CollisionWorld world(robot);
  world.set_object({scene.mesh}, scene.T_world_object);
  world.set_default_table();
  GraspProblem problem(robot, scene.surface, world, scene.T_world_object, ProblemOptions{});
  // Home: fingertips far off the surface, not force closure.
  const ConstraintCheck c = check_constraints(problem, robot.home(), SolverOptions{});
  ASSERT_FALSE(c.feasible);
  ASSERT_GE(c.kinds.size(), 2u);
  EXPECT_EQ(c.kinds[0], "surface");
  EXPECT_EQ(c.kinds[1], "lbar");
  // Outside the joint limits: named first.
  Eigen::VectorXd q = robot.home();
  q[0] = robot.upper()[0] + 0.1;
  const ConstraintCheck j = check_constraints(problem, q, SolverOptions{});
  ASSERT_FALSE(j.kinds.empty());
  EXPECT_EQ(j.kinds[0], "joint_limits");
  // Synthesis records every attempt with its classes; an unreachable object fails as "ik".
  scene.T_world_object = Eigen::Isometry3d(Eigen::Translation3d(2.5, 0.0, 0.0));
  CollisionWorld far(robot);
  far.set_object({scene.mesh}, scene.T_world_object);
  GraspProblem unreachable(robot, scene.surface, far, scene.T_world_object, ProblemOptions{});
  SynthesisOptions so;
  so.grasps = 1;
  so.quiet = true;
  so.guess.max_tries = 2;
  const SynthesisResult r = synthesize(unreachable, scene.surface, object_box(scene.mesh), so);
  ASSERT_EQ(r.grasps[0].history.size(), static_cast<size_t>(so.resamples));
  EXPECT_EQ(r.grasps[0].failure_kind(), "ik");
  EXPECT_FALSE(r.grasps[0].history[0].guess_ok);
}

TEST(Synthesis, IsDeterministicForASeed) {
  ArmSphere a;
  const SphereScene& scene = a.scene;
  const RobotModel& robot = a.robot;
  const CollisionWorld& world = a.world;
  const SynthesisOptions so = quiet_options(2);
  // The default options: the evaluation budget, not the wall-clock safety limit, ends the solves.
  Eigen::MatrixXd qs[2];
  for (int run = 0; run < 2; ++run) {
    GraspProblem problem(robot, scene.surface, world, scene.T_world_object, ProblemOptions{});
    const SynthesisResult r = synthesize(problem, scene.surface, object_box(scene.mesh), so);
    qs[run].resize(robot.dof(), 2);
    for (int g = 0; g < 2; ++g) {
      qs[run].col(g) = r.grasps[g].q;
      for (const AttemptRecord& a : r.grasps[g].history) EXPECT_NE(a.status, "time limit");
    }
  }
  EXPECT_EQ(qs[0], qs[1]);
}

TEST(Synthesis, UnreachableObjectGivesNoFeasibleGraspWithAReason) {
  SphereScene scene;
  scene.T_world_object = Eigen::Isometry3d(Eigen::Translation3d(2.5, 0.0, 0.0));  // beyond the arm's reach
  const RobotModel robot = load_robot(RobotMode::ArmHand);
  CollisionWorld world(robot);
  world.set_object({scene.mesh}, scene.T_world_object);
  GraspProblem problem(robot, scene.surface, world, scene.T_world_object, ProblemOptions{});
  SynthesisOptions so;
  so.grasps = 1;
  so.quiet = true;
  so.guess.max_tries = 3;
  const SynthesisResult r = synthesize(problem, scene.surface, object_box(scene.mesh), so);
  ASSERT_EQ(r.grasps.size(), 1u);
  EXPECT_FALSE(r.grasps[0].feasible);
  EXPECT_NE(r.grasps[0].solver_status.find("cannot reach"), std::string::npos) << r.grasps[0].solver_status;
}

// A ball of 0.6 m diameter: the free hand's fingertips cannot all reach its surface with force
// closure. The result is "no feasible grasp" with the violated classes, never a grasp reported feasible.
TEST(Synthesis, ObjectLargerThanTheHandSpansGivesNoFeasibleGrasp) {
  const double radius = 0.3;
  surface::SphereSurface ball(Eigen::Vector3d(0, 0, radius), radius);
  const TriangleMesh mesh = capture::testing::icosphere(Eigen::Vector3d(0, 0, radius), radius * 1.01, 3);
  const Eigen::Isometry3d T(Eigen::Translation3d(0.5, 0.0, 0.0));
  RobotModel robot = load_robot(RobotMode::FreeHand);
  robot.set_nominal_palm_pose(T);
  CollisionWorld world(robot);
  world.set_object({mesh}, T);
  world.set_default_table();
  GraspProblem problem(robot, ball, world, T, ProblemOptions{});
  SynthesisOptions so;
  so.grasps = 1;
  so.resamples = 2;
  so.quiet = true;
  so.guess.max_tries = 4;
  const SynthesisResult r = synthesize(problem, ball, object_box(mesh), so);
  ASSERT_EQ(r.grasps.size(), 1u);
  EXPECT_FALSE(r.grasps[0].feasible) << r.grasps[0].solver_status;
  EXPECT_EQ(r.feasible, 0);
  EXPECT_FALSE(r.grasps[0].failure_kind().empty());
  for (const AttemptRecord& a : r.grasps[0].history) EXPECT_FALSE(a.kinds.empty()) << a.status;
  std::fprintf(stderr, "large ball: %s, failure %s\n", r.grasps[0].solver_status.c_str(), r.grasps[0].failure_kind().c_str());
}

TEST(Synthesis, IndependentCheckRejectsAConfigurationOffTheSurface) {
  SphereScene scene;
  const RobotModel robot = load_robot(RobotMode::ArmHand);
  CollisionWorld world(robot);
  world.set_object({scene.mesh}, scene.T_world_object);
  GraspProblem problem(robot, scene.surface, world, scene.T_world_object, ProblemOptions{});
  const ConstraintCheck c = check_constraints(problem, robot.home(), SolverOptions{});
  EXPECT_FALSE(c.feasible);
  EXPECT_FALSE(c.violations.empty());
}

// A contact on {s = 0} but outside the box bounds() says contains the solid is off the object (a
// phantom zero crossing of an interpolant): the independent check rejects it.
TEST(Synthesis, IndependentCheckRejectsContactsOutsideTheSurfaceBounds) {
  struct ShrunkBounds : surface::SphereSurface {
    using SphereSurface::SphereSurface;
    Eigen::AlignedBox3d bounds() const override {  // the ball's top 1 cm only
      return {Eigen::Vector3d(-0.04, -0.04, 0.07), Eigen::Vector3d(0.04, 0.04, 0.08)};
    }
  };
  const ShrunkBounds shrunk(Eigen::Vector3d(0, 0, 0.04), 0.04);
  ArmSphere a;
  const SphereScene& scene = a.scene;
  const RobotModel& robot = a.robot;
  const CollisionWorld& world = a.world;
  const SynthesisOptions so = quiet_options(2);
  GraspProblem problem(robot, scene.surface, world, scene.T_world_object, ProblemOptions{});
  const SynthesisResult r = synthesize(problem, scene.surface, object_box(scene.mesh), so);
  ASSERT_TRUE(r.grasps[0].feasible);
  GraspProblem lying(robot, shrunk, world, scene.T_world_object, ProblemOptions{});
  const ConstraintCheck c = check_constraints(lying, r.grasps[0].q, so.solver);
  EXPECT_FALSE(c.feasible);
  ASSERT_FALSE(c.kinds.empty());
  EXPECT_EQ(c.kinds.front(), "surface");
  bool named = false;
  for (const std::string& v : c.violations) named = named || v.find("outside the object's bounds") != std::string::npos;
  EXPECT_TRUE(named);
}

TEST(Synthesis, BadOptionsAreNamed) {
  EXPECT_THROW(parse_objective("max_fun"), InputError);
  SynthesisOptions so;
  so.grasps = 0;
  EXPECT_THROW(so.check(), InputError);
  SolverOptions stall;
  stall.stall_iterations = 1;
  EXPECT_THROW(stall.check(), InputError);
  ProblemOptions po;
  po.lbar_min = 1.5;
  EXPECT_THROW(po.check(), InputError);
}

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("pong_synthesis_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p;
}

TEST(GraspStage, WritesRankedGraspsSceneAndPreviewForABuiltinObject) {
  const fs::path out = temp_dir("stage"), object_dir = temp_dir("object");
  // A coarse builtin sphere saved as an object folder keeps the ground-truth SDF and pieces quick.
  datasets::BuiltinOptions bo;
  bo.resolution = 32;
  datasets::save_object(datasets::make_builtin_object("sphere", bo), object_dir);
  const Json summary =
      run_grasp_stage(object_dir.string(), out, Json{{"grasps", 2}, {"mode", "free_hand"}, {"quiet", true}});
  EXPECT_GE(summary["feasible"].get<int>(), 1);
  const JsonReader doc = JsonReader::from_file(out / "grasps.json");
  EXPECT_EQ(doc.at("format").string(), "pong.grasps");
  EXPECT_EQ(doc.at("robot").at("joint_names").items().size(), 16u);
  const auto grasps = doc.at("grasps").items();
  ASSERT_EQ(grasps.size(), 2u);
  EXPECT_TRUE(grasps[0].at("feasible").boolean());
  EXPECT_EQ(grasps[0].at("q").vector().size(), 22);
  EXPECT_EQ(grasps[0].at("contacts").items().size(), 4u);
  EXPECT_TRUE(grasps[0].at("violations").at("feasible").boolean());
  EXPECT_TRUE(fs::exists(out / "scene.ply"));
  EXPECT_TRUE(fs::exists(out / "preview.png"));
  EXPECT_TRUE(fs::exists(out / "hulls" / "decomposition.json"));
  fs::remove_all(out);
  fs::remove_all(object_dir);
}

TEST(GraspStage, BadConfigNamesTheFieldAndWritesNothing) {
  const fs::path out = temp_dir("bad");
  auto message = [&](const Json& cfg) {
    try {
      run_grasp_stage("sphere", out, cfg);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(Json{{"grasp_count", 3}}).find("grasp_count"), std::string::npos);
  EXPECT_NE(message(Json{{"objective", "fun"}}).find("objective"), std::string::npos);
  EXPECT_NE(message(Json{{"mode", "two_hands"}}).find("mode"), std::string::npos);
  EXPECT_NE(message(Json{{"grasps", 0}}).find("grasps"), std::string::npos);
  EXPECT_NE(message(Json{{"warm_start", "always"}}).find("warm_start"), std::string::npos);
  EXPECT_NE(message(Json{{"max_evaluations", 0}}).find("max_evaluations"), std::string::npos);
  EXPECT_FALSE(fs::exists(out));
}

TEST(GraspStage, CommandFailsWithOneLineForAMissingInput) {
  const fs::path out = temp_dir("cmd");
  const std::string cmd = std::string(PONG_BINARY) + " grasp synthesize /nonexistent/surface --out " + out.string() +
                          " > " + out.string() + ".log 2>&1";
  const int rc = std::system(cmd.c_str());
  EXPECT_NE(rc, 0);
  std::ifstream log(out.string() + ".log");
  std::string all((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(all.find("/nonexistent/surface"), std::string::npos) << all;
  EXPECT_FALSE(fs::exists(out));
  fs::remove(out.string() + ".log");
}

}  // namespace
}  // namespace pong::grasp
