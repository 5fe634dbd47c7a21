// `pong capture ...`: plan, render (synthetic), check, undistort.
#pragma once

#include <CLI/CLI.hpp>

namespace pong::capture {
void add_commands(CLI::App& app);
// Registered by capture/io_commands.cpp on the `capture` group: check, undistort, info.
void add_io_commands(CLI::App& capture_group);
}
