#include "datasets/generator/commands.h"

#include <cstdio>
#include <memory>

#include "datasets/core/error.h"
#include "datasets/generator/dataset.h"

namespace pong::datasets {

void add_dataset_commands(CLI::App& app) {
  auto* group = app.add_subcommand("dataset", "Datasets: objects x synthetic captures from a manifest");
  group->require_subcommand(1);
  struct Args {
    std::string manifest, out;
    GenerateOptions options;
  };
  auto a = std::make_shared<Args>();
  auto* c = group->add_subcommand("generate", "Generate (or resume) a dataset described by a manifest file");
  c->add_option("manifest", a->manifest, "Manifest JSON (e.g. datasets/manifests/sim5.json)")->required();
  c->add_option("-o,--out", a->out, "Output dataset folder")->required();
  c->add_flag("--force", a->options.force, "Regenerate items that are already done");
  c->add_option("--only", a->options.only, "Only these objects (repeatable)");
  c->add_flag("-q,--quiet", a->options.quiet, "No progress output");
  c->callback([a] {
    const Manifest m = read_manifest(a->manifest);
    const auto records = generate_dataset(m, a->out, a->options);
    int done = 0, skipped = 0, failed = 0;
    for (const auto& r : records) {
      if (r.status == "done") ++done;
      else if (r.status == "skipped") ++skipped;
      else ++failed;
      if (r.status == "failed") std::printf("failed  %s / %s: %s\n", r.object.c_str(), r.capture.c_str(), r.reason.c_str());
    }
    std::printf("dataset '%s' in %s: %d generated, %d already done, %d failed (index: %s/dataset.json)\n",
                m.name.c_str(), a->out.c_str(), done, skipped, failed, a->out.c_str());
    if (failed > 0) throw InputError(std::to_string(failed) + " dataset item(s) failed (see above)");
  });
}

}  // namespace pong::datasets
