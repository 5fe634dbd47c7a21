#include "tools/driver.h"

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>

#include "capture/synthetic.h"
#include "datasets/core/error.h"
#include "datasets/core/files.h"
#include "tools/driver_stages.h"
#include "tools/report.h"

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

std::string available_list() {
  std::string s;
  for (const auto& d : stage_table())
    if (d.available) s += (s.empty() ? "" : ", ") + d.name;
  return s;
}

// `user` over `base`: objects merge key by key, anything else (numbers, lists) replaces.
void merge_into(Json& base, const Json& user) {
  for (auto it = user.begin(); it != user.end(); ++it) {
    if (it.value().is_object() && base.contains(it.key()) && base[it.key()].is_object())
      merge_into(base[it.key()], it.value());
    else
      base[it.key()] = it.value();
  }
}

std::string now_utc() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

Json versions() {
  return {{"pong", kVersion},
          {"compiler", __VERSION__},
          {"eigen", std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) + "." +
                        std::to_string(EIGEN_MINOR_VERSION)},
          {"nlohmann_json", std::to_string(NLOHMANN_JSON_VERSION_MAJOR) + "." + std::to_string(NLOHMANN_JSON_VERSION_MINOR) +
                                "." + std::to_string(NLOHMANN_JSON_VERSION_PATCH)}};
}

Json stage_json(const StageResult& r) {
  Json j = {{"status", r.status}, {"seconds", r.seconds}, {"figures", r.figures}, {"outputs", r.outputs}};
  if (!r.error.empty()) j["error"] = r.error;
  return j;
}

struct RunState {
  Json config;
  std::string started;
  std::vector<StageResult> results;
  std::string failure;
  double total_seconds = 0;
};

void write_run_json(const RunOptions& opt, const RunState& st) {
  Json stages = Json::object();
  for (const auto& r : st.results) stages[r.stage] = stage_json(r);
  Json j = {{"format", "pong-run"}, {"version", 1},          {"pong_version", kVersion},
            {"versions", versions()}, {"started", st.started}, {"updated", now_utc()},
            {"seed", st.config.value("seed", 0)}, {"threads", st.config.value("threads", 2)},
            {"config", st.config},  {"stages", stages},      {"total_seconds", st.total_seconds},
            {"status", st.failure.empty() ? "ok" : "failed"}};
  if (!st.failure.empty()) j["failure"] = st.failure;
  write_json_atomic(opt.run_dir / "run.json", j);
}

// Stage records of an earlier run.json (kept on resume for the stages before --from).
Json earlier_stages(const fs::path& run_dir) {
  const fs::path p = run_dir / "run.json";
  if (!fs::exists(p)) return Json::object();
  try {
    const JsonReader r = JsonReader::from_file(p);
    if (r.has("stages") && r.at("stages").raw().is_object()) return r.at("stages").raw();
  } catch (const Error&) {
    // An unreadable earlier summary is not a reason to refuse the run; its records are lost.
  }
  return Json::object();
}

StageContext make_context(const RunOptions& opt, const Json& config) {
  StageContext c;
  c.run_dir = opt.run_dir;
  c.config = &config;
  c.config_name = opt.config_file.empty() ? "run configuration" : opt.config_file;
  c.quiet = opt.quiet;
  if (config.contains("capture_from") && config["capture_from"].is_string()) {
    c.capture_dir = config["capture_from"].get<std::string>();
    c.external_capture = true;
  } else {
    c.capture_dir = opt.run_dir / "capture";
  }
  return c;
}

void write_report_safely(const RunOptions& opt) {
  if (!opt.write_report) return;
  try {
    write_report(opt.run_dir);
  } catch (const std::exception& e) {
    // The report must not hide the run's own outcome; say why it is missing.
    std::fprintf(stderr, "[run] report not written: %s\n", e.what());
  }
}

