#include "capture/commands.h"

namespace pong::capture {
void add_io_commands(CLI::App& capture_group) { (void)capture_group; }
}
