#include "execute/simulation.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <set>
#include <ctime>

#include "datasets/core/error.h"
#include "datasets/core/random.h"
#include "execute/render_internal.h"
#include "grasp/kinematics.h"

namespace pong::execute {
namespace {

constexpr double kPi = std::numbers::pi;

// ---- options -------------------------------------------------------------------------------------------

void require_positive(double v, const char* name) {
  if (!(v > 0) || !std::isfinite(v)) throw InputError(std::string("pickup option ") + name + ": must be finite and > 0");
}
void require_nonneg(double v, const char* name) {
  if (!(v >= 0) || !std::isfinite(v)) throw InputError(std::string("pickup option ") + name + ": must be finite and >= 0");
}

// ---- the commanded wrist path ----------------------------------------------------------------------------

struct WristPath {
  Eigen::Isometry3d start;
  PickupOptions o;
  Eigen::Vector3d phase = Eigen::Vector3d::Zero();

  // Offset of the wrist from `start` at time t (world frame).
  Eigen::Vector3d offset(double t) const {
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    const double t_lift = o.squeeze_duration_s;
    if (t > t_lift) {
      const double u = std::min(1.0, (t - t_lift) / o.lift_duration_s);
      d.z() = o.lift_height_m * 0.5 * (1.0 - std::cos(kPi * u));  // cosine speed profile, zero end speeds
    }
    const double tp = t_lift + o.perturb_delay_s;
    if (o.perturb && t > tp) {
      const double v = o.perturb_ramp_s > 0 ? std::min(1.0, (t - tp) / o.perturb_ramp_s) : 1.0;
      const double env = v * v * (3.0 - 2.0 * v);  // smoothstep fade-in
      for (int k = 0; k < 3; ++k)
        d[k] += env * o.perturb_amplitude_m * std::sin(2.0 * kPi * o.perturb_frequency_hz[k] * (t - tp) + phase[k]);
    }
    return d;
  }
  Eigen::Isometry3d pose(double t) const {
    Eigen::Isometry3d w = start;
    w.translation() += offset(t);
    return w;
  }
  // d offset / dt by a central difference (the path is C1; h = 1 us keeps rounding below 1e-10 m/s).
  Eigen::Vector3d velocity(double t) const {
    constexpr double h = 1e-6;
    return (offset(t + h) - offset(t - h)) / (2 * h);
  }
};

// Arm + hand mode: the arm joint targets for the commanded wrist path (differential IK at every control
// step, see simulation.h) and the actuator / feed-forward commands.
class ArmServo {
 public:
  ArmServo(const grasp::RobotModel& model, const Eigen::VectorXd& q_full) : model_(model), kin_(model), q_(q_full) {
    const std::vector<bool> hand = model.hand_joints();
    for (int i = 0; i < model.dof(); ++i)
      if (!hand[i]) cols_.push_back(i);
    qd_prev_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(cols_.size()));
  }
  int size() const { return static_cast<int>(cols_.size()); }
  int q_index(int k) const { return cols_[k]; }
  // Targets at time t for the palm pose W and its linear velocity v (the path does not rotate). Gauss-Newton
  // from the previous target: 1-2 iterations per 1 ms step; minimum-norm steps, so the redundant (null-space)
  // motion stays where it is. Returns the largest palm pose residual (m + rad) of q_d.
  double update(const Eigen::Isometry3d& W, const Eigen::Vector3d& v, double dt) {
    double res = 0;
    for (int it = 0; it < 6; ++it) {
      res = error(W);
      if (res < 1e-11) break;
      step(e_);
    }
    Eigen::Matrix<double, 6, 1> V;
    V << v, Eigen::Vector3d::Zero();
    jacobian();
    Eigen::VectorXd qd = solve(V);
    qdd_ = have_prev_ ? Eigen::VectorXd((qd - qd_prev_) / dt) : Eigen::VectorXd::Zero(qd.size());
    qd_prev_ = qd;
    have_prev_ = true;
    return res;
  }
  double q_d(int k) const { return q_[cols_[k]]; }
  double qd_d(int k) const { return qd_prev_[k]; }
  double qdd_d(int k) const { return qdd_[k]; }

 private:
  double error(const Eigen::Isometry3d& W) {
    kin_.update(q_);
    const Eigen::Isometry3d& P = kin_.palm_pose();
    e_.head<3>() = W.translation() - P.translation();
    e_.tail<3>() = grasp::so3_log(W.linear() * P.linear().transpose());
    return e_.head<3>().norm() + e_.tail<3>().norm();
  }
  void jacobian() {  // at the last kin_.update
    const int palm = model_.hand_root();
    kin_.point_jacobian(palm, kin_.palm_pose().translation(), Jp_);
    kin_.angular_jacobian(palm, Jw_);
    J_.resize(6, size());
    for (int k = 0; k < size(); ++k) {
      J_.block<3, 1>(0, k) = Jp_.col(cols_[k]);
      J_.block<3, 1>(3, k) = Jw_.col(cols_[k]);
    }
  }
  Eigen::VectorXd solve(const Eigen::Matrix<double, 6, 1>& rhs) const {  // J^T (J J^T + lambda^2 I)^-1 rhs
    Eigen::Matrix<double, 6, 6> A = J_ * J_.transpose();
    A.diagonal().array() += 1e-10;
    return J_.transpose() * A.ldlt().solve(rhs);
  }
  void step(const Eigen::Matrix<double, 6, 1>& e) {
    jacobian();
    const Eigen::VectorXd dq = solve(e);
    for (int k = 0; k < size(); ++k) q_[cols_[k]] += dq[k];
  }
  const grasp::RobotModel& model_;
  grasp::Kinematics kin_;
  Eigen::VectorXd q_;
  std::vector<int> cols_;
  Eigen::Matrix<double, 6, 1> e_;
  Eigen::Matrix<double, 6, Eigen::Dynamic> J_;
  Eigen::Matrix3Xd Jp_, Jw_;
  Eigen::VectorXd qd_prev_, qdd_;
  bool have_prev_ = false;
};

// ---- MuJoCo helpers ---------------------------------------------------------------------------------------

struct MjModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct MjDataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
struct VfsDeleter {
  void operator()(mjVFS* v) const {
    mj_deleteVFS(v);
    delete v;
  }
};

std::unique_ptr<mjModel, MjModelDeleter> load_model(const std::string& xml) {
  // mjVFS is ~2 MB: heap-allocate (simulation.md).
  std::unique_ptr<mjVFS, VfsDeleter> vfs(new mjVFS);
  mj_defaultVFS(vfs.get());
  const char* name = "pong_pickup.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(xml.size())) != 0)
    throw ResourceError("simulation: MuJoCo VFS cannot hold the " + std::to_string(xml.size()) + "-byte model");
  const int i = mj_findFileVFS(vfs.get(), name);
  std::memcpy(vfs->filedata[i], xml.data(), xml.size());
  char err[1024] = "";
  mjModel* m = mj_loadXML(name, vfs.get(), err, sizeof err);
  if (!m) throw NumericalError(std::string("simulation: MuJoCo rejected the generated model: ") + err);
  return std::unique_ptr<mjModel, MjModelDeleter>(m);
}

Eigen::Isometry3d body_pose(const mjData* d, int b) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(d->xpos[3 * b], d->xpos[3 * b + 1], d->xpos[3 * b + 2]);
  const Eigen::Quaterniond q(d->xquat[4 * b], d->xquat[4 * b + 1], d->xquat[4 * b + 2], d->xquat[4 * b + 3]);
  T.linear() = q.normalized().toRotationMatrix();
  return T;
}