Json capture_defaults() {
  const capture::SyntheticOptions so;
  // 200x200 images (the capture command's default is 256x256): fewer pixels per view for the fit.
  return {{"views", so.plan.views},
          {"size", {200, 200}},
          {"elevations_deg", so.plan.elevations_deg},
          {"fov_deg", so.plan.vertical_fov_deg},
          {"image_noise", so.render.image_noise_sigma},
          // The depth maps (depth_file_path) are a simulated stereo camera's (capture/synthetic.h
          // DepthNoise; the exact maps stay as pong_true_depth_file_path for evaluation): the fit's
          // depth supervision (reconstruct.depth_weight "auto") then sees what a wrist camera gives.
          {"depth_noise", true},
          {"pose_noise_rot_deg", so.pose_noise_rot_deg},
          {"pose_noise_trans_m", so.pose_noise_trans_m}};
}

}  // namespace

const std::vector<std::string>& stage_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const auto& d : stage_table()) n.push_back(d.name);
    return n;
  }();
  return names;
}

bool stage_available(const std::string& stage) {
  for (const auto& d : stage_table())
    if (d.name == stage) return d.available;
  return false;
}

Json driver_defaults() {
  return {{"object", "teacup"},
          {"seed", 0},
          {"threads", 2},
          {"capture", capture_defaults()},
          {"reconstruct", reconstruct_defaults()},
          {"surface", surface_defaults()},
          {"grasp", Json::object()},
          {"execute", Json::object()},
          {"report", {{"enabled", true}}}};
}

