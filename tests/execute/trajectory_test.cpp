// The pick trajectory: planned collision-free within the limits (checked independently), export format, and the
// checker catching violations.
#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>

#include "datasets/core/error.h"
#include "datasets/core/files.h"
#include "grasp/kinematics.h"
#include "execute/grasp_input.h"
#include "execute/squeeze.h"
#include "execute/trajectory.h"
#include "execute/trajectory_export.h"
#include "test_grasps.h"

namespace fs = std::filesystem;
using namespace pong::execute;

namespace {

struct Planned {
  GraspsFile file;
  std::unique_ptr<pong::grasp::RobotModel> model;
  std::vector<pong::TriangleMesh> pieces;
  Eigen::VectorXd q_star, q_new;
  PickTrajectory traj;
  TrajectoryOptions options;
};

const Planned& planned() {
  static const std::unique_ptr<Planned> p = [] {
    auto r = std::make_unique<Planned>();
    const fs::path dir = fs::temp_directory_path() / ("pong_execute_traj_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    const auto tg = test_support::make_arm_sphere_grasp(dir);
    r->file = read_grasps_file(tg.grasps_json);
    r->model = std::make_unique<pong::grasp::RobotModel>(load_grasp_robot(r->file));
    r->pieces = load_convex_pieces(tg.hulls);
    const GraspRecord& g = grasp_by_rank(r->file, 0);
    r->q_star = g.q;
    r->q_new = squeeze_targets(*r->model, g.q, g.contacts, r->file.T_world_object).ik.q;
    r->traj = plan_pick(*r->model, r->q_star, r->q_new, r->pieces, r->file.T_world_object, r->options);
    return r;
  }();
  return *p;
}

}  // namespace

TEST(ExecuteTrajectory, PlannedPickPassesTheIndependentCheck) {
  const Planned& p = planned();
  const TrajectoryCheck c = check_trajectory(*p.model, p.traj, p.pieces, p.file.T_world_object, p.options);
  for (const auto& v : c.violations) ADD_FAILURE() << v;
  EXPECT_TRUE(c.ok);
  EXPECT_LE(c.max_velocity_ratio, p.options.velocity_scale + 1e-9);
  EXPECT_LE(c.max_acceleration_ratio, 1 + 1e-9);
  EXPECT_GT(c.min_transit_distance_m, 0);
  // Starts at home, passes the grasp, ends lifted by lift_m with the squeeze hand.
  EXPECT_LT((p.traj.samples.front().q - p.model->home()).norm(), 1e-12);
  EXPECT_LT((p.traj.samples.back().q.tail(16) - p.q_new.tail(16)).norm(), 1e-12);
  bool passes_grasp = false;
  for (const auto& w : p.traj.waypoints) passes_grasp |= (w - p.q_star).norm() < 1e-12;
  EXPECT_TRUE(passes_grasp);
  // Samples at the rate, zero velocity at both ends.
  EXPECT_NEAR(p.traj.samples[1].t - p.traj.samples[0].t, 1.0 / p.options.rate_hz, 1e-12);
  EXPECT_LT(p.traj.samples.front().qd.norm() + p.traj.samples.back().qd.norm(), 1e-12);
}

TEST(ExecuteTrajectory, CheckCatchesSpeedingAndCollisions) {
  const Planned& p = planned();
  PickTrajectory fast = p.traj;
  for (auto& s : fast.samples) s.qd *= 3.0;  // 3 x 0.4 of the limits
  EXPECT_FALSE(check_trajectory(*p.model, fast, p.pieces, p.file.T_world_object, p.options).ok);
  PickTrajectory into_table = p.traj;
  // The lifted end pose moved 30 cm down: the palm goes through the table.
  Eigen::Isometry3d palm;
  {
    pong::grasp::Kinematics kin(*p.model);
    kin.update(p.q_star);
    palm = kin.palm_pose();
  }
  palm.translation().z() -= 0.3;
  bool reached = true;
  Eigen::VectorXd low;
  try {
    low = arm_ik_to_palm(*p.model, p.q_star, palm);
  } catch (const pong::NumericalError&) {
    reached = false;
  }
  if (reached) {
    into_table.samples.back().q = low;
    const TrajectoryCheck c = check_trajectory(*p.model, into_table, p.pieces, p.file.T_world_object, p.options);
    EXPECT_FALSE(c.ok);
    ASSERT_FALSE(c.violations.empty());
    EXPECT_NE(c.violations.back().find("collision"), std::string::npos) << c.violations.back();
  }
}

TEST(ExecuteTrajectory, ExportHeaderAndRosMapping) {
  const Planned& p = planned();
  const TrajectoryCheck c = check_trajectory(*p.model, p.traj, p.pieces, p.file.T_world_object, p.options);
  const std::string csv = trajectory_csv(*p.model, p.traj, p.options);
  std::istringstream in(csv);
  std::string line, columns;
  int comments = 0, rows = 0;
  while (std::getline(in, line)) {
    if (line.rfind("#", 0) == 0) {
      ++comments;
      continue;
    }
    if (columns.empty()) {
      columns = line;
      continue;
    }
    ++rows;
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), 23);
  }
  EXPECT_GE(comments, 3);
  EXPECT_NE(csv.find("rad"), std::string::npos);
  std::string expect = "t";
  for (int i = 1; i <= 7; ++i) expect += ",fr3_joint" + std::to_string(i);
  for (int i = 0; i < 16; ++i) expect += ",joint_" + std::to_string(i) + ".0";
  EXPECT_EQ(columns, expect);
  EXPECT_EQ(rows, static_cast<int>(p.traj.samples.size()));

  const pong::Json j = trajectory_json(*p.model, p.traj, p.options, 200.0, c);
  ASSERT_EQ(j["arm"]["joint_names"].size(), 7u);
  EXPECT_EQ(j["arm"]["joint_names"][0], "fr3_joint1");
  EXPECT_EQ(j["arm"]["points"].size(), p.traj.samples.size());
  const auto& pt = j["arm"]["points"][5];
  EXPECT_EQ(pt["positions"].size(), 7u);
  EXPECT_EQ(pt["velocities"].size(), 7u);
  EXPECT_EQ(pt["accelerations"].size(), 7u);
  const double t5 = pt["time_from_start"]["secs"].get<double>() + 1e-9 * pt["time_from_start"]["nsecs"].get<double>();
  EXPECT_NEAR(t5, p.traj.samples[5].t, 1e-9);
  EXPECT_EQ(j["hand"]["name"].size(), 16u);
  EXPECT_EQ(j["hand"]["name"][12], "joint_12.0");
  EXPECT_NEAR(j["hand"]["t_s"][1].get<double>(), 1.0 / 200.0, 1e-12);  // the hand stream at its own rate
  EXPECT_EQ(j["hand"]["position"][0].size(), 16u);
  EXPECT_TRUE(j["check"]["ok"].get<bool>());
}

TEST(ExecuteTrajectory, FreeHandGraspIsRefused) {
  const Planned& p = planned();
  const auto hand = pong::grasp::RobotModel::load(p.file.urdf, pong::grasp::RobotConfig::from_file(p.file.config),
                                                  pong::grasp::RobotMode::FreeHand);
  EXPECT_THROW(plan_pick(hand, Eigen::VectorXd::Zero(22), Eigen::VectorXd::Zero(22), p.pieces, p.file.T_world_object),
               pong::InputError);
}
