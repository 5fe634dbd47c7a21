// `pong objects ...`: list, build, import and inspect dataset objects.
#pragma once

#include <CLI/CLI.hpp>

namespace pong::datasets {
void add_commands(CLI::App& app);
}