double rotation_angle_deg(const Eigen::Matrix3d& R) {
  const double c = std::clamp(0.5 * (R.trace() - 1.0), -1.0, 1.0);
  return std::acos(c) * 180.0 / kPi;
}

Json vec_json(const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); }

// CPU time of the calling thread (s): on the shared machine the per-core speed, unlike wall time.
double thread_cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

}  // namespace

// ---- PickupOptions ------------------------------------------------------------------------------------------

const char* sim_robot_name(SimRobot r) {
  switch (r) {
    case SimRobot::Auto: return "auto";
    case SimRobot::Hand: return "hand";
    case SimRobot::ArmHand: return "arm_hand";
  }
  return "auto";
}

SimRobot parse_sim_robot(const std::string& name) {
  if (name == "auto") return SimRobot::Auto;
  if (name == "hand") return SimRobot::Hand;
  if (name == "arm_hand") return SimRobot::ArmHand;
  throw InputError("pickup option robot: '" + name + "' is not auto, hand or arm_hand");
}

double PickupOptions::lift_peak_acceleration_m_s2() const {
  return lift_height_m * kPi * kPi / (2 * lift_duration_s * lift_duration_s);
}

SqueezeSpec PickupOptions::squeeze_spec() const {
  SqueezeSpec s;
  s.depth_m = squeeze_depth_m;
  s.mode = squeeze_mode;
  s.min_fraction = squeeze_min_fraction;
  s.max_fraction = squeeze_max_fraction;
  s.kp = model.kp_hand;
  s.mu = model.friction;
  if (holding_robust) s.accel_box_m_s2 = holding_accel_box_m_s2();
  s.torque_fraction = holding_torque_fraction;
  s.grip_factor = holding_grip_factor;
  return s;
}

Eigen::Vector3d PickupOptions::holding_accel_box_m_s2() const {
  Eigen::Vector3d box(0, 0, lift_peak_acceleration_m_s2());
  if (perturb)
    for (int k = 0; k < 3; ++k) box[k] += perturb_amplitude_m * std::pow(2 * kPi * perturb_frequency_hz[k], 2);
  return box;
}

void PickupOptions::check() const {
  require_nonneg(squeeze_depth_m, "squeeze_depth_m");
  if (!(squeeze_min_fraction >= 0 && squeeze_min_fraction <= 1))
    throw InputError("pickup option squeeze_min_fraction: must be in [0, 1]");
  if (!(holding_torque_fraction >= 0 && holding_torque_fraction <= 1))
    throw InputError("pickup option holding_torque_fraction: must be in [0, 1]");
  if (!(holding_grip_factor > 0) || !std::isfinite(holding_grip_factor))
    throw InputError("pickup option holding_grip_factor: must be finite and > 0");
  if (!(squeeze_max_fraction >= 1) || !std::isfinite(squeeze_max_fraction))
    throw InputError("pickup option squeeze_max_fraction: must be finite and >= 1");
  require_nonneg(squeeze_duration_s, "squeeze_duration_s");
  require_nonneg(lift_height_m, "lift_height_m");
  require_positive(lift_duration_s, "lift_duration_s");
  require_nonneg(hold_duration_s, "hold_duration_s");
  require_nonneg(perturb_amplitude_m, "perturb_amplitude_m");
  for (int k = 0; k < 3; ++k) require_nonneg(perturb_frequency_hz[k], "perturb_frequency_hz");
  require_nonneg(perturb_delay_s, "perturb_delay_s");
  require_nonneg(perturb_ramp_s, "perturb_ramp_s");
  require_positive(fail_position_m, "fail_position_m");
  require_positive(fail_angle_deg, "fail_angle_deg");
  require_positive(penetration_bound_m, "penetration_bound_m");
  require_positive(record_rate_hz, "record_rate_hz");
  model.check();
}

Json PickupOptions::to_json() const {
  return {{"robot", sim_robot_name(robot)},
          {"squeeze_depth_m", squeeze_depth_m},
          {"squeeze_mode", squeeze_mode_name(squeeze_mode)},
          {"squeeze_min_fraction", squeeze_min_fraction},
          {"squeeze_max_fraction", squeeze_max_fraction},
          {"holding_robust", holding_robust},
          {"holding_torque_fraction", holding_torque_fraction},
          {"holding_grip_factor", holding_grip_factor},
          {"squeeze_duration_s", squeeze_duration_s},
          {"lift_height_m", lift_height_m},
          {"lift_duration_s", lift_duration_s},
          {"hold_duration_s", hold_duration_s},
          {"perturb", perturb},
          {"perturb_amplitude_m", perturb_amplitude_m},
          {"perturb_frequency_hz", vec_json(perturb_frequency_hz)},
          {"perturb_delay_s", perturb_delay_s},
          {"perturb_ramp_s", perturb_ramp_s},
          {"random_phase", random_phase},
          {"fail_position_m", fail_position_m},
          {"fail_angle_deg", fail_angle_deg},
          {"penetration_bound_m", penetration_bound_m},
          {"record_rate_hz", record_rate_hz},
          {"record_trace", record_trace},
          {"stop_on_failure", stop_on_failure},
          {"seed", seed},
          {"model", model.to_json()}};
}

