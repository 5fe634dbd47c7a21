// The driver's execute stage on a run folder (grasp/grasps.json + surface/hulls): simulations, frames,
// trajectory, summary figures; and the frames of one simulation.
#include <gtest/gtest.h>

#include <filesystem>

#include "datasets/core/error.h"
#include "datasets/core/json_io.h"
#include "execute/execute_stage.h"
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
