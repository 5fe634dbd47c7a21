// Robot model for grasp synthesis: a URDF (urdfdom) plus what a URDF cannot say (RobotConfig: fingertip
// links and radius, per-link collision margins, excluded self-collision pairs, camera link, home pose,
// preshape), validated on load with one-line errors.
//
// Conventions:
//  - SI units (m, rad, kg). Poses are T_parent_child (maps child-frame points into the parent frame).
//  - Configuration order ("q"): the URDF's actuated joints (revolute / continuous / prismatic) in
//    depth-first order over the kinematic tree with children visited in URDF file order; for the
//    shipped FR3 + Allegro file that is fr3_joint1..7 then joint_0.0..joint_15.0 (the Allegro driver
//    order: index, middle, ring, thumb). joint_names() is authoritative.
//  - RobotMode::ArmHand: q = the URDF joints; the world frame is the URDF root frame (fr3_link0 at the
//    origin for the FR3 file; palm_link at the origin for the hand-only file, 16 DoF).
//  - RobotMode::FreeHand: only the subtree below config.hand_root ("palm_link") is kept; q = (t, r,
//    hand joints) with 6 + 16 = 22 values. The palm pose in the world is
//        R_palm = Exp(r) * R0,   p_palm = p0 + t
//    where (R0, p0) is the settable nominal palm pose (set_nominal_palm_pose, default identity) and
//    Exp is the SO(3) exponential of the rotation vector r (world frame, left perturbation). The
//    Jacobians use the exact left Jacobian of SO(3) (omega = J_l(r) r_dot), so they are exact
//    everywhere and regular for |r| < 2 pi (no Euler-angle gimbal lock near the nominal pose).
//    Bounds: t in [-2, 2] m per axis, r in [-pi, pi] per axis.
//  - Collision shapes live in their link's frame. Box: size = full extents. Sphere: size(0) = radius.
//    Cylinder / capsule: size(0) = radius, size(1) = length of the axis segment (capsule: without the
//    caps), axis = local z of the shape pose, centred at the shape origin.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace pong::grasp {

enum class RobotMode { ArmHand, FreeHand };

enum class ShapeType { Box, Sphere, Cylinder, Capsule };
const char* shape_type_name(ShapeType type);

struct CollisionShape {
  ShapeType type = ShapeType::Sphere;
  int link = -1;                                    // index into RobotModel::links()
  Eigen::Isometry3d local = Eigen::Isometry3d::Identity();  // shape frame in the link frame
  Eigen::Vector3d size = Eigen::Vector3d::Zero();   // see the conventions above
  double margin = 0;                                // m, subtracted from every distance of this body
  bool fingertip = false;                           // a fingertip sphere (reported separately)
  bool hand = false;                                // belongs to the hand subtree
};

enum class JointType { Fixed, Revolute, Prismatic };

struct RobotLink {
  std::string name;
  int parent = -1;                 // link index; -1 for the root
  JointType joint_type = JointType::Fixed;  // of the joint from the parent
  std::string joint_name;          // empty for the root
  int joint = -1;                  // q index of that joint (-1 when fixed or root)
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  // joint origin in the parent link frame
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();           // unit, in the joint (child) frame
  std::vector<int> shapes;         // indices into RobotModel::shapes()
  double margin = 0;
  bool hand = false;
};

// Fields the URDF cannot carry. defaults() matches datasets/robots/fr3_allegro.json.
struct RobotConfig {
  std::vector<std::string> fingertip_links{"link_3.0_tip", "link_7.0_tip", "link_11.0_tip",
                                           "link_15.0_tip"};  // index, middle, ring, thumb
  double fingertip_radius = 0.012;
  double default_margin = 0.01;
  std::map<std::string, double> margins;  // per link name; links not listed get default_margin
  std::vector<std::pair<std::string, std::string>> excluded_pairs;  // self-collision pairs skipped
  std::vector<std::string> table_excluded_links;  // bodies not checked against the table (arm base)
  std::string hand_root = "palm_link";
  std::string camera_link = "camera_link";  // may be absent from the URDF (then camera_link() = -1)
  std::vector<double> home_arm;    // rad, one per arm joint (joints outside the hand subtree)
  std::vector<double> home_hand;   // rad, one per hand joint
  std::vector<double> preshape_hand;

  static RobotConfig defaults();
  // Reads the JSON schema of datasets/robots/fr3_allegro.json; missing fields keep defaults().
  static RobotConfig from_file(const std::filesystem::path& path);
};

