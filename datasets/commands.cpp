#include "datasets/commands.h"

namespace pong::datasets {
void add_commands(CLI::App& app) { (void)app; }
}
