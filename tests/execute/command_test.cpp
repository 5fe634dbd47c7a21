// `pong execute run`: the execute stage on a run folder through the command line (what tools/eval runs
// per object and objective): flags map onto the stage's config keys, sim.json records every run and the
// success rates, bad flags and inputs are one-line errors.
#include <gtest/gtest.h>

#include <CLI/CLI.hpp>
#include <filesystem>
#include <string>
#include <unistd.h>

#include "datasets/core/error.h"
#include "datasets/core/files.h"
#include "datasets/core/json_io.h"
#include "execute/commands.h"
#include "test_grasps.h"

namespace fs = std::filesystem;

namespace {

void run_command(const std::string& line) {
  CLI::App app("pong");
  pong::execute::add_commands(app);
  app.parse(line, false);
}

struct RunFolder {
  fs::path dir;
  RunFolder() {
    dir = fs::temp_directory_path() / ("pong_execute_command_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    pong::execute::test_support::make_sphere_grasp(dir / "grasp");
    // A short hold keeps the test fast; the protocol is otherwise the default one.
    pong::write_file_atomic(dir / "execute.json", R"({"pickup": {"hold_duration_s": 0.3}})");
  }
  ~RunFolder() { fs::remove_all(dir); }
};

}  // namespace

TEST(ExecuteRunCommand, SimulatesEveryFeasibleGraspOnTheGivenPiecesAndRecordsTheirSource) {
  RunFolder run;
  const std::string base = "execute run " + run.dir.string() + " --config " + (run.dir / "execute.json").string() +
                           " --mass-kg 0.1 --no-frames --no-trajectory";
  run_command(base + " --pieces grasp --all --ground-truth");
  const pong::Json sim = pong::JsonReader::from_file(run.dir / "execute" / "sim.json").raw();
  EXPECT_EQ(sim["format"], "pong.sim_summary");
  ASSERT_EQ(sim["runs"].size(), 2u);  // one feasible grasp, unperturbed + perturbed
  EXPECT_EQ(sim["runs"][0]["perturbed"], false);
  EXPECT_EQ(sim["runs"][1]["perturbed"], true);
  EXPECT_EQ(sim["figures"]["pieces_source"], "ground_truth");
  EXPECT_EQ(sim["figures"]["simulated_grasps"], 1);
  EXPECT_DOUBLE_EQ(sim["figures"]["success_rate_unperturbed"].get<double>(), 1.0);
  EXPECT_TRUE(sim["figures"]["success_rate_perturbed"].is_number());
  // --pieces grasp = the grasp file's own hulls.
  EXPECT_EQ(fs::path(sim["runs"][0]["folder"].get<std::string>()), fs::path("rank_0_unperturbed"));
  const pong::Json one = pong::JsonReader::from_file(run.dir / "execute" / "rank_0_unperturbed" / "sim.json").raw();
  EXPECT_EQ(fs::canonical(one["pieces"].get<std::string>()), fs::canonical(run.dir / "grasp" / "hulls"));
  EXPECT_DOUBLE_EQ(one["object_mass_kg"].get<double>(), 0.1);
  EXPECT_FALSE(fs::exists(run.dir / "execute" / "rank_0_unperturbed" / "frames"));
  EXPECT_FALSE(fs::exists(run.dir / "execute" / "trajectory.csv"));

  // Unperturbed only, pieces named explicitly and recorded as given.
  run_command(base + " --no-perturbed --pieces " + (run.dir / "grasp" / "hulls").string() + " --pieces-source reconstructed");
  const pong::Json s2 = pong::JsonReader::from_file(run.dir / "execute" / "sim.json").raw();
  ASSERT_EQ(s2["runs"].size(), 1u);
  EXPECT_TRUE(s2["figures"]["success_rate_perturbed"].is_null());
  EXPECT_EQ(s2["figures"]["pieces_source"], "reconstructed");
}

TEST(ExecuteRunCommand, BadFlagsAndInputsAreOneLineErrors) {
  RunFolder run;
  const std::string base = "execute run " + run.dir.string() + " --pieces grasp --mass-kg 0.1 --no-frames --no-trajectory";
  EXPECT_THROW(run_command(base + " --count 0"), pong::InputError);
  try {
    run_command("execute run " + (run.dir / "no_run").string() + " --no-trajectory");
    ADD_FAILURE() << "no error for a folder without grasp/grasps.json";
  } catch (const pong::IoError& e) {
    EXPECT_NE(std::string(e.what()).find("grasps.json"), std::string::npos) << e.what();
  }
  pong::write_file_atomic(run.dir / "bad.json", R"({"pickup": {"hold_duration_s": 0.3}, "count_typo": 3})");
  try {
    run_command(base + " --config " + (run.dir / "bad.json").string());
    ADD_FAILURE() << "no error for an unknown config key";
  } catch (const pong::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("count_typo"), std::string::npos) << e.what();
  }
  pong::write_file_atomic(run.dir / "list.json", "[1, 2]");
  EXPECT_THROW(run_command(base + " --config " + (run.dir / "list.json").string()), pong::InputError);
  EXPECT_FALSE(fs::exists(run.dir / "execute"));  // nothing written by a refused run
}
