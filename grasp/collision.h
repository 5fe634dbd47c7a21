// Signed collision distances between the robot's bodies and the obstacles (object convex pieces, table)
// and between robot bodies (hand self-collision, hand vs arm), with gradients d distance / d q.
// Narrow phase: FCL 0.7 with the libccd GJK solver (distance, nearest points) for separated pairs; in
// contact, a separating-axis penetration depth over the bodies' face normals (an upper bound on the depth,
// so a conservative signed distance; FCL's EPA aborts on Debian's assert-enabled build); broad phase:
// bounding spheres and separating-axis gaps against the pieces' vertex boxes and the table box; pairs
// surely farther than the cutoff (or than a nearer piece) are not evaluated.
//
// Conventions:
//  - World frame = the Kinematics world frame. Object pieces are given in the object frame and placed by
//    set_object_pose (T_world_object). The table is a box (default FRoGGeR's 1 x 2 x 0.1 m, top at z = 0,
//    centred at x = 0.34).
//  - distance = signed distance (negative in penetration) - margin. Margins: robot-obstacle pairs use the
//    body's margin (RobotModel, FRoGGeR per-link values; 0 for fingertip spheres); robot-robot pairs use
//    DistanceOptions::self_margin. Beyond the cutoff, distance = cutoff, near = false, gradient 0.
//  - normal: unit, from the other body (obstacle) to the robot body, = the direction in which moving the
//    robot's witness point increases the distance. gradient = normal^T J(point_robot) (obstacle fixed);
//    for robot-robot pairs gradient = normal^T (J_a(point_a) - J_b(point_b)).
//  - The gradient is exact where the witness points are unique (smooth faces, separated bodies); at
//    vertex-vertex / edge-edge contacts it is a subgradient.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <vector>

#include "datasets/core/mesh.h"
#include "grasp/kinematics.h"
#include "grasp/robot_model.h"

namespace pong::grasp {

struct BodyDistance {
  int shape = -1;   // robot shape index (RobotModel::shapes()); for self pairs the first shape
  int other = -1;   // object piece index, the second robot shape for self pairs, -1 for the table
  double distance = 0;  // m, signed, minus margin; = cutoff when !near
  bool near = false;    // evaluated by the narrow phase (within the cutoff)
  Eigen::Vector3d point_robot = Eigen::Vector3d::Zero();  // witness on `shape`, world
  Eigen::Vector3d point_other = Eigen::Vector3d::Zero();  // witness on `other`, world
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();      // unit, from other to robot
  Eigen::VectorXd gradient;                               // dof long (empty if gradients are off)
};

struct DistanceReport {
  std::vector<BodyDistance> object;     // one per non-fingertip robot shape: the nearest object piece
  std::vector<BodyDistance> fingertip;  // one per fingertip sphere (model order) vs the nearest piece
  std::vector<BodyDistance> table;      // one per robot shape checked against the table (incl. tips)
  std::vector<BodyDistance> self;       // one per RobotModel::self_pairs() entry
  // The smallest distance of each group (+cutoff when empty).
  double min_object() const;
  double min_fingertip() const;
  double min_table() const;
  double min_self() const;
};

struct DistanceOptions {
  double cutoff = 0.05;        // m: pairs whose distance (after margins) is surely above are skipped
  double self_margin = 0.002;  // m, robot-robot pairs
  bool object = true, fingertips = true, table = true, self = true;
  bool gradients = true;
  // Broad phase: separating-axis lower bounds (robot primitive vs a piece's vertex box or the table
  // box) on top of the bounding spheres. Off: spheres only (the benchmark's comparison); the
  // distances are the same either way, only fewer pairs reach the narrow phase.
  bool box_bounds = true;
};

class CollisionWorld {
 public:
  explicit CollisionWorld(const RobotModel& model);
  ~CollisionWorld();
  CollisionWorld(const CollisionWorld&) = delete;
  CollisionWorld& operator=(const CollisionWorld&) = delete;

  // Convex pieces (closed convex triangle meshes, object frame). Throws InputError naming the piece when
  // a piece has fewer than 4 vertices, non-finite vertices or face indices out of range.
  void set_object(const std::vector<TriangleMesh>& pieces, const Eigen::Isometry3d& world_from_object =
                                                               Eigen::Isometry3d::Identity());
  void set_object_pose(const Eigen::Isometry3d& world_from_object);
  void clear_object();
  int num_pieces() const;

  // Table box: full size and the pose of its centre. set_default_table(): FRoGGeR's table.
  void set_table(const Eigen::Vector3d& size, const Eigen::Isometry3d& world_from_centre);
  void set_default_table() { set_table({1.0, 2.0, 0.1}, Eigen::Isometry3d(Eigen::Translation3d(0.34, 0, -0.05))); }
  void clear_table();
  bool has_table() const;

  // Fills `out` for the configuration last passed to kin.update(). Reuses out's storage.
  void distances(const Kinematics& kin, const DistanceOptions& options, DistanceReport& out) const;
  DistanceReport distances(const Kinematics& kin, const DistanceOptions& options = {}) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Signed distance between two robot-independent primitives (used by tests and tools): FCL with the same
// request settings as CollisionWorld. Returns the distance and the witness points (world).
struct PrimitiveDistance {
  double distance;
  Eigen::Vector3d point_a, point_b;
};
PrimitiveDistance primitive_distance(const CollisionShape& a, const Eigen::Isometry3d& pose_a, const CollisionShape& b,
                                     const Eigen::Isometry3d& pose_b);

}  // namespace pong::grasp
