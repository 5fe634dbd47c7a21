// The Snakemake evaluation workflow (tools/eval) on a tiny manifest: one builtin object at tiny
// settings (capture -> reconstruct -> surface -> grasp -> execute) and one object that does not exist.
// Checks the table, the trial table and success summary, the failure recorded with its reason, the
// resume (a second run does nothing) and bad manifests / settings refused before any work.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "datasets/core/files.h"
#include "datasets/core/json_io.h"
#include "tools_fixtures.h"

namespace pong::tools {
namespace {

using pong::testing::CommandResult;
using pong::testing::run_shell;
using pong::testing::temp_dir;

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string l; std::getline(ss, l);) out.push_back(l);
  return out;
}

TEST(Evaluation, RecordsFailuresPerObjectAggregatesAndResumes) {
  const fs::path d = temp_dir("eval");
  write_file_atomic(d / "tiny.json", R"({"format": "pong-dataset", "version": 1, "name": "tiny", "seed": 2,
    "objects": ["sphere", "no_such_object"],
    "captures": [{"name": "ring", "views": 12, "size": [40, 40], "elevations_deg": [20, 50]}]})");
  const std::string root = PONG_SOURCE_DIR;
  const std::string cmd = root + "/tools/eval/run.sh " + (d / "tiny.json").string() + " " + (d / "out").string() +
                          " --settings " + root + "/tools/eval/settings/tiny.json --pong " + PONG_BINARY;
  auto r = run_shell(cmd);
  ASSERT_EQ(r.exit_code, 0) << r.output;

  const auto table = JsonReader::from_file(d / "out" / "table.json");
  EXPECT_EQ(table.at("summary").at("objects").integer(), 2);
  EXPECT_EQ(table.at("summary").at("done").integer(), 1);
  EXPECT_EQ(table.at("summary").at("failed").integer(), 1);
  const auto objects = table.at("objects").items();
  ASSERT_EQ(objects.size(), 2u);
  EXPECT_EQ(objects[0].at("object").string(), "sphere");
  EXPECT_EQ(objects[0].at("status").string(), "done");
  EXPECT_GT(objects[0].at("heldout_psnr_db").number(), 15.0);
  EXPECT_GT(objects[0].at("triangles").integer(), 50);
  EXPECT_EQ(objects[1].at("status").string(), "failed");
  EXPECT_EQ(objects[1].at("failed_stage").string(), "capture");
  EXPECT_NE(objects[1].at("reason").string().find("no_such_object"), std::string::npos);
  const auto st = JsonReader::from_file(d / "out" / "objects" / "no_such_object" / "status" / "surface.json");
  EXPECT_EQ(st.at("status").string(), "skipped");
  EXPECT_NE(st.at("reason").string().find("upstream capture failed"), std::string::npos);

  // The reconstructed mesh against the true sphere, split by what the capture's 12 views (20-50 deg up) see.
  EXPECT_EQ(objects[0].at("surface_accuracy_status").string(), "done");
  EXPECT_GT(objects[0].at("chamfer_pct_diagonal").number(), 0.0);
  EXPECT_GT(objects[0].at("seen_area_fraction").number(), 0.5);
  EXPECT_LT(objects[0].at("seen_area_fraction").number(), 1.0);
  EXPECT_TRUE(objects[0].has("seen_normal_error_median_deg") && objects[0].has("f_score_1mm"));
  EXPECT_TRUE(fs::exists(d / "out" / "objects" / "sphere" / "surface_accuracy.json"));
  EXPECT_EQ(objects[1].at("surface_accuracy_status").string(), "skipped");

  // The sphere went through grasp synthesis and the simulations; the missing object's stages say why not.
  EXPECT_EQ(objects[0].at("decompose_status").string(), "disabled");
  EXPECT_EQ(objects[0].at("grasp_pong_status").string(), "done");
  EXPECT_EQ(objects[0].at("execute_pong_status").string(), "done");
  EXPECT_EQ(objects[0].at("grasps").integer(), 2);
  const int feasible = static_cast<int>(objects[0].at("feasible").integer());
  ASSERT_GE(feasible, 1) << "no feasible grasp on the tiny sphere: the execute path is not exercised";
  EXPECT_EQ(objects[0].at("trials").integer(), 2 * feasible);  // every feasible grasp, unperturbed + perturbed
  EXPECT_EQ(objects[1].at("grasp_pong_status").string(), "skipped");
  const auto grasps = table.at("grasps").items();
  ASSERT_EQ(grasps.size(), 2u);
  int simulated = 0;
  for (const auto& g : grasps) {
    EXPECT_EQ(g.at("objective").string(), "pong");
    EXPECT_EQ(g.at("surface_source").string(), "reconstructed");
    EXPECT_GT(g.at("synthesis_seconds").number(), 0.0);
    if (!g.at("feasible").boolean()) continue;
    EXPECT_EQ(g.at("pieces_source").string(), "reconstructed");  // tiny: the pieces the grasp was planned on
    EXPECT_GE(g.at("L_fc").number(), 0.0);
    EXPECT_TRUE(g.has("success_unperturbed"));
    EXPECT_TRUE(g.has("success_perturbed"));
    ++simulated;
  }
  EXPECT_EQ(simulated, feasible);
  const auto trials = table.at("trials").items();
  ASSERT_EQ(trials.size(), static_cast<size_t>(2 * feasible));
  const auto pong = table.at("success").at("objectives").at("pong");
  EXPECT_EQ(pong.at("unperturbed").at("n").integer(), feasible);
  EXPECT_EQ(pong.at("perturbed").at("n").integer(), feasible);
  int ok = 0;
  for (const auto& t : trials) ok += t.at("success").boolean() && !t.at("perturbed").boolean();
  EXPECT_EQ(pong.at("unperturbed").at("successes").integer(), ok);

  const auto csv = lines(read_file(d / "out" / "table.csv"));
  ASSERT_EQ(csv.size(), 3u);  // header + 2 objects
  EXPECT_EQ(csv[0].rfind("object,status,failed_stage,reason,heldout_psnr_db", 0), 0u) << csv[0];
  EXPECT_EQ(csv[1].rfind("sphere,done", 0), 0u) << csv[1];
  EXPECT_EQ(csv[2].rfind("no_such_object,failed,capture", 0), 0u) << csv[2];
  const auto trial_csv = lines(read_file(d / "out" / "trials.csv"));
  ASSERT_EQ(trial_csv.size(), 3u);  // header + 2 grasps
  EXPECT_EQ(trial_csv[0].rfind("object,objective,surface_source,pieces_source,rank,feasible,L_fc,lbar_star", 0), 0u) << trial_csv[0];
  EXPECT_EQ(trial_csv[1].rfind("sphere,pong,reconstructed", 0), 0u) << trial_csv[1];
  EXPECT_NE(read_file(d / "out" / "summary.md").find("| pong | 2 |"), std::string::npos);
  for (const char* png : {"reconstruction_quality.png", "surface_accuracy.png", "fig6_lfc_histograms.png", "success_vs_lfc.png", "synthesis_time.png",
                          "objectives.png"}) {
    EXPECT_TRUE(fs::exists(d / "out" / "plots" / png)) << png;
    if (fs::exists(d / "out" / "plots" / png)) {
      EXPECT_GT(fs::file_size(d / "out" / "plots" / png), 5000u) << png;
    }
  }
  const auto index = JsonReader::from_file(d / "out" / "plots" / "index.json");
  EXPECT_EQ(index.at("written").items().size(), 6u);

  // Resume: nothing to do, nothing rewritten.
  const auto fit_time = fs::last_write_time(d / "out" / "objects" / "sphere" / "status" / "reconstruct.json");
  r = run_shell(cmd);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("Nothing to be done"), std::string::npos) << r.output;
  EXPECT_EQ(fs::last_write_time(d / "out" / "objects" / "sphere" / "status" / "reconstruct.json"), fit_time);

  // A bad manifest is refused before any work.
  write_file_atomic(d / "bad.json", R"({"format": "pong-dataset", "objects": []})");
  r = run_shell(root + "/tools/eval/run.sh " + (d / "bad.json").string() + " " + (d / "out2").string() + " --pong " + PONG_BINARY);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("objects: expected a non-empty list"), std::string::npos) << r.output;
  // Settings with an unknown key or objective are refused naming it, before any work.
  write_file_atomic(d / "bad_settings.json", R"({"grasp": {"objectives": ["pong", "best"]}})");
  r = run_shell(root + "/tools/eval/run.sh " + (d / "tiny.json").string() + " " + (d / "out3").string() + " --settings " +
                (d / "bad_settings.json").string() + " --pong " + PONG_BINARY);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("grasp.objectives"), std::string::npos) << r.output;
  write_file_atomic(d / "bad_settings.json", R"({"execute": {"count": "all", "peturbed": false}})");
  r = run_shell(root + "/tools/eval/run.sh " + (d / "tiny.json").string() + " " + (d / "out3").string() + " --settings " +
                (d / "bad_settings.json").string() + " --pong " + PONG_BINARY);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("execute.peturbed: unknown key"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "out3" / "objects"));
  fs::remove_all(d);
}

}  // namespace
}  // namespace pong::tools
