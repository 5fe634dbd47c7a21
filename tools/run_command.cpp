// `pong run`: the end-to-end driver (tools/driver.h) as a command.
#include <cstdio>
#include <memory>

#include "datasets/core/error.h"
#include "datasets/core/json_io.h"
#include "tools/commands.h"
#include "tools/driver.h"

namespace pong::tools {

void add_run_command(CLI::App& app) {
  struct Args {
    RunOptions options;
    std::string run_dir = "runs/default", config, object, capture_from;
    long seed = -1;
  };
  auto a = std::make_shared<Args>();
  auto* c = app.add_subcommand("run", "Run the pipeline end to end into one run directory (default object: teacup)");
  c->add_option("-o,--out", a->run_dir, "Run directory")->capture_default_str();
  c->add_option("-c,--config", a->config, "Run configuration (JSON, see tools/driver.h)");
  c->add_option("--object", a->object, "Builtin object or object folder to capture synthetically");
  c->add_option("--capture", a->capture_from, "Start from this existing capture (transforms.json or folder)");
  c->add_option("--seed", a->seed, "Seed for every random choice");
  c->add_option("--from", a->options.from_stage, "First stage to run (earlier stages' files must exist)")
      ->capture_default_str();
  c->add_option("--to", a->options.to_stage, "Last stage to run (default: the last available)");
  c->add_flag("-q,--quiet", a->options.quiet, "No progress output");
  c->callback([a] {
    RunOptions o = a->options;
    o.run_dir = a->run_dir;
    if (!a->config.empty()) {
      o.config = JsonReader::from_file(a->config).raw();
      o.config_file = a->config;
      if (!o.config.is_object()) throw InputError(a->config + ": expected a JSON object");
    }
    if (!a->object.empty()) o.config["object"] = a->object;
    if (!a->capture_from.empty()) o.config["capture_from"] = a->capture_from;
    if (a->seed >= 0) o.config["seed"] = a->seed;
    const auto results = run_pipeline(o);
    std::printf("run %s:\n", o.run_dir.c_str());
    for (const auto& r : results) {
      std::printf("  %-12s %-8s %6.2f s  %s\n", r.stage.c_str(), r.status.c_str(), r.seconds, r.figures.dump().c_str());
      for (const auto& p : r.outputs) std::printf("               wrote %s\n", p.c_str());
    }
    std::printf("  summary: %s\n", (o.run_dir / "run.json").c_str());
  });
}

}  // namespace pong::tools
