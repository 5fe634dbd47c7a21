#include "tools/driver.h"

#include <chrono>
#include <cstdio>

#include "capture/synthetic.h"
#include "capture/transforms.h"
#include "datasets/core/error.h"
#include "datasets/core/files.h"
#include "datasets/object.h"

namespace pong::tools {
namespace {

constexpr const char* kVersion = "0.1.0";

int stage_index(const std::string& stage, const std::string& option) {
  const auto& names = stage_names();
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == stage) return static_cast<int>(i);
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
  throw InputError(option + ": unknown stage '" + stage + "' (stages: " + list + ")");
}

StageResult run_capture(const RunOptions& opt, const JsonReader& cfg) {
  StageResult r;
  r.stage = "capture";
  const fs::path out = opt.run_dir / "capture";
  if (cfg.has("capture_from")) {
    // A real capture: validate it and record where it is; it is not copied.
    const fs::path src = cfg.at("capture_from").string();
    const capture::Capture cap = capture::read_capture(src);
    r.figures["frames"] = cap.frames.size();
    r.figures["source"] = src.string();
    r.figures["layout"] = cap.layout;
    r.outputs.push_back(src.string());
    return r;
  }
  const std::string object_spec = cfg.string_or("object", "teacup");
  datasets::BuiltinOptions bo;
  const datasets::Object object = datasets::resolve_object(object_spec, bo);
  capture::SyntheticOptions defaults;
  defaults.plan.width = defaults.plan.height = 200;
  capture::SyntheticOptions so = cfg.has("capture")
                                     ? capture::synthetic_options_from_json(cfg.at("capture"), defaults)
                                     : defaults;
  so.seed = cfg.has("seed") ? static_cast<uint64_t>(cfg.at("seed").integer()) : 0;
  so.quiet = opt.quiet;
  const auto s = capture::render_synthetic_capture(object, so, out);
  r.figures = {{"object", object.name},
               {"triangles", object.mesh.num_faces()},
               {"views", s.views},
               {"image_size", {so.plan.width, so.plan.height}},
               {"render_seconds", s.render_seconds},
               {"write_seconds", s.write_seconds}};
  r.outputs = {(out / "transforms.json").string(), (out / "images").string(), (out / "masks").string(),
               (out / "depth").string(), (out / "normals").string()};
  return r;
}

void write_run_json(const RunOptions& opt, const std::vector<StageResult>& results, const std::string& failure) {
  Json stages = Json::object();
  for (const auto& r : results)
    stages[r.stage] = {{"status", r.status}, {"seconds", r.seconds}, {"figures", r.figures}, {"outputs", r.outputs}};
  Json j = {{"format", "pong-run"}, {"version", 1}, {"pong_version", kVersion}, {"config", opt.config},
            {"stages", stages}};
  if (!failure.empty()) j["failure"] = failure;
  write_json_atomic(opt.run_dir / "run.json", j);
}

}  // namespace

const std::vector<std::string>& stage_names() {
  static const std::vector<std::string> names = {"capture", "reconstruct", "surface", "grasp", "execute"};
  return names;
}

bool stage_available(const std::string& stage) { return stage == "capture"; }

std::vector<StageResult> run_pipeline(const RunOptions& opt) {
  const JsonReader cfg(opt.config, opt.config_file.empty() ? "run configuration" : opt.config_file, "");
  static const std::vector<std::string> known = {"object", "capture_from", "seed", "capture"};
  for (const auto& k : cfg.keys())
    if (std::find(known.begin(), known.end(), k) == known.end()) cfg.fail("unknown field '" + k + "'");
  const int from = stage_index(opt.from_stage, "--from");
  int to = -1;
  if (opt.to_stage.empty()) {
    for (size_t i = 0; i < stage_names().size(); ++i)
      if (stage_available(stage_names()[i])) to = static_cast<int>(i);
  } else {
    to = stage_index(opt.to_stage, "--to");
    for (int i = from; i <= to; ++i)
      if (!stage_available(stage_names()[i]))
        throw InputError("--to " + opt.to_stage + ": stage '" + stage_names()[i] +
                         "' is not available in this build yet (available: capture)");
  }
  if (from > to) throw InputError("--from " + opt.from_stage + " comes after --to " + stage_names()[to]);

  std::vector<StageResult> results;
  for (int i = 0; i <= to; ++i) {
    const std::string& stage = stage_names()[i];
    StageResult r;
    r.stage = stage;
    if (i < from) {
      r.status = "skipped";
      results.push_back(r);
      continue;
    }
    if (!opt.quiet) std::fprintf(stderr, "[run] stage %s\n", stage.c_str());
    const auto t0 = std::chrono::steady_clock::now();
    try {
      if (stage == "capture") r = run_capture(opt, cfg);
    } catch (const Error& e) {
      r.status = "failed";
      results.push_back(r);
      write_run_json(opt, results, stage + ": " + e.what());
      throw;
    }
    r.status = "done";
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    results.push_back(r);
    write_run_json(opt, results, "");
  }
  return results;
}

}  // namespace pong::tools
