// The driver's execute stage on a run folder (grasp/grasps.json + surface/hulls): simulations, frames,
// trajectory, summary figures; and the frames of one simulation.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <unistd.h>

#include "datasets/core/error.h"
#include "datasets/core/json_io.h"
#include "execute/execute_stage.h"
#include "execute/squeeze.h"
#include "test_grasps.h"

namespace fs = std::filesystem;
using namespace pong::execute;

TEST(ExecuteStage, RunFolderGivesSimulationsTrajectoryAndFrames) {
  const fs::path run = fs::temp_directory_path() / ("pong_execute_stage_" + std::to_string(::getpid()));
  fs::remove_all(run);
  const auto tg = test_support::make_arm_sphere_grasp(run / "grasp");
  fs::create_directories(run / "surface");
  fs::rename(tg.hulls, run / "surface" / "hulls");
  pong::Json config = {{"mass_kg", 0.1}, {"pickup", {{"hold_duration_s", 0.3}}}};
  const pong::Json fig = run_execute_stage(run, config);
  EXPECT_EQ(fig["simulated_grasps"], 1);
  EXPECT_EQ(fig["pieces_source"], "reconstructed");
  EXPECT_DOUBLE_EQ(fig["success_rate_unperturbed"].get<double>(), 1.0);
  EXPECT_TRUE(fig["success_rate_perturbed"].is_number());
  EXPECT_TRUE(fig["trajectory_check_ok"].get<bool>());
  const fs::path ex = run / "execute";
  EXPECT_TRUE(fs::exists(ex / "sim.json"));
  EXPECT_TRUE(fs::exists(ex / "trajectory.csv"));
  EXPECT_TRUE(fs::exists(ex / "trajectory.json"));
  EXPECT_TRUE(fs::exists(ex / "rank_0_unperturbed" / "model.xml"));
  EXPECT_TRUE(fs::exists(ex / "rank_0_perturbed" / "sim.json"));
  int pngs = 0;
  for (const auto& e : fs::directory_iterator(ex / "rank_0_unperturbed" / "frames")) {
    EXPECT_EQ(e.path().extension(), ".png");
    EXPECT_GT(fs::file_size(e.path()), 1000u);  // not an empty image
    ++pngs;
  }
  EXPECT_EQ(pngs, 5);
  const pong::Json sim = pong::JsonReader::from_file(ex / "rank_0_unperturbed" / "sim.json").raw();
  EXPECT_EQ(sim["format"], "pong.sim");
  EXPECT_TRUE(sim["result"]["success"].get<bool>());
  EXPECT_EQ(sim["result"]["frames"].size(), 5u);
  // Missing grasp file: one-line IoError naming it.
  const fs::path empty = run / "empty_run";
  fs::create_directories(empty);
  try {
    run_execute_stage(empty, pong::Json::object());
    ADD_FAILURE() << "no error";
  } catch (const pong::IoError& e) {
    EXPECT_NE(std::string(e.what()).find("grasps.json"), std::string::npos) << e.what();
  }
}

// The predicted hold that orders the grasps (order static_capacity / squeeze_capacity): a grasp that holds
// the sphere has a capacity above 1 by both estimates, the same grasp moved off the object has none in
// the squeeze simulation; the stage records the order; bad values are refused.
TEST(ExecuteStage, PredictedCapacityOrdersTheGrasps) {
  const fs::path dir = fs::temp_directory_path() / ("pong_execute_capacity_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const auto tg = test_support::make_sphere_grasp(dir / "hold");
  const auto off = test_support::make_sphere_grasp(dir / "off", 0.035, 0.1, Eigen::Vector3d(0.3, 0, 0));
  SimulateRequest rq;
  rq.mass_kg = tg.mass_kg;
  const GraspsFile f = read_grasps_file(tg.grasps_json), f_off = read_grasps_file(off.grasps_json);
  const auto pieces = load_convex_pieces(tg.hulls);
  const double c_static = predicted_capacity(rq, f, f.grasps[0], pieces, ExecuteOrder::StaticCapacity);
  const double c_squeeze = predicted_capacity(rq, f, f.grasps[0], pieces, ExecuteOrder::SqueezeCapacity);
  std::printf("sphere grasp: capacity static %.2f, squeeze %.2f\n", c_static, c_squeeze);
  EXPECT_GT(c_static, 1.0);
  EXPECT_GT(c_squeeze, 1.0);
  EXPECT_EQ(c_squeeze, predicted_capacity(rq, f, f.grasps[0], pieces, ExecuteOrder::SqueezeCapacity));  // deterministic
  EXPECT_EQ(predicted_capacity(rq, f_off, f_off.grasps[0], load_convex_pieces(off.hulls), ExecuteOrder::SqueezeCapacity), 0.0);

  const fs::path run = dir / "run";
  fs::create_directories(run / "surface");
  fs::copy(tg.grasps_json.parent_path(), run / "grasp", fs::copy_options::recursive);
  fs::copy(tg.hulls, run / "surface" / "hulls", fs::copy_options::recursive);
  const pong::Json fig = run_execute_stage(run, {{"mass_kg", 0.1}, {"order", "squeeze_capacity"}, {"perturbed", false},
                                                 {"frames", false}, {"trajectory", false},
                                                 {"pickup", {{"hold_duration_s", 0.2}}}});
  EXPECT_EQ(fig["order"], "squeeze_capacity");
  EXPECT_EQ(fig["executed_rank"], 0);
  ASSERT_EQ(fig["predicted_capacity"].size(), 1u);
  EXPECT_GT(fig["predicted_capacity"][0]["capacity"].get<double>(), 1.0);

  EXPECT_THROW(check_execute_config({{"order", "best"}}), pong::InputError);
  EXPECT_THROW(check_execute_config({{"capacity_threshold", 0}}), pong::InputError);
  EXPECT_THROW(check_execute_config({{"pickup", {{"squeeze_mode", "gentle"}}}}), pong::InputError);
  EXPECT_THROW(vertical_capacity({Eigen::Vector3d::UnitX()}, {1.0, 2.0}, 0.7, 0.1, 1.0), pong::InputError);
  EXPECT_THROW(vertical_capacity({Eigen::Vector3d::UnitX()}, {1.0}, 0.7, 0.0, 1.0), pong::InputError);
  fs::remove_all(dir);
}
