// Triangle meshes of the robot's collision primitives at a configuration, for scene files (PLY) and
// preview renders of a grasp: people would rather look at the hand on the object than read q.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "datasets/core/mesh.h"
#include "grasp/kinematics.h"

namespace pong::grasp {

struct SceneOptions {
  bool hand_only = true;   // only the hand's shapes (the arm hides the view of most grasps)
  Eigen::Vector3f hand_colour{0.25f, 0.27f, 0.32f};
  Eigen::Vector3f fingertip_colour{0.85f, 0.25f, 0.15f};
  Eigen::Vector3f object_colour{0.70f, 0.68f, 0.62f};  // used when the object mesh has no colours
};

// The robot's collision shapes at kin's current configuration, mapped by `frame_from_world` (e.g. the
// object frame: T_world_object^-1), each with its colour.
TriangleMesh robot_mesh(const Kinematics& kin, const Eigen::Isometry3d& frame_from_world, const SceneOptions& options = {});

// Concatenates meshes (colours kept; a mesh without colours gets `fill`).
TriangleMesh merge_meshes(const std::vector<const TriangleMesh*>& meshes, const Eigen::Vector3f& fill);

}  // namespace pong::grasp
