// `pong dataset generate`: objects x captures from a manifest (datasets/generator/dataset.h).
#pragma once

#include <CLI/CLI.hpp>

namespace pong::datasets {
void add_dataset_commands(CLI::App& app);
}
