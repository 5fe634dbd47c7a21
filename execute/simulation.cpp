#include "execute/simulation.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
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

void PickupOptions::check() const {
  require_nonneg(squeeze_depth_m, "squeeze_depth_m");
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
  return {{"squeeze_depth_m", squeeze_depth_m},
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
          {"stop_on_failure", stop_on_failure},
          {"seed", seed},
          {"model", model.to_json()}};
}

PickupOptions PickupOptions::from_json(const Json& j, PickupOptions o) {
  if (!j.is_object()) throw InputError("pickup options: expected a JSON object");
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
  num("squeeze_depth_m", o.squeeze_depth_m);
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
  if (j.contains("seed")) {
    if (!j["seed"].is_number_unsigned()) throw InputError("pickup option seed: expected a non-negative integer");
    o.seed = j["seed"].get<uint64_t>();
  }
  if (j.contains("model")) {
    const Json& m = j["model"];
    if (!m.is_object()) throw InputError("pickup option model: expected an object");
    auto mnum = [&](const char* k, double& v) {
      if (!m.contains(k)) return;
      if (!m[k].is_number()) throw InputError(std::string("pickup option model.") + k + ": expected a number");
      v = m[k].get<double>();
    };
    mnum("timestep_s", o.model.timestep_s);
    mnum("friction", o.model.friction);
    mnum("kp_hand", o.model.kp_hand);
    mnum("extra_damping", o.model.extra_damping);
    mnum("armature", o.model.armature);
    mnum("weld_timeconst_s", o.model.weld_timeconst_s);
    mnum("solref_timeconst_s", o.model.solref_timeconst_s);
    mnum("impratio", o.model.impratio);
    if (m.contains("multiccd")) o.model.multiccd = m["multiccd"].get<bool>();
    if (m.contains("table_plane")) {
      if (!m["table_plane"].is_boolean()) throw InputError("pickup option model.table_plane: expected true or false");
      o.model.table_plane = m["table_plane"].get<bool>();
    }
    if (m.contains("max_piece_vertices")) {
      if (!m["max_piece_vertices"].is_number_integer()) throw InputError("pickup option model.max_piece_vertices: expected an integer");
      o.model.max_piece_vertices = m["max_piece_vertices"].get<int>();
    }
    mnum("piece_tolerance_m", o.model.piece_tolerance_m);
  }
  o.check();
  return o;
}

// ---- PickupResult -------------------------------------------------------------------------------------------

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
  return {{"success", success},
          {"reason", success ? Json(nullptr) : Json(reason)},
          {"detail", detail},
          {"failure_time_s", std::isfinite(failure_time_s) ? Json(failure_time_s) : Json(nullptr)},
          {"hand_object_contacts_at_lift", hand_object_contacts_at_lift},
          {"max_rigid_carry_position_error_m", max_position_error_m},
          {"max_rigid_carry_angle_error_deg", max_angle_error_deg},
          {"max_penetration_m", max_penetration_m},
          {"simulated_s", simulated_s},
          {"object_trajectory", traj},
          {"frames", fr}};
}

// ---- the simulation -----------------------------------------------------------------------------------------

