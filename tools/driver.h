// The end-to-end driver: runs the pipeline's stages into one run directory (pipeline.md):
//
//   runs/<name>/run.json   resolved configuration, version, seed, per-stage status, timings, figures
//   runs/<name>/capture/   transforms.json, images/, masks/, depth/, normals/ (synthetic) ...
//
// Stages run in order: capture -> reconstruct -> surface -> grasp -> execute. A run can start
// from (resume) or stop at any stage; a stage reads only the files of the stages before it.
// This build has the capture stage; later stages are reported as not yet available rather than
// silently skipped.
//
// Configuration (JSON, every field optional):
//   {"object": "teacup",            builtin name or object folder (synthetic captures)
//    "capture_from": "path",        use this existing capture instead of rendering one
//    "seed": 0,
//    "capture": {synthetic options: views, size, elevations_deg, fov_deg, ... (capture/synthetic.h)}}
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "datasets/core/json_io.h"

namespace pong::tools {

namespace fs = std::filesystem;

// Stage names in pipeline order.
const std::vector<std::string>& stage_names();
// Stages this build can run.
bool stage_available(const std::string& stage);

struct RunOptions {
  fs::path run_dir = "runs/default";
  Json config = Json::object();       // as read from --config, with command-line overrides applied
  std::string config_file;            // for error messages
  std::string from_stage = "capture";
  std::string to_stage;               // empty = the last available stage
  bool quiet = false;
};

struct StageResult {
  std::string stage, status;          // "done", "skipped" (before --from), "not available"
  double seconds = 0;
  Json figures = Json::object();      // e.g. views, triangles, render seconds
  std::vector<std::string> outputs;   // what the stage wrote (paths)
};

// Runs the stages; writes run.json after every stage. Throws pong::Error for bad configuration or a
// failed stage (run.json then records the failure with its reason).
std::vector<StageResult> run_pipeline(const RunOptions& options);

}  // namespace pong::tools