class RobotModel {
 public:
  // Throws pong::IoError (unreadable file) or pong::InputError naming the file and the field at fault:
  // URDF parse failure, missing fingertip link, a config link not in the URDF, inverted or missing joint
  // limits, non-finite origins / axes / sizes, unsupported joint types (floating, planar), mimic joints.
  static RobotModel load(const std::filesystem::path& urdf_path, const RobotConfig& config = RobotConfig::defaults(),
                         RobotMode mode = RobotMode::ArmHand);
  // Same, from URDF text; `name` is used in error messages.
  static RobotModel from_string(const std::string& urdf_xml, const std::string& name,
                                const RobotConfig& config = RobotConfig::defaults(),
                                RobotMode mode = RobotMode::ArmHand);

  RobotMode mode() const { return mode_; }
  const std::string& name() const { return name_; }
  int dof() const { return static_cast<int>(lower_.size()); }
  int free_dof() const { return mode_ == RobotMode::FreeHand ? 6 : 0; }  // q index of the first joint
  int num_joints() const { return static_cast<int>(joint_names_.size()); }
  // Actuated URDF joints in configuration order (q[free_dof() + k] is joint k).
  const std::vector<std::string>& joint_names() const { return joint_names_; }
  int joint_index(const std::string& name) const;  // q index; throws InputError if unknown
  // Per q entry (dof() long). FreeHand: the 6 palm entries have the bounds documented above, velocity
  // and effort +inf.
  const Eigen::VectorXd& lower() const { return lower_; }
  const Eigen::VectorXd& upper() const { return upper_; }
  const Eigen::VectorXd& velocity() const { return velocity_; }
  const Eigen::VectorXd& effort() const { return effort_; }
  std::vector<bool> hand_joints() const;  // per q entry: true for hand joints

  // Links in topological order (parent before child); index 0 is the root.
  const std::vector<RobotLink>& links() const { return links_; }
  int link_index(const std::string& name) const;  // throws InputError if unknown
  int find_link(const std::string& name) const;   // -1 if unknown
  const std::vector<CollisionShape>& shapes() const { return shapes_; }

  int num_fingertips() const { return static_cast<int>(fingertips_.size()); }
  const std::vector<int>& fingertip_links() const { return fingertips_; }  // link indices
  const std::vector<int>& fingertip_shapes() const { return fingertip_shapes_; }  // the tip spheres
  double fingertip_radius() const { return fingertip_radius_; }
  int hand_root() const { return hand_root_; }
  int camera_link() const { return camera_link_; }

  // Shape pairs (a < b) checked for self-collision: hand-hand and hand-arm, excluding shapes on the same
  // link, on links joined by a joint (or by a chain of fixed joints), fingertip spheres against their
  // own distal link, and config.excluded_pairs.
  const std::vector<std::pair<int, int>>& self_pairs() const { return self_pairs_; }
  bool table_checked(int shape) const { return table_checked_[shape]; }

  // Home pose and sampling preshape as q vectors (dof() long; FreeHand: palm entries 0 = nominal).
  Eigen::VectorXd home() const;
  Eigen::VectorXd preshape() const;  // arm entries at home
  Eigen::VectorXd clamp(const Eigen::VectorXd& q) const;  // into [lower, upper]

  // FreeHand only: the palm pose at t = r = 0 (default identity).
  void set_nominal_palm_pose(const Eigen::Isometry3d& pose);
  const Eigen::Isometry3d& nominal_palm_pose() const { return nominal_palm_; }

  const RobotConfig& config() const { return config_; }

 private:
  RobotModel() = default;
  RobotMode mode_ = RobotMode::ArmHand;
  std::string name_;
  RobotConfig config_;
  std::vector<std::string> joint_names_;
  Eigen::VectorXd lower_, upper_, velocity_, effort_;
  std::vector<RobotLink> links_;
  std::vector<CollisionShape> shapes_;
  std::vector<int> fingertips_, fingertip_shapes_;
  double fingertip_radius_ = 0;
  int hand_root_ = -1, camera_link_ = -1;
  std::vector<std::pair<int, int>> self_pairs_;
  std::vector<bool> table_checked_;
  Eigen::Isometry3d nominal_palm_ = Eigen::Isometry3d::Identity();
  std::vector<double> hand_home_, arm_home_, hand_preshape_;

  friend class RobotModelBuilder;
};

// The shipped files, resolved relative to the source tree (PONG_ROBOT_DIR compile definition) or the
// PONG_ROBOT_DIR environment variable when set.
std::filesystem::path default_robot_dir();
std::filesystem::path default_urdf();        // fr3_allegro.urdf
std::filesystem::path default_hand_urdf();   // allegro_right.urdf
std::filesystem::path default_robot_config();  // fr3_allegro.json

}  // namespace pong::grasp