std::string pickup_mjcf(const PickupScene& scene, const PickupOptions& options) {
  SimScene s;
  s.hand = scene.hand;
  s.urdf = scene.urdf;
  s.palm_world = scene.palm_world;
  s.q_hand = scene.q_hand_star;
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
  if (!scene.hand) throw InputError("simulation: no hand model");
  const grasp::RobotModel& hand = *scene.hand;
  const int nj = hand.num_joints();
  if (scene.q_hand_new.size() != nj || !scene.q_hand_new.allFinite())
    throw InputError("simulation: q_new has the wrong size or non-finite values");
  const auto model = load_model(pickup_mjcf(scene, o));
  mjModel* m = model.get();
  std::unique_ptr<mjData, MjDataDeleter> data(mj_makeData(m));
  mjData* d = data.get();

  const int object_body = mj_name2id(m, mjOBJ_BODY, "object");
  const int palm_body = mj_name2id(m, mjOBJ_BODY, hand.links()[0].name.c_str());
  const int wrist_body = mj_name2id(m, mjOBJ_BODY, "wrist_target");
  const int mocap = m->body_mocapid[wrist_body];
  if (object_body < 0 || palm_body < 0 || mocap < 0) throw NumericalError("simulation: generated model lacks its bodies");
  // Hand bodies: the palm and its descendants (body_parentid precedes children in MuJoCo's order).
  std::vector<bool> is_hand(m->nbody, false);
  for (int b = 0; b < m->nbody; ++b) is_hand[b] = b == palm_body || (b > 0 && is_hand[m->body_parentid[b]]);
  // Initial hand joints and set-points (eq. 15: ctrl = q_new).
  for (int k = 0; k < nj; ++k) {
    const std::string& jn = hand.joint_names()[k];
    const int jid = mj_name2id(m, mjOBJ_JOINT, jn.c_str());
    const int aid = mj_name2id(m, mjOBJ_ACTUATOR, ("act_" + jn).c_str());
    if (jid < 0 || aid < 0) throw NumericalError("simulation: generated model lacks joint " + jn);
    d->qpos[m->jnt_qposadr[jid]] = scene.q_hand_star[k];
    d->ctrl[aid] = scene.q_hand_new[k];
  }
  // Gravity compensation of the hand: +m g at every hand body's centre of mass (xfrc_applied acts at the COM).
  for (int b = 0; b < m->nbody; ++b)
    if (is_hand[b])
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
  set_mocap(0);
  mj_forward(m, d);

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

  PickupResult res;
  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = thread_cpu_s();
  const double dt = m->opt.timestep;
  const long steps = std::lround(o.total_duration_s() / dt);
  const long lift_step = std::lround(o.squeeze_duration_s / dt);
  const long record_every = std::max(1L, std::lround(1.0 / (o.record_rate_hz * dt)));
  Eigen::Isometry3d carry = Eigen::Isometry3d::Identity();  // T_obj(t_lift) relative to W(t_lift)
  double pos_err = 0, ang_err = 0;
  auto fail = [&](const std::string& reason, const std::string& detail) {
    if (!res.reason.empty()) return;
    res.reason = reason;
    res.detail = detail;
    res.failure_time_s = d->time;
  };
  auto record = [&]() {
    const Eigen::Isometry3d T = body_pose(d, object_body);
    res.t_s.push_back(d->time);
    res.position_m.push_back(T.translation());
    const Eigen::AngleAxisd aa(T.linear());
    res.rotvec_rad.push_back(aa.angle() * aa.axis());
    res.position_error_m.push_back(pos_err);
    res.angle_error_deg.push_back(ang_err);
    res.hand_contacts.push_back(hand_object_contacts());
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
    set_mocap(step * dt);  // the target at the end of this step
    mj_step(m, d);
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
      carry = path.pose(d->time).inverse() * body_pose(d, object_body);
      res.hand_object_contacts_at_lift = hand_object_contacts();
    }
    if (step >= lift_step) {
      // FRoGGeR's test against the rigid carry along the commanded wrist path.
      const Eigen::Isometry3d pred = path.pose(d->time) * carry;
      const Eigen::Isometry3d T = body_pose(d, object_body);
      pos_err = (T.translation() - pred.translation()).norm();
      ang_err = rotation_angle_deg(pred.linear().transpose() * T.linear());
      res.max_position_error_m = std::max(res.max_position_error_m, pos_err);
      res.max_angle_error_deg = std::max(res.max_angle_error_deg, ang_err);
      char buf[200];
      if (pos_err >= o.fail_position_m) {
        std::snprintf(buf, sizeof buf, "object %.1f cm from the rigid carry (bound %.1f cm); %d hand-object contacts at lift",
                      100 * pos_err, 100 * o.fail_position_m, res.hand_object_contacts_at_lift);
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
  }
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

PreparedGrasp prepare_grasp(const GraspsFile& file, const GraspRecord& g, std::vector<TriangleMesh> pieces,
                            double object_mass_kg, double squeeze_depth_m, std::unique_ptr<grasp::RobotModel>& hand_model) {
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
  hand_model = std::make_unique<grasp::RobotModel>(
      grasp::RobotModel::load(file.urdf, grasp::RobotConfig::from_file(file.config), grasp::RobotMode::FreeHand));
  const grasp::RobotModel& hand = *hand_model;
  // Hand joints by name from the planned configuration.
  Eigen::VectorXd qh(hand.num_joints());
  for (int k = 0; k < hand.num_joints(); ++k) qh[k] = g.q[planned.joint_index(hand.joint_names()[k])];
  Eigen::VectorXd q_free(hand.dof());
  q_free.head<6>() = grasp::free_palm_coordinates(hand, palm);
  q_free.tail(hand.num_joints()) = qh;
  PreparedGrasp p;
  p.squeeze = squeeze_targets(hand, q_free, g.contacts, file.T_world_object, squeeze_depth_m);
  p.scene.hand = &hand;
  p.scene.urdf = file.urdf;
  p.scene.palm_world = palm;
  p.scene.q_hand_star = qh;
  p.scene.q_hand_new = p.squeeze.ik.q.tail(hand.num_joints());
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
