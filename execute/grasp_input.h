// Inputs of the execute stage: a grasp file (grasp/grasps.json, format "pong.grasps" version 1, written by
// the grasp synthesis) checked against the robot it names, and the object's convex pieces.
//
// grasps.json (the fields read here; others are ignored):
//   {"format":"pong.grasps","version":1,
//    "robot":{"urdf":"<path>","config":"<path>","mode":"arm_hand"|"free_hand","joint_names":[...],
//             "nominal_palm_pose":[[4x4]] (optional, FreeHand only; when absent, identity or the grasp stage's
//             translation to the object position, whichever reproduces fingertip_centres_world_m)},
//    "object":{"source":"<surface spec>","T_world_object":[[4x4 row-major]],"hulls":"<dir>"|null},
//    "grasps":[{"rank":0,"feasible":true,"q":[...],"L_fc":..,
//               "contacts":[{"finger":"index","point_m":[x,y,z],"normal":[inward unit]}, ...],
//               "fingertip_centres_world_m":[[x,y,z] x 4] (optional; checked against FK when present),
//               "seed": integer or decimal string}]}
// Frames: contact points and normals in the object frame; T_world_object maps object points into the
// world frame of the robot mode (ArmHand: fr3_link0; FreeHand: the frame the palm coordinates refer to).
// Relative robot/hull paths are resolved against the grasp file's folder first, then the working folder.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "datasets/core/mesh.h"
#include "grasp/robot_model.h"

namespace pong::execute {

namespace fs = std::filesystem;

struct GraspContact {
  std::string finger;
  Eigen::Vector3d point_object = Eigen::Vector3d::Zero();   // m, object frame
  Eigen::Vector3d normal_inward = Eigen::Vector3d::UnitZ(); // unit, object frame, into the object
};

struct GraspRecord {
  int rank = 0;
  bool feasible = true;
  Eigen::VectorXd q;  // mode-dependent (ArmHand: 23 joint values; FreeHand: t(3), r(3), 16 hand joints)
  std::vector<GraspContact> contacts;          // one per fingertip, config order
  std::vector<Eigen::Vector3d> tip_centres_world;  // optional (empty when absent)
  double L_fc = std::numeric_limits<double>::quiet_NaN();
  uint64_t seed = 0;
};

struct GraspsFile {
  fs::path path;
  fs::path urdf, config;
  grasp::RobotMode mode = grasp::RobotMode::ArmHand;
  std::vector<std::string> joint_names;
  std::optional<Eigen::Isometry3d> nominal_palm_pose;
  std::string object_source;
  Eigen::Isometry3d T_world_object = Eigen::Isometry3d::Identity();
  std::optional<fs::path> hulls;
  std::string objective;
  std::vector<GraspRecord> grasps;
};

// Parses and validates (InputError "<file>: grasps[2].q[5]: not a finite number", IoError for a missing
// file). Checks: format/version, mode, 4x4 rigid T_world_object, per grasp q length = the joint count of
// the mode (joint_names.size() + 6 for FreeHand), finite q, one contact per fingertip with unit normals.
//
// robot_files: robot description files that replace the ones the file records. The grasp stage records
// them as absolute paths of the machine (and checkout) that planned the grasps, so a run folder copied
// elsewhere needs them re-pointed (CLI --robot-urdf / --robot-config); empty members keep the recorded
// path. load_grasp_robot still checks the joint names, so a different robot is caught.
struct RobotFiles {
  fs::path urdf, config;
};
GraspsFile read_grasps_file(const fs::path& path, const RobotFiles& robot_files = {});

// The robot the file names, in the file's mode, after checking joint_names against the model's
// (InputError "<file>: robot.joint_names[3]: 'x' but <urdf> has 'y'"). FreeHand: the nominal palm pose
// is set from the file.
grasp::RobotModel load_grasp_robot(const GraspsFile& file);
// The grasp of the given rank (InputError listing the ranks present when absent).
const GraspRecord& grasp_by_rank(const GraspsFile& file, int rank);

// Convex pieces from a folder written by `pong surface decompose` (decomposition.json's "hulls" list, else
// every hull_*.obj / *.stl in name order). Throws IoError for a missing folder, InputError when it holds
// no piece or a piece is not a usable closed mesh (fewer than 4 vertices).
std::vector<TriangleMesh> load_convex_pieces(const fs::path& dir);

}  // namespace pong::execute
