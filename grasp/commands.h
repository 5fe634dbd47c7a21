// `pong grasp ...`: grasp metrics on the command line.
//   pong grasp eval <grasps.json> [--out metrics.json] [--mu M] [--n-s N] [--K K] [--nodes Q]
//                   [--sigma S] [--gradient] [--mc-samples N] [--seed S]
// Evaluates l*, lbar*, force closure, Ferrari-Canny (L1), the PONG bound L_fc (and optionally its
// gradient and a Monte Carlo P_fc) for grasps given as JSON (schema in grasp/grasp_json.h), prints a
// table and writes every metric to --out atomically.
#pragma once

#include <CLI/CLI.hpp>

namespace pong::grasp {
void add_commands(CLI::App& app);
}
