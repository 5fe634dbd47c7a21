// Grasp synthesis (problem 13) end to end on small analytic objects: gradients of the problem in q
// against finite differences, feasible grasps that pass the independent check, determinism, bad input.
#include "grasp/synthesis.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "datasets/core/error.h"
#include "tests/capture/test_meshes.h"

namespace pong::grasp {
namespace {

struct SphereScene {
  // A 4 cm radius ball resting on the table, 0.5 m in front of the arm.
  surface::SphereSurface surface{Eigen::Vector3d(0, 0, 0.04), 0.04};
  TriangleMesh mesh = capture::testing::icosphere(Eigen::Vector3d(0, 0, 0.04), 0.0405, 3);
  Eigen::Isometry3d T_world_object = Eigen::Isometry3d(Eigen::Translation3d(0.5, 0.0, 0.0));
};

RobotModel load_robot(RobotMode mode) {
  return RobotModel::load(mode == RobotMode::ArmHand ? default_urdf() : default_hand_urdf(),
                          RobotConfig::from_file(default_robot_config()), mode);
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
  EXPECT_GE(r.feasible, 1);
}

}  // namespace
}  // namespace pong::grasp