PickupOptions PickupOptions::from_json(const Json& j, PickupOptions o) {
  if (!j.is_object()) throw InputError("pickup options: expected a JSON object");
  // The keys are to_json's, so a sim.json's recorded "settings" can be given back as an input.
  const Json known = PickupOptions().to_json();
  for (const auto& [k, v] : j.items())
    if (!known.contains(k)) throw InputError("pickup option " + k + ": unknown field");
  auto num = [&](const char* k, double& v) {
    if (!j.contains(k)) return;
    if (!j[k].is_number()) throw InputError(std::string("pickup option ") + k + ": expected a number");
    v = j[k].get<double>();
  };
  auto flag = [&](const char* k, bool& v) {
    if (!j.contains(k)) return;
    if (!j[k].is_boolean()) throw InputError(std::string("pickup option ") + k + ": expected true or false");
    v = j[k].get<bool>();
  };
  if (j.contains("robot")) {
    if (!j["robot"].is_string()) throw InputError("pickup option robot: expected \"auto\", \"hand\" or \"arm_hand\"");
    o.robot = parse_sim_robot(j["robot"].get<std::string>());
  }
  num("squeeze_depth_m", o.squeeze_depth_m);
  if (j.contains("squeeze_mode")) {
    if (!j["squeeze_mode"].is_string()) throw InputError("pickup option squeeze_mode: expected \"uniform\", \"balanced\" or \"holding\"");
    try {
      o.squeeze_mode = parse_squeeze_mode(j["squeeze_mode"].get<std::string>());
    } catch (const InputError& e) {
      throw InputError(std::string("pickup option squeeze_mode: ") + e.what());
    }
  }
  num("squeeze_min_fraction", o.squeeze_min_fraction);
  num("squeeze_max_fraction", o.squeeze_max_fraction);
  flag("holding_robust", o.holding_robust);
  num("holding_torque_fraction", o.holding_torque_fraction);
  num("holding_grip_factor", o.holding_grip_factor);
  num("squeeze_duration_s", o.squeeze_duration_s);
  num("lift_height_m", o.lift_height_m);
  num("lift_duration_s", o.lift_duration_s);
  num("hold_duration_s", o.hold_duration_s);
  flag("perturb", o.perturb);
  num("perturb_amplitude_m", o.perturb_amplitude_m);
  if (j.contains("perturb_frequency_hz")) {
    const Json& f = j["perturb_frequency_hz"];
    if (!f.is_array() || f.size() != 3 || !f[0].is_number() || !f[1].is_number() || !f[2].is_number())
      throw InputError("pickup option perturb_frequency_hz: expected [fx, fy, fz]");
    o.perturb_frequency_hz = {f[0].get<double>(), f[1].get<double>(), f[2].get<double>()};
  }
  num("perturb_delay_s", o.perturb_delay_s);
  num("perturb_ramp_s", o.perturb_ramp_s);
  flag("random_phase", o.random_phase);
  num("fail_position_m", o.fail_position_m);
  num("fail_angle_deg", o.fail_angle_deg);
  num("penetration_bound_m", o.penetration_bound_m);
  num("record_rate_hz", o.record_rate_hz);
  flag("stop_on_failure", o.stop_on_failure);
  flag("record_trace", o.record_trace);
  if (j.contains("seed")) {
    if (!j["seed"].is_number_unsigned()) throw InputError("pickup option seed: expected a non-negative integer");
    o.seed = j["seed"].get<uint64_t>();
  }
  if (j.contains("model")) o.model = SimModelOptions::from_json(j["model"], o.model);
  o.check();
  return o;
}

// ---- PickupResult -------------------------------------------------------------------------------------------

namespace {
Json vec_or_null(const Eigen::Vector3d& v) { return v.allFinite() ? vec_json(v) : Json(nullptr); }
Json per_tip(const std::vector<std::vector<Eigen::Vector3d>>& x) {
  Json a = Json::array();
  for (const auto& s : x) {
    Json row = Json::array();
    for (const auto& v : s) row.push_back(vec_or_null(v));
    a.push_back(row);
  }
  return a;
}
Json per_sample(const std::vector<Eigen::Vector3d>& x) {
  Json a = Json::array();
  for (const auto& v : x) a.push_back(vec_json(v));
  return a;
}
}  // namespace

Json PickupResult::Trace::to_json() const {
  return {{"frames", "world z up; palm = the simulated palm link; object = the grasp file's object frame"},
          {"tip_force_world_N", per_tip(tip_force_world_N)},
          {"tip_friction_use", tip_friction_use},
          {"tip_contact_object_m", per_tip(tip_contact_object_m)},
          {"tip_normal_object", per_tip(tip_normal_object)},
          {"tip_piece", tip_piece},
          {"tip_penetration_m", tip_penetration_m},
          {"tip_in_palm_m", per_tip(tip_in_palm_m)},
          {"tip_in_object_m", per_tip(tip_in_object_m)},
          {"object_in_palm_m", per_sample(object_in_palm_m)},
          {"object_in_palm_rotvec_rad", per_sample(object_in_palm_rotvec_rad)},
          {"wrist_angle_error_deg", wrist_angle_error_deg},
          {"hand_joint_error_rad", hand_joint_error_rad}};
}

Json PickupResult::to_json() const {
  Json traj = {{"t_s", t_s}, {"position_m", Json::array()}, {"rotvec_rad", Json::array()},
               {"rigid_carry_position_error_m", position_error_m}, {"rigid_carry_angle_error_deg", angle_error_deg},
               {"hand_object_contacts", hand_contacts}};
  for (size_t i = 0; i < t_s.size(); ++i) {
    traj["position_m"].push_back(vec_json(position_m[i]));
    traj["rotvec_rad"].push_back(vec_json(rotvec_rad[i]));
  }
  Json fr = Json::array();
  for (const auto& f : frames) fr.push_back(f.filename().string());
  Json grip = {{"tips", tip_names},
               {"tip_normal_force_N", tip_normal_force_N},
               {"other_normal_force_N", other_normal_force_N},
               {"table_normal_force_N", table_normal_force_N},
               {"hand_force_on_object_N", Json::array()},
               {"tip_slip_m", tip_slip_m},
               {"hand_joints", hand_joint_names},
               {"max_hand_torque_Nm", max_hand_torque_Nm},
               {"hand_torque_limit_Nm", hand_torque_limit_Nm},
               {"hand_saturated_fraction_after_lift", hand_saturated_fraction}};
  return {{"robot", robot},
          {"success", success},
          {"reason", success ? Json(nullptr) : Json(reason)},
          {"detail", detail},
          {"failure_time_s", std::isfinite(failure_time_s) ? Json(failure_time_s) : Json(nullptr)},
          {"hand_object_contacts_at_lift", hand_object_contacts_at_lift},
          {"max_rigid_carry_position_error_m", max_position_error_m},
          {"max_rigid_carry_angle_error_deg", max_angle_error_deg},
          {"max_penetration_m", max_penetration_m},
          {"simulated_s", simulated_s},
          {"wrist_tracking",
           {{"max_position_error_m", max_wrist_position_error_m},
            {"max_angle_error_deg", max_wrist_angle_error_deg},
            {"rms_position_error_m", rms_wrist_position_error_m},
            {"position_error_m", wrist_position_error_m}}},
          {"arm",
           {{"joints", arm_joint_names}, {"max_torque_Nm", max_arm_torque_Nm}, {"effort_Nm", arm_effort_Nm},
            {"target_outside_limits_time_s", std::isfinite(arm_limit_time_s) ? Json(arm_limit_time_s) : Json(nullptr)},
            {"target_outside_limits_joint", arm_limit_joint.empty() ? Json(nullptr) : Json(arm_limit_joint)}}},
          {"object_trajectory", traj},
          {"grip", [&] {
             for (const auto& f : hand_force_on_object_N) grip["hand_force_on_object_N"].push_back(vec_json(f));
             return grip;
           }()},
          {"frames", fr},
          {"trace", trace.empty() ? Json(nullptr) : trace.to_json()}};
}

