// `pong execute ...`: simulate a grasp's pick in MuJoCo, plan and export the pick trajectory.
//   pong execute simulate --grasps <grasps.json> [--rank 0] [--pieces <hulls dir>] [--ground-truth]
//                         [--object <name|dir> | --mass-kg M | --density D] --out <dir> [--perturb]
//                         [--frequency fx,fy,fz] [--amplitude A] [--lift H] [--kp K] [--seed S]
//                         [--frames] [--options <json>]
//   pong execute trajectory --grasps <grasps.json> [--rank 0] [--pieces <dir>] --out <dir> [--rate 100]
//   pong execute run <run dir> [--grasps F] [--count N | --all] [--pieces DIR|grasp] [--ground-truth]
//                    [--object NAME] [--mass-kg M] [--no-perturbed] [--no-frames] [--no-trajectory] [--config JSON]
#pragma once

#include <CLI/CLI.hpp>

namespace pong::execute {
void add_commands(CLI::App& app);
}
