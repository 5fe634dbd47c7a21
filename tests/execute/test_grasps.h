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
TestGrasp make_sphere_grasp(const std::filesystem::path& dir, double radius_m = 0.035, double mass_kg = 0.1,
                            const Eigen::Vector3d& object_offset = Eigen::Vector3d::Zero());

}  // namespace pong::execute::test_support