// ---- the simulation -----------------------------------------------------------------------------------------

std::string pickup_mjcf(const PickupScene& scene, const PickupOptions& options) {
  SimScene s;
  s.hand = scene.hand;
  s.urdf = scene.urdf;
  s.palm_world = scene.palm_world;
  s.q_hand = scene.q_hand_star;
  s.q_arm = scene.q_arm_star;
  s.pieces = scene.pieces;
  s.T_world_object = scene.T_world_object;
  s.object_mass_kg = scene.object_mass_kg;
  // The table top is where the object rests: its lowest piece vertex in the world.
  double zmin = std::numeric_limits<double>::infinity();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(zmin), hi = -lo;
  for (const TriangleMesh& p : scene.pieces)
    for (Eigen::Index v = 0; v < p.num_vertices(); ++v) {
      const Eigen::Vector3d w = scene.T_world_object * Eigen::Vector3d(p.vertices.row(v).transpose());
      lo = lo.cwiseMin(w);
      hi = hi.cwiseMax(w);
    }
  s.table_top_z = lo.z();
  s.table_centre_xy = 0.5 * (lo + hi).head<2>();
  return make_mjcf(s, options.model);
}

PickupResult simulate_pickup(const PickupScene& scene, const PickupOptions& o, const FrameRequest* frames) {
  o.check();
  if (!scene.hand) throw InputError("simulation: no robot model");
  const grasp::RobotModel& robot = *scene.hand;
  const bool arm = robot.mode() == grasp::RobotMode::ArmHand;
  const std::vector<bool> is_hand_q = robot.hand_joints();
  int n_hand = 0;
  for (int k = 0; k < robot.num_joints(); ++k) n_hand += is_hand_q[robot.free_dof() + k] ? 1 : 0;
  if (scene.q_hand_new.size() != n_hand || !scene.q_hand_new.allFinite())
    throw InputError("simulation: q_new has the wrong size or non-finite values");
  const auto model = load_model(pickup_mjcf(scene, o));
  mjModel* m = model.get();
  std::unique_ptr<mjData, MjDataDeleter> data(mj_makeData(m));
  mjData* d = data.get();

  const int object_body = mj_name2id(m, mjOBJ_BODY, "object");
  const int palm_body = mj_name2id(m, mjOBJ_BODY, robot.links()[robot.hand_root()].name.c_str());
  const int root_body = mj_name2id(m, mjOBJ_BODY, robot.links()[0].name.c_str());
  const int wrist_body = arm ? -1 : mj_name2id(m, mjOBJ_BODY, "wrist_target");
  const int mocap = arm ? -1 : (wrist_body >= 0 ? m->body_mocapid[wrist_body] : -1);
  if (object_body < 0 || palm_body < 0 || root_body < 0 || (!arm && mocap < 0))
    throw NumericalError("simulation: generated model lacks its bodies");
  // Robot bodies: the root link and its descendants (body_parentid precedes children in MuJoCo's order);
  // hand bodies: the palm and its descendants.
  std::vector<bool> is_robot(m->nbody, false), is_hand(m->nbody, false);
  for (int b = 0; b < m->nbody; ++b) {
    is_robot[b] = b == root_body || (b > 0 && is_robot[m->body_parentid[b]]);
    is_hand[b] = b == palm_body || (b > 0 && is_hand[m->body_parentid[b]]);
  }
  // Initial joints and set-points (eq. 15: hand ctrl = q_new; arm: the grasp's joints until the servo runs).
  struct Servoed {
    int qadr, dof, act;
    double kp, kd;
  };
  std::vector<Servoed> arm_joints;
  PickupResult res;
  res.robot = arm ? "arm_hand" : "hand";
  std::vector<int> hand_acts;
  for (int k = 0, h = 0, a = 0; k < robot.num_joints(); ++k) {
    const std::string& jn = robot.joint_names()[k];
    const int jid = mj_name2id(m, mjOBJ_JOINT, jn.c_str());
    const int aid = mj_name2id(m, mjOBJ_ACTUATOR, ("act_" + jn).c_str());
    if (jid < 0 || aid < 0) throw NumericalError("simulation: generated model lacks joint " + jn);
    if (is_hand_q[robot.free_dof() + k]) {
      d->qpos[m->jnt_qposadr[jid]] = scene.q_hand_star[h];
      d->ctrl[aid] = scene.q_hand_new[h];
      hand_acts.push_back(aid);
      res.hand_joint_names.push_back(jn);
      res.hand_torque_limit_Nm.push_back(m->actuator_forcelimited[aid] ? m->actuator_forcerange[2 * aid + 1] : 0.0);
      ++h;
    } else {
      d->qpos[m->jnt_qposadr[jid]] = scene.q_arm_star[a];
      d->ctrl[aid] = scene.q_arm_star[a];
      arm_joints.push_back({m->jnt_qposadr[jid], m->jnt_dofadr[jid], aid, m->actuator_gainprm[aid * mjNGAIN], m->dof_damping[m->jnt_dofadr[jid]]});
      res.arm_joint_names.push_back(jn);
      res.arm_effort_Nm.push_back(robot.effort()[robot.free_dof() + k]);
      res.max_arm_torque_Nm.push_back(0.0);
      ++a;
    }
  }
  // Gravity compensation of the robot: +m g at every robot body's centre of mass (xfrc_applied acts at the COM).
  for (int b = 0; b < m->nbody; ++b)
    if (is_robot[b] && m->body_weldid[b] != 0)
      for (int k = 0; k < 3; ++k) d->xfrc_applied[6 * b + k] = -m->body_mass[b] * m->opt.gravity[k];

  WristPath path{scene.palm_world, o, Eigen::Vector3d::Zero()};
  if (o.perturb && o.random_phase) {
    Rng rng(o.seed);
    for (int k = 0; k < 3; ++k) path.phase[k] = 2.0 * kPi * rng.uniform();
  }
  auto set_mocap = [&](double t) {
    const Eigen::Isometry3d w = path.pose(t);
    const Eigen::Quaterniond q(w.linear());
    for (int k = 0; k < 3; ++k) d->mocap_pos[3 * mocap + k] = w.translation()[k];
    d->mocap_quat[4 * mocap] = q.w();
    d->mocap_quat[4 * mocap + 1] = q.x();
    d->mocap_quat[4 * mocap + 2] = q.y();
    d->mocap_quat[4 * mocap + 3] = q.z();
  };
  // Arm: the servo's full configuration (hand joints at q*: they do not move the palm).
  std::unique_ptr<ArmServo> servo;
  std::vector<mjtNum> qdd_vec, ff_vec;
  if (arm) {
    Eigen::VectorXd q_full(robot.dof());
    for (int k = 0, h = 0, a = 0; k < robot.num_joints(); ++k)
      q_full[k] = is_hand_q[k] ? scene.q_hand_star[h++] : scene.q_arm_star[a++];
    servo = std::make_unique<ArmServo>(robot, q_full);
    qdd_vec.assign(m->nv, 0.0);
    ff_vec.assign(m->nv, 0.0);
  }
  // Commands for the end of the step starting now (time t = the end of the step).
  auto command = [&](double t) {
    if (!arm) {
      set_mocap(t);
      return;
    }
    servo->update(path.pose(t), path.velocity(t), m->opt.timestep);
    for (int k = 0; k < servo->size(); ++k) {
      const Servoed& s = arm_joints[k];
      const int j = servo->q_index(k);
      if (!std::isfinite(res.arm_limit_time_s) && (servo->q_d(k) < robot.lower()[j] || servo->q_d(k) > robot.upper()[j])) {
        res.arm_limit_time_s = t;
        res.arm_limit_joint = robot.joint_names()[j];
      }
      // kp (ctrl - q) - kd qd = kp (q_d - q) + kd (qd_d - qd): the impedance around the moving target.
      d->ctrl[s.act] = servo->q_d(k) + (s.kp > 0 ? s.kd / s.kp : 0.0) * servo->qd_d(k);
      qdd_vec[s.dof] = servo->qdd_d(k);
    }
    // Inertial feed-forward M(q) qdd_d on the arm dofs (qM of the last forward pass).
    mj_mulM(m, d, ff_vec.data(), qdd_vec.data());
    for (const Servoed& s : arm_joints) d->qfrc_applied[s.dof] = ff_vec[s.dof];
  };
  if (arm) {
    // Start the servo at rest on the grasp: no feed-forward at t = 0.
    servo->update(path.pose(0), Eigen::Vector3d::Zero(), m->opt.timestep);
  } else {
    set_mocap(0);
  }
  mj_forward(m, d);

  // Fingertip bodies (the tip spheres' links), in config order.
  std::vector<int> tip_body;
  for (int l : robot.fingertip_links()) {
    tip_body.push_back(mj_name2id(m, mjOBJ_BODY, robot.links()[l].name.c_str()));
    res.tip_names.push_back(robot.links()[l].name);
    if (tip_body.back() < 0) throw NumericalError("simulation: generated model lacks fingertip body " + robot.links()[l].name);
  }
  const int ntips = static_cast<int>(tip_body.size());

  auto hand_object_contacts = [&]() {
    int n = 0;
    for (int c = 0; c < d->ncon; ++c) {
      const int b1 = m->geom_bodyid[d->contact[c].geom1], b2 = m->geom_bodyid[d->contact[c].geom2];
      if ((b1 == object_body && is_hand[b2]) || (b2 == object_body && is_hand[b1])) ++n;
    }
    return n;
  };

  std::unique_ptr<OffscreenRenderer> renderer;
  std::vector<double> frame_times;
  Eigen::Vector3d look = scene.T_world_object.translation();
  if (frames && !frames->times_s.empty()) {
    renderer = std::make_unique<OffscreenRenderer>(m, frames->width, frames->height);
    frame_times = frames->times_s;
    std::sort(frame_times.begin(), frame_times.end());
  }
  size_t next_frame = 0;

  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = thread_cpu_s();
  const double dt = m->opt.timestep;
  const long steps = std::lround(o.total_duration_s() / dt);
  const long lift_step = std::lround(o.squeeze_duration_s / dt);
  const long record_every = std::max(1L, std::lround(1.0 / (o.record_rate_hz * dt)));
  Eigen::Isometry3d carry = Eigen::Isometry3d::Identity();  // T_obj(t_lift) relative to W(t_lift)
  std::vector<Eigen::Vector3d> tip_at_lift(ntips, Eigen::Vector3d::Zero());  // tip centres, object frame
  bool lifted = false;
  double pos_err = 0, ang_err = 0, wrist_err = 0, wrist_sq = 0, wrist_ang = 0;
  // Object piece index of each geom (-1: not a piece), for the trace.
  std::vector<int> piece_of_geom(m->ngeom, -1);
  for (int g = 0; g < m->ngeom; ++g) {
    const char* gn = mj_id2name(m, mjOBJ_GEOM, g);
    if (gn && m->geom_bodyid[g] == object_body && std::strncmp(gn, "piece_", 6) == 0) piece_of_geom[g] = std::atoi(gn + 6);
  }
  std::vector<long> saturated(hand_acts.size(), 0);
  res.max_hand_torque_Nm.assign(hand_acts.size(), 0.0);
  long after_lift = 0;
  auto fail = [&](const std::string& reason, const std::string& detail) {
    if (!res.reason.empty()) return;
    res.reason = reason;
    res.detail = detail;
    res.failure_time_s = d->time;
  };
  auto record = [&]() {
    const Eigen::Isometry3d T = body_pose(d, object_body);
    const Eigen::Isometry3d T_inv = T.inverse();  // world -> object (the trace's object-frame fields)
    res.t_s.push_back(d->time);
    res.position_m.push_back(T.translation());
    const Eigen::AngleAxisd aa(T.linear());
    res.rotvec_rad.push_back(aa.angle() * aa.axis());
    res.position_error_m.push_back(pos_err);
    res.angle_error_deg.push_back(ang_err);
    res.hand_contacts.push_back(hand_object_contacts());
    res.wrist_position_error_m.push_back(wrist_err);
    // Normal forces on the object per fingertip and from the rest of the hand.
    std::vector<double> tips(ntips, 0.0);
    const Eigen::Vector3d nan3 = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    std::vector<Eigen::Vector3d> tip_force(ntips, Eigen::Vector3d::Zero()), tip_point(ntips, nan3), tip_normal(ntips, nan3);
    std::vector<double> tip_use(ntips, 0.0), tip_strongest(ntips, 0.0), tip_depth(ntips, 0.0);
    std::vector<int> tip_piece(ntips, -1);
    double other = 0, table = 0;
    Eigen::Vector3d on_object = Eigen::Vector3d::Zero();
    for (int c = 0; c < d->ncon; ++c) {
      const int b1 = m->geom_bodyid[d->contact[c].geom1], b2 = m->geom_bodyid[d->contact[c].geom2];
      const int rb = b1 == object_body ? b2 : (b2 == object_body ? b1 : -1);
      if (rb < 0) continue;
      mjtNum f[6];
      mj_contactForce(m, d, c, f);
      if (!is_robot[rb]) {  // the table (world body)
        table += f[0];
        continue;
      }
      // World force of the robot on the object: the contact frame's rows are the normal (geom1 -> geom2)
      // and the two tangents; the force acts on geom2 along +frame, on geom1 along -frame.
      const mjtNum* fr = d->contact[c].frame;
      Eigen::Vector3d w = Eigen::Vector3d::Zero();
      for (int k = 0; k < 3; ++k) w += f[k] * Eigen::Vector3d(fr[3 * k], fr[3 * k + 1], fr[3 * k + 2]);
      on_object += b2 == object_body ? w : Eigen::Vector3d(-w);
      const auto it = std::find(tip_body.begin(), tip_body.end(), rb);
      if (it != tip_body.end()) {
        const int k = static_cast<int>(it - tip_body.begin());
        tips[k] += f[0];
        if (o.record_trace) {
          tip_force[k] += b2 == object_body ? w : Eigen::Vector3d(-w);
          if (f[0] > tip_strongest[k]) {  // the strongest contact of this tip: its point, normal, piece
            const mjContact& con = d->contact[c];
            tip_strongest[k] = f[0];
            const double mu = con.friction[0];
            tip_use[k] = mu > 0 ? std::hypot(f[1], f[2]) / (mu * f[0]) : 0.0;
            const Eigen::Vector3d n(fr[0], fr[1], fr[2]);  // geom1 -> geom2
            tip_point[k] = T_inv * Eigen::Vector3d(con.pos[0], con.pos[1], con.pos[2]);
            tip_normal[k] = T_inv.linear() * (b2 == object_body ? n : Eigen::Vector3d(-n));  // into the object
            tip_piece[k] = piece_of_geom[b2 == object_body ? con.geom2 : con.geom1];
            tip_depth[k] = -con.dist;
          }
        }
      } else {
        other += f[0];
      }
    }
    res.tip_normal_force_N.push_back(tips);
    res.other_normal_force_N.push_back(other);
    res.table_normal_force_N.push_back(table);
    res.hand_force_on_object_N.push_back(on_object);
    std::vector<double> slip(ntips, 0.0);
    if (lifted)
      for (int f = 0; f < ntips; ++f) {
        const Eigen::Vector3d x = T.inverse() * Eigen::Vector3d(d->xpos[3 * tip_body[f]], d->xpos[3 * tip_body[f] + 1], d->xpos[3 * tip_body[f] + 2]);
        slip[f] = (x - tip_at_lift[f]).norm();
      }
    res.tip_slip_m.push_back(slip);
    if (o.record_trace) {
      PickupResult::Trace& tr = res.trace;
      const Eigen::Isometry3d P_inv = body_pose(d, palm_body).inverse();  // world -> palm
      std::vector<Eigen::Vector3d> in_palm(ntips), in_object(ntips);
      for (int f = 0; f < ntips; ++f) {
        const Eigen::Vector3d x(d->xpos[3 * tip_body[f]], d->xpos[3 * tip_body[f] + 1], d->xpos[3 * tip_body[f] + 2]);
        in_palm[f] = P_inv * x;
        in_object[f] = T_inv * x;
      }
      const Eigen::Isometry3d rel = P_inv * T;
      const Eigen::AngleAxisd rel_aa(rel.linear());
      std::vector<double> joint_err;
      for (int a : hand_acts) joint_err.push_back(d->ctrl[a] - d->qpos[m->jnt_qposadr[m->actuator_trnid[2 * a]]]);
      tr.tip_force_world_N.push_back(tip_force);
      tr.tip_friction_use.push_back(tip_use);
      tr.tip_contact_object_m.push_back(tip_point);
      tr.tip_normal_object.push_back(tip_normal);
      tr.tip_piece.push_back(tip_piece);
      tr.tip_penetration_m.push_back(tip_depth);
      tr.tip_in_palm_m.push_back(in_palm);
      tr.tip_in_object_m.push_back(in_object);
      tr.object_in_palm_m.push_back(rel.translation());
      tr.object_in_palm_rotvec_rad.push_back(rel_aa.angle() * rel_aa.axis());
      tr.wrist_angle_error_deg.push_back(wrist_ang);
      tr.hand_joint_error_rad.push_back(joint_err);
    }
  };
  auto render_due = [&]() {
    while (renderer && next_frame < frame_times.size() && d->time + 0.5 * dt >= frame_times[next_frame]) {
      char name[64];
      std::snprintf(name, sizeof name, "frame_%05ld_ms.png", std::lround(1000 * frame_times[next_frame]));
      const fs::path png = frames->dir / name;
      const Eigen::Vector3d at = 0.5 * (look + body_pose(d, palm_body).translation());
      renderer->render_png(m, d, at, 0.55, 135.0, -25.0, png);
      res.frames.push_back(png);
      ++next_frame;
    }
  };
  record();
  render_due();
  double sum_contacts = 0, sum_rows = 0, sum_iterations = 0;
  long stepped = 0;
  for (long step = 1; step <= steps; ++step) {
    command(step * dt);  // the targets at the end of this step
    mj_step(m, d);
    for (size_t k = 0; k < arm_joints.size(); ++k) {  // the motor torque: actuator + damping + feed-forward
      const Servoed& sj = arm_joints[k];
      const double tau = d->actuator_force[sj.act] - sj.kd * d->qvel[sj.dof] + d->qfrc_applied[sj.dof];
      res.max_arm_torque_Nm[k] = std::max(res.max_arm_torque_Nm[k], std::abs(tau));
    }
    ++stepped;
    sum_contacts += d->ncon;
    sum_rows += d->nefc;
    sum_iterations += d->solver_iter;
    // Blow-ups: MuJoCo resets the state on a bad acceleration and warns; a non-finite state may also remain.
    bool finite = true;
    for (int i = 0; i < m->nq && finite; ++i) finite = std::isfinite(d->qpos[i]);
    for (int i = 0; i < m->nv && finite; ++i) finite = std::isfinite(d->qvel[i]);
    if (!finite || d->warning[mjWARN_BADQACC].number > 0) {
      fail("nan_state", "non-finite simulation state (MuJoCo bad-acceleration reset) at t = " + std::to_string(d->time) + " s");
      break;
    }
    // Wrist tracking: the simulated palm against the commanded path.
    {
      const Eigen::Isometry3d P = body_pose(d, palm_body), W = path.pose(d->time);
      wrist_err = (P.translation() - W.translation()).norm();
      wrist_sq += wrist_err * wrist_err;
      res.max_wrist_position_error_m = std::max(res.max_wrist_position_error_m, wrist_err);
      wrist_ang = rotation_angle_deg(W.linear().transpose() * P.linear());
      res.max_wrist_angle_error_deg = std::max(res.max_wrist_angle_error_deg, wrist_ang);
    }
    double pen = 0;
    for (int c = 0; c < d->ncon; ++c) pen = std::max(pen, -d->contact[c].dist);
    res.max_penetration_m = std::max(res.max_penetration_m, pen);
    if (pen > o.penetration_bound_m) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "contact penetration %.1f mm exceeds the bound %.1f mm", 1e3 * pen, 1e3 * o.penetration_bound_m);
      fail("penetration", buf);
      if (o.stop_on_failure) break;
    }
    if (step == lift_step) {
      const Eigen::Isometry3d T = body_pose(d, object_body);
      carry = path.pose(d->time).inverse() * T;
      res.hand_object_contacts_at_lift = hand_object_contacts();
      for (int f = 0; f < ntips; ++f)
        tip_at_lift[f] = T.inverse() * Eigen::Vector3d(d->xpos[3 * tip_body[f]], d->xpos[3 * tip_body[f] + 1], d->xpos[3 * tip_body[f] + 2]);
      lifted = true;
    }
    if (step >= lift_step) {
      // Hand actuator torques: the largest, and how often each sits at its force limit.
      ++after_lift;
      for (size_t a = 0; a < hand_acts.size(); ++a) {
        const double f = std::abs(d->actuator_force[hand_acts[a]]);
        res.max_hand_torque_Nm[a] = std::max(res.max_hand_torque_Nm[a], f);
        if (res.hand_torque_limit_Nm[a] > 0 && f >= 0.999 * res.hand_torque_limit_Nm[a]) ++saturated[a];
      }
      // FRoGGeR's test against the rigid carry along the commanded wrist path.
      const Eigen::Isometry3d pred = path.pose(d->time) * carry;
      const Eigen::Isometry3d T = body_pose(d, object_body);
      pos_err = (T.translation() - pred.translation()).norm();
      ang_err = rotation_angle_deg(pred.linear().transpose() * T.linear());
      res.max_position_error_m = std::max(res.max_position_error_m, pos_err);
      res.max_angle_error_deg = std::max(res.max_angle_error_deg, ang_err);
      char buf[200];
      if (pos_err >= o.fail_position_m) {
        std::snprintf(buf, sizeof buf, "object %.1f cm from the rigid carry (bound %.1f cm); %d hand-object contacts at lift%s%s",
                      100 * pos_err, 100 * o.fail_position_m, res.hand_object_contacts_at_lift,
                      res.arm_limit_joint.empty() ? "" : "; the path left the range of ", res.arm_limit_joint.c_str());
        fail("object_position", buf);
      } else if (ang_err >= o.fail_angle_deg) {
        std::snprintf(buf, sizeof buf, "object rotated %.1f deg from the rigid carry (bound %.1f deg)", ang_err, o.fail_angle_deg);
        fail("object_orientation", buf);
      }
      if (!res.reason.empty() && o.stop_on_failure) {
        record();
        break;
      }
    }
    if (step % record_every == 0) record();
    render_due();
  }
  res.simulated_s = d->time;
  if (stepped > 0) {
    res.mean_contacts = sum_contacts / stepped;
    res.mean_constraint_rows = sum_rows / stepped;
    res.mean_solver_iterations = sum_iterations / stepped;
    res.rms_wrist_position_error_m = std::sqrt(wrist_sq / stepped);
  }
  for (size_t a = 0; a < hand_acts.size(); ++a)
    res.hand_saturated_fraction.push_back(after_lift > 0 ? static_cast<double>(saturated[a]) / after_lift : 0.0);
  if (mjcb_time) {
    static const char* const kTimerNames[mjNTIMER] = {
        "step", "forward", "inverse", "position", "velocity", "actuation", "acceleration", "constraint",
        "pos_kinematics", "pos_inertia", "pos_collision", "pos_make", "pos_project"};
    for (int i = 0; i < mjNTIMER; ++i) res.mujoco_timers_s.emplace_back(kTimerNames[i], d->timer[i].duration);
  }
  res.success = res.reason.empty();
  if (res.success) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "held: max %.2f cm / %.1f deg from the rigid carry", 100 * res.max_position_error_m,
                  res.max_angle_error_deg);
    res.detail = buf;
  }
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  res.cpu_s = thread_cpu_s() - cpu0;
  return res;
}

