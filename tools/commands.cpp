#include "tools/commands.h"

#include "capture/commands.h"
#include "datasets/commands.h"
#include "datasets/generator/commands.h"
#ifdef PONG_WITH_GRASP
#include "grasp/commands.h"
#endif

namespace pong::tools {

void add_all_commands(CLI::App& app) {
  datasets::add_commands(app);
  capture::add_commands(app);
  datasets::add_dataset_commands(app);
#ifdef PONG_WITH_GRASP
  grasp::add_commands(app);
#endif
  add_run_command(app);
}

}  // namespace pong::tools
