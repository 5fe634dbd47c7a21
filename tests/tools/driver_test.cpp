#include "tools/driver.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include "datasets/core/error.h"
#include "datasets/core/files.h"
#include "datasets/core/json_io.h"
#include "run_binary.h"

namespace pong::tools {
namespace {

using pong::testing::run_pong;

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("pong_tools_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(PongBinary, HelpListsTheStageCommands) {
  const auto r = run_pong("--help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* cmd : {"capture", "objects", "dataset", "run"})
    EXPECT_NE(r.output.find(cmd), std::string::npos) << cmd << "\n" << r.output;
  EXPECT_EQ(run_pong("capture render --help").exit_code, 0);
  EXPECT_EQ(run_pong("capture plan --help").exit_code, 0);
  EXPECT_NE(run_pong("no-such-command").exit_code, 0);
}

TEST(PongBinary, RunWritesACaptureAndARunSummary) {
  const fs::path d = temp_dir("run");
  write_file_atomic(d / "cfg.json", R"({"object": "sphere", "seed": 3, "capture": {"views": 6, "size": [48, 40]}})");
  const auto r = run_pong("run -q --config " + (d / "cfg.json").string() + " --out " + (d / "run").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("wrote"), std::string::npos) << r.output;
  const auto run = JsonReader::from_file(d / "run" / "run.json");
  EXPECT_EQ(run.at("stages").at("capture").at("status").string(), "done");
  EXPECT_EQ(run.at("stages").at("capture").at("figures").at("views").integer(), 6);
  EXPECT_TRUE(fs::exists(d / "run" / "capture" / "transforms.json"));
  EXPECT_TRUE(fs::exists(d / "run" / "capture" / "images" / "frame_0005.png"));
  fs::remove_all(d);
}

TEST(PongBinary, RunRefusesBadConfigurationInOneLine) {
  const fs::path d = temp_dir("runbad");
  write_file_atomic(d / "cfg.json", R"({"object": "sphere", "capture": {"viewz": 6}})");
  auto r = run_pong("run -q --config " + (d / "cfg.json").string() + " --out " + (d / "run").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("cfg.json: capture: unknown field 'viewz'"), std::string::npos) << r.output;
  EXPECT_EQ(pong::testing::line_count(r.output), 1) << r.output;

  r = run_pong("run -q --object no_such_object --out " + (d / "run").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("no_such_object"), std::string::npos) << r.output;
  EXPECT_EQ(pong::testing::line_count(r.output), 1) << r.output;

  r = run_pong("run -q --to execute --out " + (d / "run").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("not available"), std::string::npos) << r.output;
  fs::remove_all(d);
}

TEST(PongBinary, PlanThenRenderFromThePlan) {
  const fs::path d = temp_dir("plan");
  auto r = run_pong("capture plan --views 5 --elevations 20,60 --size 40x30 --radius 0.25 --out " +
                    (d / "plan.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run_pong("capture render box -q --plan " + (d / "plan.json").string() + " --out " + (d / "cap").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(d / "cap" / "images" / "frame_0004.png"));
  r = run_pong("capture plan --views 1 --elevations 20,60 --out " + (d / "bad.json").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("views"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "bad.json"));
  fs::remove_all(d);
}

}  // namespace
}  // namespace pong::tools
