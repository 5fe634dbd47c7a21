#include "capture/commands.h"

namespace pong::capture {
void add_commands(CLI::App& app) {
  auto* group = app.add_subcommand("capture", "Wrist-camera captures: plan, render, check, undistort");
  group->require_subcommand(1);
  add_io_commands(*group);
}
}  // namespace pong::capture
