// `pong surface extract | decompose | query`: the surface stage's command-line interface.
#pragma once

#include <CLI/CLI.hpp>

namespace pong::surface {
// Adds the `surface` group to the `pong` application.
void add_commands(CLI::App& app);
}  // namespace pong::surface
