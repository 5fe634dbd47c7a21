// The paper's execution protocol (Sec. IV-C) in MuJoCo 2.2.2: squeeze (eqs. 14-15) and a "shaky pickup",
// scored by FRoGGeR's success test.
//
// Protocol (times from the start of the simulation; every number is an option, defaults below):
//  1. t = 0: the hand at the grasp q*, the object resting on the table; the hand's P-control set-points
//     jump to q_new (eq. 14 targets 1 cm into the surface reached by fingertip IK, squeeze.h); eq. 15.
//  2. t in [0, t_lift): the squeeze settles (t_lift = squeeze_duration_s = 0.5 s).
//  3. Lift: the commanded wrist (palm) path rises lift_height_m (0.2 m) along world +z in lift_duration_s
//     (1.0 s) with a smooth (cosine) speed profile, then holds for hold_duration_s (1.5 s).
//  4. Shaky pickup (perturb = true): from t_lift + perturb_delay_s (0.25 s, FRoGGeR's timing) the wrist path
//     gets A sin(2 pi f_k (t - t_p) + phi_k) on each world axis k, A = 0.03 m (the paper's 3 cm amplitude),
//     f = (2.5, 2.0, 1.5) Hz (FRoGGeR's 5:4:3 ratio; peak acceleration A (2 pi f)^2 = 7.4 m/s^2 on x), phases
//     phi from the seed (random_phase) or 0, faded in by a smoothstep envelope over perturb_ramp_s (0.25 s)
//     so that the wrist path stays C1. The design note (simulation.md) found >= 5 Hz drops even a good toy
//     grasp: the frequency is the knob; it is recorded in sim.json.
//  5. Success test (FRoGGeR): from t_lift on, at every step, the object pose is compared with where it would
//     be if rigidly attached to the COMMANDED wrist path since t_lift: T_pred(t) = W(t) W(t_lift)^-1 T_obj(t_lift).
//     Failure when the position differs by >= fail_position_m (7.5 cm) or the orientation by >= fail_angle_deg
//     (30 deg). Also failures: a non-finite state or MuJoCo's bad-acceleration reset ("nan_state"), and any
//     contact penetrating deeper than penetration_bound_m ("penetration").
// Robot (PickupOptions::robot): "arm_hand" simulates the FR3 + Allegro (mjcf.h): the arm joints are Franka
// joint-impedance position servos whose targets come from the commanded wrist path by differential IK at every
// control step (1 ms): q_d(t) from Gauss-Newton steps on the palm pose error started at q_d(t - dt) (6 x 7 damped
// least squares, the project's Kinematics), qd_d = J^+ V(t), qdd_d by differencing qd_d; the actuators get
// ctrl = q_d + (kd / kp) qd_d (so that kp (ctrl - q) - kd qd = kp (q_d - q) + kd (qd_d - qd)) and the arm dofs
// get the inertial feed-forward M(q) qdd_d (qfrc_applied); gravity is compensated on every robot body. "hand"
// simulates the hand only on a free palm welded to a mocap body on the commanded path. "auto" = arm_hand for
// arm_hand grasp files, hand for free_hand ones. Both modes record the wrist tracking error (simulated palm vs
// the commanded path) and the success test stays relative to the COMMANDED path.
// Grip diagnostics (sim.json "grip"): per record sample the normal force of each fingertip sphere on the
// object (mj_contactForce, N), the other hand-object contact force, the table's normal force and the robot's net
// contact force on the object (world; before the lift, its vertical part is how hard the squeeze presses the
// object into the table: the table normal force - m g), the fingertip centres' slip on the object
// (displacement in the object frame since t_lift), and per hand joint the largest actuator torque and the
// fraction of post-lift steps at its force limit.
// Determinism: MuJoCo is single-threaded and deterministic; the seed only sets the perturbation phases, so the
// same grasp + options + seed give bit-identical results.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "datasets/core/json_io.h"
#include "execute/grasp_input.h"
#include "execute/mjcf.h"
#include "execute/squeeze.h"

