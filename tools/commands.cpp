#include "tools/commands.h"

#include "capture/commands.h"
#include "datasets/commands.h"
#include "datasets/generator/commands.h"
// Later stages are compiled in when their libraries exist (tools/CMakeLists.txt defines PONG_WITH_*).
#ifdef PONG_WITH_RECONSTRUCT
#include "reconstruct/commands.h"
#endif
#ifdef PONG_WITH_SURFACE
#include "surface/commands.h"
#endif
#ifdef PONG_WITH_GRASP
#include "grasp/commands.h"
#endif
#ifdef PONG_WITH_EXECUTE
#include "execute/commands.h"
#endif

namespace pong::tools {

void add_all_commands(CLI::App& app) {
  datasets::add_commands(app);
  capture::add_commands(app);
  datasets::add_dataset_commands(app);
#ifdef PONG_WITH_RECONSTRUCT
  reconstruct::add_commands(app);
#endif
#ifdef PONG_WITH_SURFACE
  surface::add_commands(app);
#endif
#ifdef PONG_WITH_GRASP
  grasp::add_commands(app);
#endif
#ifdef PONG_WITH_EXECUTE
  execute::add_commands(app);
#endif
  add_run_command(app);
}

}  // namespace pong::tools