// ---- from a grasp file ------------------------------------------------------------------------------------

SqueezeSpec with_holding_load(SqueezeSpec spec, const GraspsFile& file, const std::vector<TriangleMesh>& simulated_pieces,
                              double object_mass_kg) {
  if (spec.mode != SqueezeMode::Holding) return spec;
  // The weight and where it acts, as the planner knows them: the centre of mass of the pieces the grasp was
  // planned with (the grasp file's object.hulls; a grasp planned on a reconstruction must not learn the true
  // object's centre from the simulated pieces), else of the simulated pieces. The mass is the stage's (given,
  // the dataset object's, or density x volume).
  spec.mass_kg = object_mass_kg;
  Eigen::Vector3d com;
  if (file.hulls && std::filesystem::exists(*file.hulls))
    com = pieces_centre_of_mass(load_convex_pieces(*file.hulls));
  else if (!simulated_pieces.empty())
    com = pieces_centre_of_mass(simulated_pieces);
  else
    throw InputError(file.path.string() + ": object.hulls: the holding squeeze needs the object's pieces for its centre of mass");
  spec.com_world = file.T_world_object * com;
  return spec;
}

PreparedGrasp prepare_grasp(const GraspsFile& file, const GraspRecord& g, std::vector<TriangleMesh> pieces,
                            double object_mass_kg, double squeeze_depth_m, std::unique_ptr<grasp::RobotModel>& hand_model,
                            SimRobot robot) {
  SqueezeSpec spec;
  spec.depth_m = squeeze_depth_m;
  return prepare_grasp(file, g, std::move(pieces), object_mass_kg, spec, hand_model, robot);
}