namespace pong::execute {

enum class SimRobot { Auto, Hand, ArmHand };
const char* sim_robot_name(SimRobot r);           // "auto", "hand", "arm_hand"
SimRobot parse_sim_robot(const std::string& name);  // InputError naming the value

struct PickupOptions {
  SimRobot robot = SimRobot::Auto;
  double squeeze_depth_m = 0.01;      // eq. 14
  // The squeeze's set-points (squeeze.h): `holding` (default, ours: fingertip forces that carry the weight with
  // the largest friction reserve at eq. 14's grip; measured on the sim5 ground truth, README Execute, "Session
  // 10": 53% / 37% -> 70% / 45% held unperturbed / perturbed), `uniform` (eq. 14 as the paper writes it: every
  // fingertip 1 cm along its normal) or `balanced` (per-finger depths whose net push has no downward part).
  SqueezeMode squeeze_mode = SqueezeMode::Holding;
  double squeeze_min_fraction = 0.25, squeeze_max_fraction = 2.0;  // balanced: depth bounds / squeeze_depth_m
  // holding: plan the grip to withstand this pickup's own peak hand accelerations too (holding_accel_box_m_s2;
  // the shake-robust LP of holding_forces.h), not only the weight at rest. Off by default: measured on the sim5
  // grasps (README Evaluation, "Session 11") it changed no success rate beyond +-2 of ~200 simulations.
  bool holding_robust = false;
  // holding: share of each hand joint's effort the plan may use (0: no limit; off by default, same measurement).
  double holding_torque_fraction = 0.0;
  double holding_grip_factor = 1.0;      // holding: the grip (a cap with torque limits) / eq. 14's total normal force
  SqueezeSpec squeeze_spec() const;
  // The box of hand accelerations (half-widths, world axes, m/s^2) the holding grip is planned for: the lift's
  // peak on z, plus when perturbed each axis's shake peak A (2 pi f_k)^2 (7.4, 4.7, 2.7 m/s^2 by default).
  Eigen::Vector3d holding_accel_box_m_s2() const;
  double squeeze_duration_s = 0.5;    // t_lift
  double lift_height_m = 0.2;
  double lift_duration_s = 1.0;
  double hold_duration_s = 1.5;
  bool perturb = false;
  double perturb_amplitude_m = 0.03;
  Eigen::Vector3d perturb_frequency_hz{2.5, 2.0, 1.5};
  double perturb_delay_s = 0.25;
  double perturb_ramp_s = 0.25;
  bool random_phase = true;
  double fail_position_m = 0.075;
  double fail_angle_deg = 30.0;
  double penetration_bound_m = 0.015;
  double record_rate_hz = 100.0;      // object trajectory samples in sim.json
  // Per record sample and fingertip, the contact detail of PickupResult::trace (sim.json "trace"): off by
  // default (it is ~20x the size of the rest); for diagnosing a release (README Execute, Session 8).
  bool record_trace = false;
  bool stop_on_failure = true;
  uint64_t seed = 0;
  SimModelOptions model;
  void check() const;   // InputError naming the option
  Json to_json() const;
  // Reads the fields present in `j` (keys as in to_json()), keeping the others; InputError naming the key.
  static PickupOptions from_json(const Json& j, PickupOptions base);
  static PickupOptions from_json(const Json& j) { return from_json(j, PickupOptions()); }
  double total_duration_s() const { return squeeze_duration_s + lift_duration_s + hold_duration_s; }
  // Peak vertical acceleration of the cosine lift profile, h pi^2 / (2 T^2) (m/s^2).
  double lift_peak_acceleration_m_s2() const;
};

// Offscreen frames of the simulation (render.cpp): PNGs at the given times (s), named frame_<ms>.png.
struct FrameRequest {
  std::vector<double> times_s;
  std::filesystem::path dir;
  int width = 640, height = 480;
};

struct PickupResult {
  std::string robot;           // what was simulated: "hand" or "arm_hand"
  bool success = false;
  std::string reason;          // "" on success; "object_position", "object_orientation", "nan_state", "penetration"
  std::string detail;          // one line for people
  double failure_time_s = std::numeric_limits<double>::quiet_NaN();
  int hand_object_contacts_at_lift = 0;
  double max_position_error_m = 0, max_angle_error_deg = 0, max_penetration_m = 0;
  double simulated_s = 0, wall_s = 0, cpu_s = 0;  // wall and this thread's CPU time of the stepping loop
  // Object trajectory (world frame), subsampled at record_rate_hz: time, position, rotation vector (rad),
  // rigid-carry errors (from t_lift on; 0 before), hand-object contact count.
  std::vector<double> t_s;
  std::vector<Eigen::Vector3d> position_m, rotvec_rad;
  std::vector<double> position_error_m, angle_error_deg;
  std::vector<int> hand_contacts;
  // Wrist tracking: the simulated palm against the commanded wrist path, every step from t = 0.
  double max_wrist_position_error_m = 0, max_wrist_angle_error_deg = 0, rms_wrist_position_error_m = 0;
  std::vector<double> wrist_position_error_m;       // per record sample
  // Arm + hand: per arm joint the peak motor torque kp (q_d - q) + kd (qd_d - qd) + feed-forward, and the URDF effort.
  std::vector<std::string> arm_joint_names;
  std::vector<double> max_arm_torque_Nm, arm_effort_Nm;
  // The first time the differential IK asked an arm joint to leave its URDF range (the commanded path leaves
  // the arm's reach there; MuJoCo's joint limit stops it and the hand lags the path), NaN if never.
  double arm_limit_time_s = std::numeric_limits<double>::quiet_NaN();
  std::string arm_limit_joint;
  // Grip diagnostics per record sample (fingertip order of the RobotModel config: index, middle, ring, thumb).
  std::vector<std::string> tip_names;
  std::vector<std::vector<double>> tip_normal_force_N;  // [sample][tip]
  std::vector<double> other_normal_force_N;             // palm / link contacts with the object
  std::vector<double> table_normal_force_N;             // table on the object
  std::vector<Eigen::Vector3d> hand_force_on_object_N;  // net contact force of the robot on the object (world)
  std::vector<std::vector<double>> tip_slip_m;          // [sample][tip], 0 before t_lift
  std::vector<std::string> hand_joint_names;
  std::vector<double> max_hand_torque_Nm, hand_torque_limit_Nm, hand_saturated_fraction;  // per hand joint, after t_lift
  // record_trace: per record sample (same times as t_s). Frames: world (z up); palm = the simulated palm
  // link's frame; object = the object body's frame (= the grasp file's object frame: pieces are placed
  // with T_world_object). Per fingertip (tip order above):
  struct Trace {
    std::vector<std::vector<Eigen::Vector3d>> tip_force_world_N;   // contact force of the tip ON the object
    std::vector<std::vector<double>> tip_friction_use;            // |f_t| / (mu f_n) of its strongest contact, 0 if none
    std::vector<std::vector<Eigen::Vector3d>> tip_contact_object_m;  // strongest contact's point (NaN if none)
    std::vector<std::vector<Eigen::Vector3d>> tip_normal_object;     // its normal, unit, into the object (NaN if none)
    std::vector<std::vector<int>> tip_piece;                         // its object piece index, -1 if none
    std::vector<std::vector<double>> tip_penetration_m;              // its depth (-mjContact::dist), 0 if none
    std::vector<std::vector<Eigen::Vector3d>> tip_in_palm_m;         // fingertip link origin in the palm frame
    std::vector<std::vector<Eigen::Vector3d>> tip_in_object_m;       // ... in the object frame
    std::vector<Eigen::Vector3d> object_in_palm_m, object_in_palm_rotvec_rad;  // T_palm^-1 T_object
    std::vector<double> wrist_angle_error_deg;                       // simulated palm vs the commanded path
    std::vector<std::vector<double>> hand_joint_error_rad;           // ctrl - q per hand joint (eq. 15: tau = kp x this)
    bool empty() const { return object_in_palm_m.empty(); }
    Json to_json() const;
  } trace;
  std::vector<std::filesystem::path> frames;
  // Where the time went (not in to_json(): not deterministic): per-step means of the contact count and the
  // constraint rows (these ARE deterministic), and MuJoCo's cumulative timers (mjData::timer, seconds) by
  // name, filled only when the caller installed a clock in mjcb_time (the benchmark's --profile).
  double mean_contacts = 0, mean_constraint_rows = 0, mean_solver_iterations = 0;
  std::vector<std::pair<std::string, double>> mujoco_timers_s;
  Json to_json() const;        // everything above except wall time and the profile
};

// Everything the simulation needs, in the simulation's own terms.
struct PickupScene {
  // FreeHand mode (nominal palm pose = identity): the hand only; ArmHand mode: the FR3 + hand.
  const grasp::RobotModel* hand = nullptr;
  std::filesystem::path urdf;
  Eigen::Isometry3d palm_world = Eigen::Isometry3d::Identity();
  Eigen::VectorXd q_hand_star, q_hand_new;  // hand joint values (joint_names() order, hand joints only)
  Eigen::VectorXd q_arm_star;               // ArmHand: the arm joints of the grasp (palm at palm_world)
  std::vector<TriangleMesh> pieces;
  Eigen::Isometry3d T_world_object = Eigen::Isometry3d::Identity();
  double object_mass_kg = 0.1;
};

// Runs the protocol above. Throws InputError for bad options / scene (via make_mjcf), NumericalError when
// MuJoCo rejects the generated model (its message). A simulation that goes wrong is a failed result, not an
// exception.
PickupResult simulate_pickup(const PickupScene& scene, const PickupOptions& options, const FrameRequest* frames = nullptr);

// The generated MJCF for a scene (what simulate_pickup loads), e.g. to save beside sim.json.
std::string pickup_mjcf(const PickupScene& scene, const PickupOptions& options);

// From a grasp file record to a PickupScene: checks fingertip_centres_world_m against FK (1 mm; InputError
// naming the grasp), computes q_new (eq. 14 + IK, on the hand joints), and loads the simulated model of the
// same robot: robot Hand (or Auto with a free_hand file) the FreeHand model with the grasp's palm pose (ArmHand
// file: FK of the arm joints); ArmHand (or Auto with an arm_hand file) the ArmHand model with the grasp's arm
// joints (InputError for a free_hand file: it has no arm configuration). `hand_model` receives the model and
// must outlive the scene.
// The holding squeeze's load (squeeze.h): spec with the object's mass and centre of mass (world) filled in when
// its mode is holding (unchanged otherwise). The centre is that of the grasp file's object.hulls (the pieces
// the grasp was planned with) when the folder exists, else of simulated_pieces; InputError when neither.
SqueezeSpec with_holding_load(SqueezeSpec spec, const GraspsFile& file, const std::vector<TriangleMesh>& simulated_pieces,
                              double object_mass_kg);

struct PreparedGrasp {
  PickupScene scene;
  SqueezeTargets squeeze;
};
PreparedGrasp prepare_grasp(const GraspsFile& file, const GraspRecord& grasp, std::vector<TriangleMesh> pieces,
                            double object_mass_kg, double squeeze_depth_m,
                            std::unique_ptr<grasp::RobotModel>& hand_model, SimRobot robot = SimRobot::Auto);
PreparedGrasp prepare_grasp(const GraspsFile& file, const GraspRecord& grasp, std::vector<TriangleMesh> pieces,
                            double object_mass_kg, const SqueezeSpec& squeeze,
                            std::unique_ptr<grasp::RobotModel>& hand_model, SimRobot robot = SimRobot::Auto);

}  // namespace pong::execute

namespace pong::execute {
// What MuJoCo compiled from an MJCF text (for tests and `pong execute mjcf`): joint names in model order
// (free joints included), body/geom/actuator counts, the object body's mass. NumericalError if it fails.
struct CompiledModelInfo {
  std::vector<std::string> joints, actuators;
  int nbody = 0, ngeom = 0, nq = 0, nv = 0;
  double object_mass_kg = 0;
};
CompiledModelInfo inspect_mjcf(const std::string& xml);
}  // namespace pong::execute
