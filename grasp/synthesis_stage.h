// The grasp stage as a whole: from a surface folder (the surface stage's output: surface.json,
// mesh.ply, hulls/) or a dataset object (ground truth: builtin name or object folder) to the run
// directory's grasp/ folder (shared/design/pipeline.md):
//
//   grasps.json   format "pong.grasps" v1: the robot (URDF, config, mode, joint names), the object
//                 (source, T_world_object, hulls), the objective and options, and the ranked grasps
//                 (q, contacts with normals/frames/sigmas/curvatures, L_fc, lbar*, Ferrari-Canny, the
//                 independent constraint check, solver status, time, seed)
//   scene.ply     the object and the hand at the best grasp (object frame), coloured
//   preview.png   a render of that scene (capture/renderer.h), when a grasp was found
//   hulls/        the convex pieces used for collisions, when they had to be computed here
// Written through a StagingDir: on any error the earlier folder (or nothing) remains.
//
// Frames: world = robot base frame (fr3_link0); the object rests on the table (top at z = 0) at
// T_world_object = translation object_position_m, rotation yaw about z.
//
// Configuration (JSON; every field optional):
//   {"objective": "pong" | "min_weight" | "ferrari_canny",   default pong
//    "mode": "arm_hand" | "free_hand",                       default arm_hand
//    "grasps": 4, "resamples": 3, "seed": 0,
//    "max_evaluations": 1000,   per SLSQP solve: the deterministic budget
//    "time_limit_s": 5.0,       per solve, wall clock: a safety net (status "time limit"; machine-dependent)
//    "warm_start": "until_feasible" | "converge" | "none",   the min-weight solve before PONG / Ferrari-Canny
//        from a start that is not force closure (synthesis.h SynthesisOptions), default until_feasible
//    "mu": 0.7, "n_s": 4, "K": 8, "nodes": 16, "lbar_min": 0.3, "fingertip_penetration_m": 0.004,
//    "sigma": {"model": "shifted_log" | "paper_log", "k_curv_m": 0.002, "sigma0": 0.1, "epsilon": 1.0},
//    "object_position_m": [0.5, 0, 0], "object_yaw_rad": 0, "table": true,
//    "urdf": "<path>", "robot_config": "<path>",            default datasets/robots/fr3_allegro.*
//    "hand_urdf": "<path>",                                  free_hand mode (default allegro_right.urdf)
//    "pieces": 16, "decomposition": "ours" | "hacd",         when hulls/ must be computed
//    "surface_model": "mesh_sdf" | "density",                a surface folder: grasp on the signed
//        distance of its mesh.ply (default; distance-like at the fingertip centres) or on the density
//    "initial_guess": {"low_approach": "top_down" | "sides", "side_tilt_deg": 30,   grasp/initial_guess.h
//                      "top_down_height_m": 0.10, "standoff_m": 0.05},
//    "support": {"enabled": true, "margin": 0.45},   the support constraint (synthesis_problem.h
//        SupportOptions, ours): ON by default in this stage (kDefaultSupportMargin; the library's
//        SupportOptions default is off); {"enabled": false} switches it off, {"enabled": true} alone
//        takes the default margin,
//    "preview": true, "quiet": false}
#pragma once

#include <filesystem>
#include <string>

#include "datasets/core/json_io.h"
#include "datasets/core/mesh.h"

#include <vector>

namespace pong::grasp {

namespace fs = std::filesystem;

// The stage's support-constraint margin when the config says nothing (c_i >= 0.45: n_z >= -0.23 at mu 0.7).
inline constexpr double kDefaultSupportMargin = 0.45;

// Convex pieces for collision checking from an object mesh: our concavity-driven decomposition
// (surface/concavity_decomposition.h, or HACD) of a copy decimated to `max_faces` (the pieces bound the
// mesh, they need not follow every facet); when decimation breaks the mesh's manifoldness the next,
// finer copy is tried, and finally the full mesh.
std::vector<TriangleMesh> collision_pieces(const TriangleMesh& mesh, int max_pieces = 16,
                                           const std::string& method = "ours", int64_t max_faces = 20000,
                                           Json* how = nullptr);

// Runs the stage; returns the summary figures (grasps, feasible, best L_fc, seconds per feasible
// grasp, ...). Throws InputError / IoError naming the input or config field at fault. "No feasible
// grasp" is not an error: grasps.json records every attempt with its reason and the summary says so.
Json run_grasp_stage(const std::string& input, const fs::path& out_dir, const Json& config);

// Checks a configuration as run_grasp_stage would (unknown fields, types, ranges) without loading or
// solving anything, so a driver can refuse a typo before hours of upstream work. Throws InputError.
void check_grasp_config(const Json& config, const std::string& source = "grasp config");

}  // namespace pong::grasp
