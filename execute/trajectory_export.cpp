#include "execute/trajectory_export.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "datasets/core/error.h"
#include "datasets/core/files.h"

namespace pong::execute {

std::string trajectory_csv(const grasp::RobotModel& model, const PickTrajectory& traj, const TrajectoryOptions& o) {
  std::ostringstream s;
  s << "# pong pick trajectory (home -> pre-grasp -> approach -> close -> squeeze -> lift)\n"
    << "# units: t in s; joint positions in rad\n"
    << "# joint order: RobotModel order = FR3 fr3_joint1..7, then Allegro joint_0.0..joint_15.0 (index, middle, ring, thumb)\n"
    << "# rate_hz: " << o.rate_hz << "; duration_s: " << traj.duration_s << "\n";
  s << "t";
  for (const auto& n : model.joint_names()) s << ',' << n;
  s << '\n';
  char buf[32];
  for (const auto& p : traj.samples) {
    std::snprintf(buf, sizeof buf, "%.6f", p.t);
    s << buf;
    for (int j = 0; j < p.q.size(); ++j) {
      std::snprintf(buf, sizeof buf, ",%.9f", p.q[j]);
      s << buf;
    }
    s << '\n';
  }
  return s.str();
}

Json trajectory_json(const grasp::RobotModel& model, const PickTrajectory& traj, const TrajectoryOptions& o,
                     double hand_rate_hz, const TrajectoryCheck& check) {
  if (!(hand_rate_hz > 0) || !std::isfinite(hand_rate_hz)) throw InputError("trajectory: hand rate must be > 0 Hz");
  const std::vector<bool> hand = model.hand_joints();
  std::vector<int> arm_idx, hand_idx;
  Json arm_names = Json::array(), hand_names = Json::array();
  for (int i = 0; i < model.dof(); ++i) {
    (hand[i] ? hand_idx : arm_idx).push_back(i);
    (hand[i] ? hand_names : arm_names).push_back(model.joint_names()[i - model.free_dof()]);
  }
  auto pick = [](const Eigen::VectorXd& v, const std::vector<int>& idx) {
    Json a = Json::array();
    for (int i : idx) a.push_back(v[i]);
    return a;
  };
  Json points = Json::array();
  for (const auto& p : traj.samples) {
    const double secs = std::floor(p.t);
    points.push_back({{"positions", pick(p.q, arm_idx)},
                      {"velocities", pick(p.qd, arm_idx)},
                      {"accelerations", pick(p.qdd, arm_idx)},
                      {"effort", Json::array()},
                      {"time_from_start", {{"secs", static_cast<int64_t>(secs)}, {"nsecs", static_cast<int64_t>(std::llround((p.t - secs) * 1e9))}}}});
  }
  // The hand stream at its own rate: the same profiles sampled again (exact, not interpolated).
  PickTrajectory h = traj;
  TrajectoryOptions ho = o;
  ho.rate_hz = hand_rate_hz;
  parameterise(model, h, ho);
  Json ht = Json::array(), hp = Json::array();
  for (const auto& p : h.samples) {
    ht.push_back(p.t);
    hp.push_back(pick(p.q, hand_idx));
  }
  Json phases = Json::array();
  for (size_t i = 0; i < traj.samples.size(); ++i) {
    const std::string name = phase_name(traj.samples[i].phase);
    if (phases.empty() || phases.back()["name"] != name)
      phases.push_back({{"name", name}, {"t_start_s", i ? traj.samples[i - 1].t : 0.0}, {"t_end_s", traj.samples[i].t}});
    else
      phases.back()["t_end_s"] = traj.samples[i].t;
  }
  return {{"format", "pong.trajectory"},
          {"version", 1},
          {"units", {{"t", "s"}, {"position", "rad"}, {"velocity", "rad/s"}, {"acceleration", "rad/s^2"}}},
          {"duration_s", traj.duration_s},
          {"arm",
           {{"type", "trajectory_msgs/JointTrajectory"},
            {"controller", "position_joint_trajectory_controller"},
            {"header", {{"frame_id", model.links()[0].name}}},
            {"joint_names", arm_names},
            {"points", points}}},
          {"hand",
           {{"type", "sensor_msgs/JointState"},
            {"topic", "allegro_hand_right/joint_cmd"},
            {"rate_hz", hand_rate_hz},
            {"order", "by index: 0-3 index, 4-7 middle, 8-11 ring, 12-15 thumb"},
            {"name", hand_names},
            {"t_s", ht},
            {"position", hp}}},
          {"phases", phases},
          {"planning_s", traj.planning_s},
          {"planner_waypoints", traj.planner_waypoints},
          {"approach", {{"direction", traj.approach_direction}, {"open_fraction", traj.approach_open_fraction},
                        {"passed_phase_rules", traj.approach_checked}}},
          {"lift_line_deviation_m", traj.lift_line_deviation_m},
          {"settings", o.to_json()},
          {"check", check.to_json()}};
}

void write_trajectory(const std::filesystem::path& dir, const grasp::RobotModel& model, const PickTrajectory& traj,
                      const TrajectoryOptions& o, double hand_rate_hz, const TrajectoryCheck& check) {
  write_file_atomic(dir / "trajectory.csv", trajectory_csv(model, traj, o));
  write_json_atomic(dir / "trajectory.json", trajectory_json(model, traj, o, hand_rate_hz, check));
}

}  // namespace pong::execute