PreparedGrasp prepare_grasp(const GraspsFile& file, const GraspRecord& g, std::vector<TriangleMesh> pieces,
                            double object_mass_kg, const SqueezeSpec& squeeze_spec,
                            std::unique_ptr<grasp::RobotModel>& hand_model, SimRobot robot) {
  const std::string where = file.path.string() + ": grasps[rank " + std::to_string(g.rank) + "]";
  grasp::RobotModel planned = load_grasp_robot(file);
  grasp::Kinematics kin(planned);
  kin.update(g.q);
  // FreeHand files without robot.nominal_palm_pose: the palm coordinates are relative to a nominal pose the
  // file does not state. Candidates: identity, and the grasp stage's choice (the object position, see
  // grasp/synthesis_stage.cpp); the one whose FK gives the recorded fingertip centres is used.
  if (planned.mode() == grasp::RobotMode::FreeHand && !file.nominal_palm_pose && !g.tip_centres_world.empty()) {
    auto matches = [&]() {
      kin.update(g.q);
      for (int f = 0; f < planned.num_fingertips() && f < static_cast<int>(g.tip_centres_world.size()); ++f)
        if ((kin.fingertip_centre(f) - g.tip_centres_world[f]).norm() > 1e-3) return false;
      return true;
    };
    if (!matches()) {
      planned.set_nominal_palm_pose(Eigen::Isometry3d(Eigen::Translation3d(file.T_world_object.translation())));
      if (!matches()) planned.set_nominal_palm_pose(Eigen::Isometry3d::Identity());
    }
    kin.update(g.q);
  }
  const Eigen::Isometry3d palm = kin.palm_pose();
  // Cross-check the recorded fingertip centres (robot or nominal-palm mismatch shows here).
  if (!g.tip_centres_world.empty()) {
    if (static_cast<int>(g.tip_centres_world.size()) != planned.num_fingertips())
      throw InputError(where + ".fingertip_centres_world_m: expected " + std::to_string(planned.num_fingertips()) + " centres");
    for (int f = 0; f < planned.num_fingertips(); ++f) {
      const double e = (kin.fingertip_centre(f) - g.tip_centres_world[f]).norm();
      if (e > 1e-3)
        throw InputError(where + ".fingertip_centres_world_m[" + std::to_string(f) + "]: " + std::to_string(1e3 * e) +
                         " mm from the FK of q (another robot, or a different nominal palm pose?)");
    }
  }
  const bool arm = robot == SimRobot::ArmHand || (robot == SimRobot::Auto && planned.mode() == grasp::RobotMode::ArmHand);
  if (arm && planned.mode() != grasp::RobotMode::ArmHand)
    throw InputError(where + ": pickup option robot arm_hand: a free_hand grasp has no arm configuration (use robot hand)");
  // The squeeze (eq. 14 + IK) on the hand joints, with the FreeHand model at the grasp's palm pose.
  const grasp::RobotModel hand = grasp::RobotModel::load(file.urdf, grasp::RobotConfig::from_file(file.config), grasp::RobotMode::FreeHand);
  Eigen::VectorXd qh(hand.num_joints());
  for (int k = 0; k < hand.num_joints(); ++k) qh[k] = g.q[planned.joint_index(hand.joint_names()[k])];
  Eigen::VectorXd q_free(hand.dof());
  q_free.head<6>() = grasp::free_palm_coordinates(hand, palm);
  q_free.tail(hand.num_joints()) = qh;
  PreparedGrasp p;
  p.squeeze = squeeze_targets(hand, q_free, g.contacts, file.T_world_object,
                              with_holding_load(squeeze_spec, file, pieces, object_mass_kg));
  const Eigen::VectorXd qh_new = p.squeeze.ik.q.tail(hand.num_joints());
  // The simulated model: the same robot, hand only or arm + hand; its hand joints mapped by name.
  hand_model = std::make_unique<grasp::RobotModel>(
      arm ? std::move(planned)
          : grasp::RobotModel::load(file.urdf, grasp::RobotConfig::from_file(file.config), grasp::RobotMode::FreeHand));
  const grasp::RobotModel& sim = *hand_model;
  const std::vector<bool> is_hand_q = sim.hand_joints();
  std::vector<double> star, fresh, arm_q;
  for (int k = 0; k < sim.num_joints(); ++k) {
    const std::string& jn = sim.joint_names()[k];
    if (is_hand_q[sim.free_dof() + k]) {
      const int h = hand.joint_index(jn) - hand.free_dof();
      star.push_back(qh[h]);
      fresh.push_back(qh_new[h]);
    } else {
      arm_q.push_back(g.q[sim.joint_index(jn)]);
    }
  }
  p.scene.hand = &sim;
  p.scene.urdf = file.urdf;
  p.scene.palm_world = palm;
  p.scene.q_hand_star = Eigen::Map<const Eigen::VectorXd>(star.data(), static_cast<Eigen::Index>(star.size()));
  p.scene.q_hand_new = Eigen::Map<const Eigen::VectorXd>(fresh.data(), static_cast<Eigen::Index>(fresh.size()));
  p.scene.q_arm_star = Eigen::Map<const Eigen::VectorXd>(arm_q.data(), static_cast<Eigen::Index>(arm_q.size()));
  p.scene.pieces = std::move(pieces);
  p.scene.T_world_object = file.T_world_object;
  p.scene.object_mass_kg = object_mass_kg;
  return p;
}

}  // namespace pong::execute

namespace pong::execute {
CompiledModelInfo inspect_mjcf(const std::string& xml) {
  const auto model = load_model(xml);
  const mjModel* m = model.get();
  CompiledModelInfo info;
  for (int j = 0; j < m->njnt; ++j) info.joints.push_back(mj_id2name(m, mjOBJ_JOINT, j));
  for (int a = 0; a < m->nu; ++a) info.actuators.push_back(mj_id2name(m, mjOBJ_ACTUATOR, a));
  info.nbody = m->nbody;
  info.ngeom = m->ngeom;
  info.nq = m->nq;
  info.nv = m->nv;
  const int ob = mj_name2id(m, mjOBJ_BODY, "object");
  if (ob >= 0) info.object_mass_kg = m->body_mass[ob];
  return info;
}
}  // namespace pong::execute
