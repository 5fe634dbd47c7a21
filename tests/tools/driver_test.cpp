#include "tools/driver.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include "datasets/core/error.h"
#include "datasets/core/files.h"
#include "datasets/core/json_io.h"
#include "run_binary.h"
#include "tools_fixtures.h"

namespace pong::tools {
namespace {

using pong::testing::line_count;
using pong::testing::run_pong;
using pong::testing::temp_dir;
using pong::testing::tiny_run;

TEST(PongBinary, HelpListsTheStageCommands) {
  const auto r = run_pong("--help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* cmd : {"capture", "objects", "dataset", "run", "report"})
    EXPECT_NE(r.output.find(cmd), std::string::npos) << cmd << "\n" << r.output;
  EXPECT_EQ(run_pong("capture render --help").exit_code, 0);
  EXPECT_EQ(run_pong("run --help").exit_code, 0);
  EXPECT_NE(run_pong("no-such-command").exit_code, 0);
}

TEST(PongBinary, RunToCaptureWritesACaptureAndARunSummary) {
  const fs::path d = temp_dir("run");
  write_file_atomic(d / "cfg.json", R"({"object": "sphere", "seed": 3, "capture": {"views": 6, "size": [48, 40]}})");
  const auto r = run_pong("run -q --to capture --config " + (d / "cfg.json").string() + " --out " + (d / "run").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("wrote"), std::string::npos) << r.output;
  const auto run = JsonReader::from_file(d / "run" / "run.json");
  EXPECT_EQ(run.at("stages").at("capture").at("status").string(), "done");
  EXPECT_EQ(run.at("stages").at("capture").at("figures").at("views").integer(), 6);
  EXPECT_FALSE(run.has("failure"));
  EXPECT_EQ(run.at("seed").integer(), 3);
  EXPECT_TRUE(fs::exists(d / "run" / "capture" / "images" / "frame_0005.png"));
  EXPECT_TRUE(fs::exists(d / "run" / "report.html"));
  fs::remove_all(d);
}

// The whole available pipeline on a tiny sphere, then a resume from the surface stage.
TEST(Driver, RunsCaptureReconstructSurfaceAndResumes) {
  const fs::path d = temp_dir("full");
  const fs::path run = d / "run";
  auto r = tiny_run(run);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  {
    const auto j = JsonReader::from_file(run / "run.json");
    EXPECT_EQ(j.at("status").string(), "ok");
    EXPECT_TRUE(j.at("versions").has("pong"));
    EXPECT_EQ(j.at("config").at("reconstruct").at("resolution").integer(), 24);  // from --set
    for (const char* s : {"capture", "reconstruct", "surface"})
      EXPECT_EQ(j.at("stages").at(s).at("status").string(), "done") << s;
    const auto rec = j.at("stages").at("reconstruct").at("figures");
    EXPECT_GT(rec.at("heldout_psnr_db").number(), 15.0);  // a sphere on a white background at 24^3
    EXPECT_TRUE(rec.has("depth_error_median_mm"));       // synthetic: ground-truth depth exists
    // The capture's depth maps are the simulated stereo camera's, so depth_weight "auto" trains on them.
    EXPECT_EQ(rec.at("depth_weight").number(), 10.0);
    EXPECT_EQ(rec.at("depth_spread").number(), 20.0);  // "auto": on with the depth term
    EXPECT_GT(rec.at("train_depth_views").integer(), 0);
    const auto surf = j.at("stages").at("surface").at("figures");
    EXPECT_GT(surf.at("triangles").integer(), 100);
    EXPECT_TRUE(surf.has("unseen_filled_points"));
    // The unseen-space fill ran with the capture's cameras (a synthetic capture: table, masks), recorded.
    const auto sj = JsonReader::from_file(run / "surface" / "surface.json");
    EXPECT_GT(sj.at("unseen_fill").at("views").integer(), 0);
    EXPECT_EQ(sj.at("unseen_fill").at("cameras").items().size(), size_t(sj.at("unseen_fill").at("views").integer()));
    EXPECT_EQ(surf.at("level_method").string(), "silhouettes");
    EXPECT_GE(surf.at("pieces").integer(), 1);
    EXPECT_LE(surf.at("pieces").integer(), 4);
    // The decomposition ran on a 400-face copy (tools_fixtures.h): its own coverage is exact for "ours",
    // the full mesh's distance outside the union (the decimation's error) is reported beside it.
    if (surf.at("decomposition_method").string() == "ours" && surf.at("decomposition_input_triangles").integer() < surf.at("triangles").integer()) {
      EXPECT_LE(surf.at("uncovered_pct_of_diagonal").number(), 1e-6);
      EXPECT_GE(surf.at("full_mesh_uncovered_pct_of_diagonal").number(), 0.0);
    }
    EXPECT_TRUE(surf.has("full_mesh_uncovered_pct_of_diagonal"));
    // Synthetic: the mesh against the true sphere (a 24^3 fit: centimetre-scale, not the benchmark's figures).
    EXPECT_GT(surf.at("chamfer_pct_diagonal").number(), 0.0);
    EXPECT_LT(surf.at("chamfer_pct_diagonal").number(), 10.0);
    EXPECT_LT(surf.at("normal_error_median_deg").number(), 45.0);
    EXPECT_TRUE(surf.has("f_score_2mm"));
    // The split by what the capture's views see: the sphere's bottom cap is unseen, most of it is seen.
    EXPECT_GT(surf.at("seen_area_fraction").number(), 0.5);
    EXPECT_LT(surf.at("seen_area_fraction").number(), 1.0);
    EXPECT_TRUE(surf.has("seen_normal_error_median_deg") && surf.has("unseen_normal_error_median_deg"));
    const auto gt = JsonReader::from_file(run / "surface" / "ground_truth.json");
    EXPECT_GT(gt.at("unseen").at("reference_samples").integer(), 0);
    EXPECT_GT(gt.at("seen").at("test_samples").integer(), gt.at("unseen").at("test_samples").integer());
  }
  for (const char* f : {"capture/transforms.json", "reconstruct/grid.npy", "reconstruct/grid.json", "reconstruct/metrics.json",
                        "reconstruct/renders/frame_0000.png", "reconstruct/renders/orbit_001.png", "surface/surface.json",
                        "surface/mesh.ply", "surface/curvature.ply", "surface/ground_truth.json", "surface/hulls/decomposition.json",
                        "surface/hulls/hull_00.obj", "report.html"})
    EXPECT_TRUE(fs::exists(run / f)) << f;

  const auto grid_time = fs::last_write_time(run / "reconstruct" / "grid.npy");
  // The resume decomposes mesh.ply itself (decompose_faces "auto", the default, with "ours"): it is covered exactly.
  r = run_pong("run -q --from surface --set surface.pieces=2 --set surface.decompose_faces=auto --out " + run.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = JsonReader::from_file(run / "run.json");
  EXPECT_EQ(j.at("stages").at("capture").at("status").string(), "kept");
  EXPECT_EQ(j.at("stages").at("reconstruct").at("status").string(), "kept");
  EXPECT_GT(j.at("stages").at("reconstruct").at("figures").at("heldout_psnr_db").number(), 15.0);
  EXPECT_EQ(j.at("stages").at("surface").at("status").string(), "done");
  EXPECT_LE(j.at("stages").at("surface").at("figures").at("pieces").integer(), 2);
  // A synthetic capture records its table: the surface is cut there and filled down to it (default 2 voxels).
  const auto sp = JsonReader::from_file(run / "surface" / "surface.json").at("support_plane");
  EXPECT_EQ(sp.at("z_m").number(), 0.0);
  EXPECT_EQ(sp.at("fill_voxels").number(), 2.0);
  EXPECT_GE(sp.at("filled_columns").integer(), 0);
  if (j.at("stages").at("surface").at("figures").at("decomposition_method").string() == "ours") {
    const auto surf = j.at("stages").at("surface").at("figures");
    EXPECT_EQ(surf.at("decomposition_input_triangles").integer(), surf.at("triangles").integer());
    EXPECT_LE(surf.at("full_mesh_uncovered_pct_of_diagonal").number(), 1e-6);
  }
  EXPECT_EQ(fs::last_write_time(run / "reconstruct" / "grid.npy"), grid_time);  // not refitted
  // Without the capture (moved away after the fit) the surface stage still runs; only the split by
  // what the views see is lost, and says why.
  fs::rename(run / "capture", d / "capture_moved");
  r = run_pong("run -q --from surface --to surface --out " + run.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto moved = JsonReader::from_file(run / "run.json").at("stages").at("surface").at("figures");
  EXPECT_NE(moved.at("seen_split").string().find("capture"), std::string::npos) << moved.at("seen_split").string();
  EXPECT_FALSE(moved.has("seen_area_fraction"));
  EXPECT_TRUE(moved.has("chamfer_pct_diagonal"));
  fs::remove_all(d);
}

// A capture without masks or depth (as a real one): the run starts at reconstruct and leaves the
// ground-truth-only figures out; the level comes from the gradient criterion.
TEST(Driver, RunsFromAnExternalCaptureWithoutGroundTruth) {
  const fs::path d = temp_dir("real");
  auto r = run_pong("capture render sphere -q --views 12 --size 40x40 --out " + (d / "cap").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // Strip masks, depth and normals from transforms.json: what a phone capture has.
  Json t = JsonReader::from_file(d / "cap" / "transforms.json").raw();
  for (auto& f : t["frames"])
    for (const char* k : {"mask_path", "depth_file_path", "normal_path"}) f.erase(k);
  write_json_atomic(d / "cap" / "transforms.json", t);
  const fs::path run = d / "run";
  r = run_pong("run -q --from reconstruct --capture " + (d / "cap").string() +
               " --set reconstruct.resolution=16 --set reconstruct.levels=1 --set 'reconstruct.rays=[4000]'"
               " --set 'reconstruct.solves=[1]' --set 'reconstruct.iterations=[10]' --set reconstruct.orbit_views=1"
               " --set surface.decompose=false --to surface --out " + run.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = JsonReader::from_file(run / "run.json");
  EXPECT_EQ(j.at("stages").at("capture").at("status").string(), "skipped");
  const auto rec = j.at("stages").at("reconstruct").at("figures");
  EXPECT_TRUE(rec.has("heldout_psnr_db"));
  EXPECT_FALSE(rec.has("depth_error_median_mm"));
  EXPECT_EQ(rec.at("depth_weight").number(), 0.0);  // "auto" without depth maps
  EXPECT_EQ(rec.at("depth_spread").number(), 0.0);
  EXPECT_FALSE(rec.has("heldout_psnr_object_db"));
  EXPECT_EQ(j.at("stages").at("surface").at("figures").at("level_method").string(), "gradient");
  EXPECT_FALSE(j.at("stages").at("surface").at("figures").has("chamfer_pct_diagonal"));  // no ground truth
  EXPECT_FALSE(fs::exists(run / "capture"));
  fs::remove_all(d);
}

TEST(Driver, RefusesBadInputInOneLine) {
  const fs::path d = temp_dir("bad");
  const std::string out = " --out " + (d / "run").string();
  struct Case {
    std::string args, expect;
    int code;
  };
  write_file_atomic(d / "cfg.json", R"({"object": "sphere", "capture": {"viewz": 6}})");
  write_file_atomic(d / "cfg2.json", R"({"object": "sphere", "reconstrukt": {}})");
  write_file_atomic(d / "afile", "x");
  const std::vector<Case> cases = {
      {"--config " + (d / "cfg.json").string() + out, "cfg.json: capture: unknown field 'viewz'", 2},
      {"--config " + (d / "cfg2.json").string() + out, "cfg2.json: unknown field 'reconstrukt'", 2},
      {"--set reconstruct.resolutoin=32" + out, "reconstruct: unknown field 'resolutoin'", 2},
      {"--set reconstruct.resolution=abc" + out, "reconstruct.resolution", 2},
      {"--set surface.level=high" + out, "surface.level: expected \"auto\" or a number", 2},
      {"--set reconstruct.depth_weight=lots" + out, "reconstruct.depth_weight: expected \"auto\" or a number, got 'lots'", 2},
      {"--set reconstruct.depth_spread=wide" + out, "reconstruct.depth_spread: expected \"auto\" or a number, got 'wide'", 2},
      {"--set reconstruct.depth_spread=-2" + out, "reconstruct: depth_spread: weight must be finite and non-negative", 2},
      {"--set capture.depth=false" + out, "set depth_noise false too", 2},
      {"--set surface.decompose_faces=many" + out, "surface.decompose_faces: expected \"auto\" or a number of faces, got 'many'", 2},
      {"--set surface.decompose_faces=-3" + out, "surface.decompose_faces: must be >= 0", 2},
      {"--set surface.support_fill_voxels=-1" + out, "surface.support_fill_voxels: must be >= 0", 2},
      {"--set 'surface.retry_voxels=[64,4]'" + out, "surface.retry_voxels[1]: must be in 8..4096", 2},
      {"--set surface.retry_voxels=80" + out, "surface.retry_voxels: expected an array", 2},
      {"--set surface.unseen_fill=3" + out, "surface.unseen_fill", 2},
      {"--set surface.field=bogus" + out, "surface.field: density field: 'bogus' is neither 'raw' nor 'activated'", 2},
      {"--set reconstruct.rays=[]" + out, "reconstruct.rays: must not be empty", 2},
      {"--set threads=0" + out, "threads: must be in 1..256", 2},
      {"--set nonsense" + out, "--set nonsense: expected section.field=value", 2},
      {"--from nowhere" + out, "--from: unknown stage 'nowhere'", 2},
      {"--to nowhere" + out, "--to: unknown stage 'nowhere'", 2},
      {"--from surface --to capture" + out, "--from surface comes after --to capture", 2},
      {"--from surface" + out, "stage surface: missing input " + (d / "run" / "reconstruct" / "grid.json").string(), 2},
      {"--from reconstruct" + out, "stage reconstruct: missing input " + (d / "run" / "capture" / "transforms.json").string(), 2},
      {"--capture " + (d / "nocapture").string() + out, "missing input " + (d / "nocapture").string(), 2},
      {"--out " + (d / "afile").string(), "afile: the run directory is a file", 2},
  };
  std::vector<Case> all = cases;
#ifndef PONG_HAVE_EXECUTE
  all.push_back({"--to execute" + out, "not available in this build", 2});
#else
  all.push_back({"--set execute.cuont=2" + out, "execute.cuont: unknown field", 2});
  all.push_back({"--set grasp.objective=maximal" + out, "grasp.objective", 2});
#endif
  for (const auto& c : all) {
    const auto r = run_pong("run -q " + c.args);
    EXPECT_EQ(r.exit_code, c.code) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_EQ(line_count(r.output), 1) << c.args << "\n" << r.output;
  }
  // None of the refusals before the first stage wrote a run directory.
  EXPECT_FALSE(fs::exists(d / "run" / "run.json"));
  // A capture stage that fails on its input is recorded (run.json) and still a one-line error.
  const auto r = run_pong("run -q --object no_such_object --to capture" + out);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("no_such_object"), std::string::npos) << r.output;
  EXPECT_EQ(line_count(r.output), 1) << r.output;
  EXPECT_EQ(JsonReader::from_file(d / "run" / "run.json").at("stages").at("capture").at("status").string(), "failed");
  fs::remove_all(d);
}

// A stage that fails records the failure in run.json and the report, and exits with its kind's code.
TEST(Driver, AFailedStageIsRecordedInRunJsonAndTheReport) {
  const fs::path d = temp_dir("fail");
  const fs::path run = d / "run";
  const auto r = run_pong("run -q --object sphere --set capture.views=12 --set 'capture.size=[32,32]'"
                          " --set reconstruct.memory_limit_gb=1e-6 --out " + run.string());
  EXPECT_EQ(r.exit_code, 5) << r.output;  // ResourceError: the fit's memory estimate is over the limit
  EXPECT_EQ(line_count(r.output), 1) << r.output;
  const auto j = JsonReader::from_file(run / "run.json");
  EXPECT_EQ(j.at("status").string(), "failed");
  EXPECT_EQ(j.at("stages").at("capture").at("status").string(), "done");
  EXPECT_EQ(j.at("stages").at("reconstruct").at("status").string(), "failed");
  EXPECT_NE(j.at("failure").string().find("reconstruct: "), std::string::npos);
  EXPECT_FALSE(j.at("stages").has("surface"));
  const std::string html = read_file(run / "report.html");
  EXPECT_NE(html.find("Run failed"), std::string::npos);
  EXPECT_NE(html.find(j.at("stages").at("reconstruct").at("error").string().substr(0, 30)), std::string::npos);
  fs::remove_all(d);
}

TEST(Driver, OverridesParseJsonValuesAndCreateSections) {
  Json c = Json::object();
  apply_override(c, "reconstruct.resolution=96");
  apply_override(c, "reconstruct.rays=[1000,2000]");
  apply_override(c, "surface.level=auto");
  apply_override(c, "surface.decompose=false");
  apply_override(c, "object=teddy_bear");
  EXPECT_EQ(c["reconstruct"]["resolution"], 96);
  EXPECT_EQ(c["reconstruct"]["rays"], Json::array({1000, 2000}));
  EXPECT_EQ(c["surface"]["level"], "auto");
  EXPECT_EQ(c["surface"]["decompose"], false);
  EXPECT_EQ(c["object"], "teddy_bear");
  EXPECT_THROW(apply_override(c, "=3"), InputError);
  EXPECT_THROW(apply_override(c, "a..b=3"), InputError);
  EXPECT_THROW(apply_override(c, "object.name=3"), InputError);  // object is a string, not a section
  RunOptions o;
  o.config = c;
  const Json resolved = resolve_config(o);
  EXPECT_EQ(resolved["reconstruct"]["resolution"], 96);
  EXPECT_EQ(resolved["reconstruct"]["levels"], driver_defaults()["reconstruct"]["levels"]);
}

}  // namespace
}  // namespace pong::tools
