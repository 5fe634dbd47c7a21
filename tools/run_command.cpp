#include "tools/commands.h"

namespace pong::tools {
void add_run_command(CLI::App& app) { (void)app; }
}
