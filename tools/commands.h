// Registers every stage's subcommands on the `pong` app (implemented in tools/commands.cpp).
#pragma once

#include <CLI/CLI.hpp>

namespace pong::tools {
void add_all_commands(CLI::App& app);
// `pong run`: the end-to-end driver (tools/run_command.cpp).
void add_run_command(CLI::App& app);
}
