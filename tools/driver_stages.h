// The driver's stage table: one entry per pipeline stage, each with the files it needs from the
// stages before it, a check of its configuration section, and the function that runs it in-process
// through the stage library (capture/synthetic.h, reconstruct/fit.h, surface/extract.h +
// convex_decomposition.h; grasp/synthesis_stage.h and execute/execute_stage.h when they exist).
// tools/driver.cpp walks the table; new stages plug in here.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "datasets/core/json_io.h"
#include "tools/driver.h"

namespace pong::tools {

struct StageContext {
  fs::path run_dir;
  fs::path capture_dir;        // run_dir/capture, or the external capture (config capture_from)
  bool external_capture = false;
  const Json* config = nullptr;  // resolved configuration (driver_defaults() merged with the user's)
  std::string config_name;       // for error messages ("run.json", the config file)
  bool quiet = false;

  JsonReader section(const std::string& name) const;
};

struct StageDef {
  std::string name;
  bool available = false;
  // Files the stage reads from earlier stages (checked before it runs).
  std::function<std::vector<fs::path>(const StageContext&)> inputs;
  // Throws InputError naming the field for a bad section (called before anything runs).
  std::function<void(const StageContext&)> check;
  std::function<StageResult(const StageContext&)> run;
};

const std::vector<StageDef>& stage_table();

// Defaults of each section (merged into driver_defaults()).
Json reconstruct_defaults();
Json surface_defaults();

}  // namespace pong::tools
