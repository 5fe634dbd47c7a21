// `pong run` (the end-to-end driver, tools/driver.h) and `pong report` (tools/report.h) as commands.
#include <cstdio>
#include <memory>

#include "datasets/core/error.h"
#include "datasets/core/json_io.h"
#include "tools/commands.h"
#include "tools/driver.h"
#include "tools/report.h"

namespace pong::tools {
namespace {

void add_report(CLI::App& app) {
  auto dir = std::make_shared<std::string>();
  auto* c = app.add_subcommand("report", "Regenerate <run_dir>/report.html (self-contained HTML) from a run directory");
  c->add_option("run_dir", *dir, "Run directory (with run.json)")->required();
  c->callback([dir] { std::printf("wrote %s\n", write_report(*dir).c_str()); });
}

}  // namespace

void add_run_command(CLI::App& app) {
  struct Args {
    RunOptions options;
    std::string run_dir = "runs/default", config, object, capture_from;
    std::vector<std::string> sets;
    long seed = -1;
    bool no_report = false, print_config = false;
  };
  auto a = std::make_shared<Args>();
  auto* c = app.add_subcommand("run", "Run the pipeline end to end into one run directory (default object: teacup): "
                                      "capture -> reconstruct -> surface (-> grasp -> execute when built), then report.html");
  c->add_option("-o,--out", a->run_dir, "Run directory")->capture_default_str();
  c->add_option("-c,--config", a->config, "Run configuration (JSON, sections per stage; see tools/driver.h)");
  c->add_option("--set", a->sets, "Override one field: section.field=value, e.g. reconstruct.resolution=64 (repeatable)");
  c->add_option("--object", a->object, "Builtin object or object folder to capture synthetically");
  c->add_option("--capture", a->capture_from, "Use this existing capture (transforms.json or folder), e.g. a real one");
  c->add_option("--seed", a->seed, "Seed for every random choice");
  c->add_option("--from", a->options.from_stage, "First stage to run (earlier stages' files must exist: resume)")
      ->capture_default_str();
  c->add_option("--to", a->options.to_stage, "Last stage to run (default: the last available)");
  c->add_flag("--no-report", a->no_report, "Do not write report.html");
  c->add_flag("--print-config", a->print_config, "Print the resolved configuration (defaults + config + overrides) and exit");
  c->add_flag("-q,--quiet", a->options.quiet, "No progress output");
  c->callback([a] {
    RunOptions o = a->options;
    o.run_dir = a->run_dir;
    o.write_report = !a->no_report;
    if (!a->config.empty()) {
      o.config = JsonReader::from_file(a->config).raw();
      o.config_file = a->config;
      if (!o.config.is_object()) throw InputError(a->config + ": expected a JSON object");
    }
    for (const auto& s : a->sets) apply_override(o.config, s);
    if (!a->object.empty()) o.config["object"] = a->object;
    if (!a->capture_from.empty()) o.config["capture_from"] = a->capture_from;
    if (a->seed >= 0) o.config["seed"] = a->seed;
    if (a->print_config) {
      std::printf("%s\n", resolve_config(o).dump(2).c_str());
      return;
    }
    const auto results = run_pipeline(o);
    std::printf("run %s:\n", o.run_dir.c_str());
    for (const auto& r : results) {
      std::printf("  %-12s %-8s %7.2f s  %s\n", r.stage.c_str(), r.status.c_str(), r.seconds, r.figures.dump().c_str());
      if (r.status == "done")
        for (const auto& p : r.outputs) std::printf("               wrote %s\n", p.c_str());
    }
    std::printf("  summary: %s\n", (o.run_dir / "run.json").c_str());
    if (o.write_report) std::printf("  report:  %s\n", (o.run_dir / "report.html").c_str());
  });
  add_report(app);
}

}  // namespace pong::tools
