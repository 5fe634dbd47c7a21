// `pong reconstruct ...`: fit, render, eval, memory.
#pragma once

#include <CLI/CLI.hpp>

namespace pong::reconstruct {
void add_commands(CLI::App& app);
}
