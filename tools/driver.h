// The end-to-end driver: runs the pipeline's stages in-process, through the stage libraries, into
// one run directory (shared/design/pipeline.md):
//
//   runs/<name>/run.json       resolved configuration, versions, seed, per-stage status, timings, figures
//   runs/<name>/capture/       transforms.json, images/, masks/, depth/, normals/ (synthetic; absent with --capture)
//   runs/<name>/reconstruct/   grid.npy + grid.json, metrics.json, renders/ (held-out frame_XXXX*, orbit_XXX*)
//   runs/<name>/surface/       surface.json, mesh.ply, curvature.ply, hulls/ (hull_XX.obj/.stl, decomposition.json)
//   runs/<name>/grasp/         grasps.json, previews            (when the grasp stage is in the build)
//   runs/<name>/execute/       trajectory.csv/.json, sim.json   (when the execute stage is in the build)
//   runs/<name>/report.html    tools/report.h, written at the end of every run, also after a failure
//
// Stages run in order from a table (stage_table() in driver.cpp): capture -> reconstruct -> surface
// -> grasp -> execute. Each stage declares the files it needs from earlier stages; a run can start
// from (`--from`, resume) or stop at (`--to`) any stage, and a stage whose inputs are missing fails
// before doing any work with one line naming the missing file. run.json is rewritten atomically
// after every stage; on resume the records of the stages before --from are kept from the earlier
// run.json (status "kept").
//
// Configuration: one JSON object; every field optional, unknown fields refused (InputError naming
// the file and field). The driver's defaults (driver_defaults()) are chosen so that the README's
// main command finishes within its time target; the stage commands keep their own defaults.
//   {"object": "teacup",           builtin name or object folder (synthetic captures)
//    "capture_from": "path",       use this existing capture (real or synthetic) instead of rendering
//    "seed": 0, "threads": 2,
//    "capture":     {views, size, elevations_deg, fov_deg, ... (capture/synthetic.h)},
//    "reconstruct": {resolution, levels, solver, rays[], solves[], iterations[], time_budget_s,
//                    holdout_every, masks, background[3], tv_density, tv_color, rgb_weight,
//                    mask_weight, distortion, depth_weight, depth_spread, orbit_views, orbit_size[2],
//                    memory_limit_gb},
//    "surface":     {level ("auto" | number), field, void_radius, cavity_fill, smoothing_m, mesh_smoothing,
//                    support_plane, support_fill_voxels, unseen_fill, faces, sigma_model, k_curv_m, sigma0,
//                    decompose, method, voxels, retry_voxels, pieces, hull_vertices, concavity, decompose_faces, metrics_samples,
//                    ground_truth_samples},
//    "grasp": {...}, "execute": {...}   passed to those stages' run functions as they are,
//    "report": {enabled}}
// Command-line overrides (`--set reconstruct.resolution=96`): a dotted path and a value, parsed as
// JSON when it parses (numbers, true/false, [lists], "strings"), else taken as a string.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "datasets/core/json_io.h"

namespace pong::tools {

namespace fs = std::filesystem;

// Stage names in pipeline order.
const std::vector<std::string>& stage_names();
// Stages this build can run (capture, reconstruct, surface; grasp and execute when their stage
// entry points are compiled in).
bool stage_available(const std::string& stage);

// The driver's defaults for every section (see the README "Running the pipeline" for the measured
// trade-off behind the reconstruct settings).
Json driver_defaults();

// Applies one "a.b.c=value" override to `config` (objects are created along the path).
// Throws InputError naming the override when it has no '=' or an empty path.
void apply_override(Json& config, const std::string& assignment);

struct RunOptions {
  fs::path run_dir = "runs/default";
  Json config = Json::object();       // as read from --config, with command-line overrides applied
  std::string config_file;            // for error messages
  std::string from_stage = "capture";
  std::string to_stage;               // empty = the last available stage
  bool quiet = false;
  bool write_report = true;           // report.html at the end (also after a failure)
};

struct StageResult {
  std::string stage, status;          // "done", "failed", "kept" (earlier run, before --from), "skipped"
  double seconds = 0;
  Json figures = Json::object();      // e.g. views, PSNR, level, triangles, pieces
  std::vector<std::string> outputs;   // what the stage wrote (paths)
  std::string error;                  // for "failed"
};

// Checks the configuration (merged over driver_defaults()) and the stage range without running
// anything; returns the resolved configuration. Throws InputError naming the field.
Json resolve_config(const RunOptions& options);

// Runs the stages; writes run.json after every stage and report.html at the end. Throws pong::Error
// for bad configuration, missing inputs or a failed stage (run.json and the report then record the
// failure with its reason).
std::vector<StageResult> run_pipeline(const RunOptions& options);

}  // namespace pong::tools