void apply_override(Json& config, const std::string& assignment) {
  const size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError("--set " + assignment + ": expected section.field=value, e.g. reconstruct.resolution=96");
  const std::string path = assignment.substr(0, eq), text = assignment.substr(eq + 1);
  Json value;
  try {
    value = Json::parse(text);
  } catch (const Json::parse_error&) {
    value = text;  // a bare word: a string (e.g. surface.level=auto)
  }
  std::vector<std::string> keys;
  for (size_t start = 0;;) {
    const size_t dot = path.find('.', start);
    keys.push_back(path.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    if (keys.back().empty()) throw InputError("--set " + assignment + ": empty field name in '" + path + "'");
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  // Check the whole path before changing anything, so a refused override leaves `config` as it was.
  const Json* probe = &config;
  std::string prefix;
  for (size_t i = 0; i + 1 < keys.size() && probe; ++i) {
    prefix += (i ? "." : "") + keys[i];
    probe = probe->contains(keys[i]) ? &(*probe)[keys[i]] : nullptr;
    if (probe && !probe->is_object()) throw InputError("--set " + assignment + ": '" + prefix + "' is not an object");
  }
  Json* node = &config;
  for (size_t i = 0; i + 1 < keys.size(); ++i) {
    node = &(*node)[keys[i]];
    if (node->is_null()) *node = Json::object();
  }
  (*node)[keys.back()] = value;
}

Json resolve_config(const RunOptions& opt) {
  const std::string name = opt.config_file.empty() ? "run configuration" : opt.config_file;
  if (!opt.config.is_object()) throw InputError(name + ": expected a JSON object");
  const JsonReader user(opt.config, name, "");
  static const std::vector<std::string> known = {"object", "capture_from", "seed", "threads", "capture", "reconstruct",
                                                 "surface", "grasp", "execute", "report"};
  for (const auto& k : user.keys())
    if (std::find(known.begin(), known.end(), k) == known.end()) user.fail("unknown field '" + k + "'");
  for (const char* section : {"capture", "reconstruct", "surface", "grasp", "execute", "report"})
    if (user.has(section) && !user.at(section).raw().is_object()) user.at(section).fail("expected an object");
  Json config = driver_defaults();
  merge_into(config, opt.config);
  const JsonReader r(config, name, "");
  if (r.at("seed").integer() < 0) r.at("seed").fail("must be >= 0");
  const int64_t threads = r.at("threads").integer();
  if (threads < 1 || threads > 256) r.at("threads").fail("must be in 1..256");
  (void)r.at("object").string();
  if (r.has("capture_from")) (void)r.at("capture_from").string();
  for (const auto& k : r.at("report").keys())
    if (k != "enabled") r.at("report").fail("unknown field '" + k + "'");
  (void)r.at("report").at("enabled").boolean();
  const StageContext c = make_context(opt, config);
  for (const auto& d : stage_table()) d.check(c);
  return config;
}

std::vector<StageResult> run_pipeline(const RunOptions& opt) {
  if (fs::exists(opt.run_dir) && !fs::is_directory(opt.run_dir))
    throw InputError(opt.run_dir.string() + ": the run directory is a file, not a folder");
  const Json config = resolve_config(opt);
  const int from = stage_index(opt.from_stage, "--from");
  const auto runnable = [](int i) { return stage_table()[size_t(i)].available && stage_table()[size_t(i)].run; };
  int to = from;
  if (opt.to_stage.empty()) {
    // Up to the last stage of the unbroken run of available stages from --from (a later stage
    // cannot have its inputs when one before it is missing from the build).
    if (!runnable(from))
      throw InputError("--from " + opt.from_stage + ": stage is not available in this build yet (available: " +
                       available_list() + ")");
    while (to + 1 < int(stage_table().size()) && runnable(to + 1)) ++to;
  } else {
    to = stage_index(opt.to_stage, "--to");
    if (from > to) throw InputError("--from " + opt.from_stage + " comes after --to " + opt.to_stage);
    for (int i = from; i <= to; ++i)
      if (!runnable(i))
        throw InputError("--to " + opt.to_stage + ": stage '" + stage_names()[i] +
                         "' is not available in this build yet (available: " + available_list() + ")");
  }
  const StageContext ctx = make_context(opt, config);
  RunOptions ropt = opt;
  ropt.write_report = opt.write_report && config["report"]["enabled"].get<bool>();
  // Inputs of the first stage must exist before anything is written (later stages' inputs are made
  // by the stages before them and checked again when their turn comes).
  auto check_inputs = [&](const StageDef& d) {
    for (const auto& p : d.inputs(ctx))
      if (!fs::exists(p))
        throw InputError("stage " + d.name + ": missing input " + p.string() +
                         (ctx.external_capture && d.name == "capture" ? " (--capture)" : " (run the earlier stages first)"));
  };
  check_inputs(stage_table()[from]);
  fs::create_directories(opt.run_dir);

  RunState st;
  st.config = config;
  st.started = now_utc();
  const Json earlier = from > 0 ? earlier_stages(opt.run_dir) : Json::object();
  const auto t_run = std::chrono::steady_clock::now();
  for (int i = 0; i <= to; ++i) {
    const StageDef& d = stage_table()[i];
    StageResult r;
    r.stage = d.name;
    if (i < from) {
      // Resume: keep what the earlier run recorded for this stage.
      if (earlier.contains(d.name) && earlier[d.name].is_object()) {
        const Json& e = earlier[d.name];
        r.status = e.value("status", "") == "done" || e.value("status", "") == "kept" ? "kept" : "skipped";
        r.seconds = e.value("seconds", 0.0);
        r.figures = e.value("figures", Json::object());
        r.outputs = e.value("outputs", std::vector<std::string>{});
      } else {
        r.status = "skipped";
      }
      st.results.push_back(r);
      continue;
    }
    if (!opt.quiet) std::fprintf(stderr, "[run] stage %s\n", d.name.c_str());
    const auto t0 = std::chrono::steady_clock::now();
    try {
      check_inputs(d);
      r = d.run(ctx);
      r.stage = d.name;
    } catch (const std::exception& e) {
      r.stage = d.name;
      r.status = "failed";
      r.error = e.what();
      r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      st.results.push_back(r);
      st.failure = d.name + ": " + e.what();
      st.total_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_run).count();
      write_run_json(opt, st);
      write_report_safely(ropt);
      throw;
    }
    r.status = "done";
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    st.results.push_back(r);
    st.total_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_run).count();
    write_run_json(opt, st);
    if (!opt.quiet) std::fprintf(stderr, "[run] stage %s done in %.1f s\n", d.name.c_str(), r.seconds);
  }
  write_report_safely(ropt);
  return st.results;
}

}  // namespace pong::tools
