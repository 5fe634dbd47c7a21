// Shared fixture for the synthesis tests: a box mesh resting on the table 0.5 m in front of the FR3,
// grasped on the ground-truth SDF of its mesh (3 mm samples), with the arm + hand collision world.
#pragma once

#include <Eigen/Geometry>

#include "grasp/synthesis.h"
#include "surface/mesh_sdf_surface.h"
#include "tests/capture/test_meshes.h"

namespace pong::grasp::testing {

inline RobotModel load_robot(RobotMode mode) {
  return RobotModel::load(mode == RobotMode::ArmHand ? default_urdf() : default_hand_urdf(),
                          RobotConfig::from_file(default_robot_config()), mode);
}

inline surface::MeshSdfOptions table_box_sdf_options() {
  surface::MeshSdfOptions mo;
  mo.spacing_m = 0.003;
  return mo;
}

// The problem evaluated at q -+ h e_j (no derivatives; copies, since evaluate() returns its cache), for
// central-difference checks of the analytic Jacobians: d/dq_j ~ (plus - minus) / (2 h).
struct CentralDifference {
  Evaluation minus, plus;
};
inline CentralDifference evaluate_around(GraspProblem& problem, const Eigen::VectorXd& q, int j, double h) {
  Eigen::VectorXd qp = q, qm = q;
  qp[j] += h;
  qm[j] -= h;
  CentralDifference d;
  d.minus = problem.evaluate(qm, false);
  d.plus = problem.evaluate(qp, false);
  return d;
}

// Members in construction order: world refers to robot.
struct TableBoxScene {
  TableBoxScene(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi)
      : mesh(capture::testing::box(lo, hi)), surface(mesh, table_box_sdf_options()) {
    world.set_object({mesh}, T);
    world.set_default_table();
  }
  TriangleMesh mesh;
  surface::MeshSdfSurface surface;
  Eigen::Isometry3d T{Eigen::Translation3d(0.5, 0.0, 0.0)};
  RobotModel robot = load_robot(RobotMode::ArmHand);
  CollisionWorld world{robot};
};

}  // namespace pong::grasp::testing
