// Test grasps for the execute stage (tests only, not the product): a sphere resting on the table and an
// Allegro hand whose fingertips were put on it by fingertip IK, written as a pong.grasps v1 file plus a
// convex-piece folder, as the grasp synthesis and `pong surface decompose` would write them.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>

namespace pong::execute::test_support {

struct TestGrasp {
  std::filesystem::path grasps_json, hulls;
  double radius_m = 0, mass_kg = 0;
  Eigen::Vector3d centre_world = Eigen::Vector3d::Zero();
};

// A FreeHand grasp of a sphere (radius_m, resting on z = 0) from above. object_offset moves the object (in
// the world) after the grasp is made: a large offset gives a grasp with no contact.
// pieces = 1 writes the sphere as one hull; 16 as 8 azimuth sectors x 2 hemispheres (a 16-piece object of the
// same shape, for the simulation benchmark).
TestGrasp make_sphere_grasp(const std::filesystem::path& dir, double radius_m = 0.035, double mass_kg = 0.1,
                            const Eigen::Vector3d& object_offset = Eigen::Vector3d::Zero(), int pieces = 1);

// The same sphere grasp made with the FR3 + Allegro (arm_hand mode): the sphere rests on FRoGGeR's table at
// (x, 0) and the arm reaches the hand pose of the FreeHand grasp (rotated about the vertical until the arm IK
// reaches it). Throws std::runtime_error when no rotation is reachable.
TestGrasp make_arm_sphere_grasp(const std::filesystem::path& dir, double x = 0.5, double radius_m = 0.045,
                                double mass_kg = 0.1);

}  // namespace pong::execute::test_support
