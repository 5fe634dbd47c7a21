// The execute stage's entry points: one simulated pick of a grasp from a grasp file (what
// `pong execute simulate` runs) and the driver's stage function.
//
// Outputs of simulate_grasp_file (into out_dir, atomically per file):
//   sim.json     {"format":"pong.sim","version":1, "grasps": <file>, "rank", "pieces": <dir>,
//                 "pieces_source": "ground_truth"|"reconstructed"|"given", "object_mass_kg", "mass_source",
//                 "seed", "settings": PickupOptions::to_json(),
//                 "squeeze": {"depth_m", "mode", "depths_m", "stiffness_per_kp", "net_force_per_kp" (the spring
//                             model's net push sum k_i d_i n_i / K_p, squeeze.h), "no_downward_push", "tip_centres_world_m", "tip_targets_world_m", "q_star_hand", "q_new_hand",
//                             "ik_residual_m", "ik_converged", and in holding mode "holding": {"solved", "holds",
//                             "friction_reserve_N", "forces_world_N", "normal_forces_N", "total_normal_force_N",
//                             "mass_kg", "com_world_m"} (holding_forces.h)},
//                 "result": PickupResult::to_json() (success, reason, failure_time_s, object trajectory, ...),
//                 "timing": {"wall_s", "realtime_factor"}}   (timing is the only non-deterministic field)
//   model.xml    the generated MJCF (open it in MuJoCo's `simulate` viewer)
//   frames/      frame_XXXXX_ms.png when frames are requested
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "datasets/core/json_io.h"
#include "execute/simulation.h"
#include "execute/trajectory.h"

namespace pong::execute {

namespace fs = std::filesystem;

struct SimulateRequest {
  fs::path grasps;                 // grasps.json
  RobotFiles robot_files;          // replace the file's recorded robot.urdf / robot.config (grasp_input.h)
  int rank = 0;
  fs::path pieces;                 // convex pieces folder; empty = the grasp file's object.hulls
  std::string pieces_source = "given";  // recorded: "ground_truth" when the pieces are the true object's
  std::string object;              // builtin name or object folder: its mass (optional)
  std::optional<double> mass_kg;   // overrides the object's mass
  std::string mass_source;         // recorded with a given mass_kg (empty: "given")
  double density_kg_m3 = 500;      // when neither: density x the pieces' summed volume
  PickupOptions options;
  bool frames = false;
  int frame_width = 640, frame_height = 480;
};

// Runs one simulated pick and writes sim.json (+ model.xml, frames/) into out_dir; returns sim.json's content.
// Errors: IoError for missing files, InputError for bad grasp files / options (one line naming the field).
Json simulate_grasp_file(const SimulateRequest& request, const fs::path& out_dir, PickupResult* result = nullptr);

// Plans, checks and exports the pick trajectory of an arm_hand grasp into out_dir (trajectory.csv / .json);
// returns the check. Throws InputError for a free_hand grasp file, NumericalError when planning fails.
struct TrajectoryRequest {
  fs::path grasps;
  RobotFiles robot_files;          // as SimulateRequest
  int rank = 0;
  fs::path pieces;                 // empty = the grasp file's object.hulls
  SqueezeSpec squeeze;             // q_new: eq. 14 (uniform 1 cm), balanced depths or holding forces (squeeze.h;
                                   // holding needs squeeze.mass_kg > 0, its centre of mass comes from the pieces)
  double hand_rate_hz = 100;
  TrajectoryOptions options;
};
Json plan_trajectory_file(const TrajectoryRequest& request, const fs::path& out_dir);

// Which feasible grasps the stage simulates first: the grasp file's rank (L_fc) order, or a predicted hold,
// the vertical capacity of squeeze.h at the lift start (>= capacity_threshold first, in rank order, then the
// rest by capacity): `static_capacity` from the spring model (N_i = K_p k_i d_i, no simulation),
// `squeeze_capacity` from the fingertip forces at the end of a simulation of the squeeze phase alone.
enum class ExecuteOrder { Rank, StaticCapacity, SqueezeCapacity };
const char* execute_order_name(ExecuteOrder o);            // "rank", "static_capacity", "squeeze_capacity"
ExecuteOrder parse_execute_order(const std::string& name);  // InputError naming the value

// The predicted hold of one grasp for `order` (StaticCapacity or SqueezeCapacity; deterministic).
double predicted_capacity(const SimulateRequest& request, const GraspsFile& file, const GraspRecord& grasp,
                          const std::vector<TriangleMesh>& pieces, ExecuteOrder order);

// The driver's stage: reads run_dir/grasp/grasps.json and run_dir/surface/hulls (or config "pieces": a
// ground-truth decomposition, then pieces_source "ground_truth"), simulates the top `grasps` feasible grasps
// (default 1) unperturbed and perturbed, writes run_dir/execute/ (sim.json with every run + success rates,
// per-run folders, frames of the first simulated grasp unperturbed, and trajectory.csv/.json when the grasp is ArmHand), and
// returns the figures for run.json. Config keys (all optional): grasps, pieces, pieces_source, object,
// mass_kg, density_kg_m3, robot_urdf / robot_config (replace the grasp file's robot files), frames (true), trajectory (true), pickup {PickupOptions keys}, order ("rank" |
// "static_capacity" | "squeeze_capacity", default squeeze_capacity), capacity_threshold (3). The summary records the order, and for
// the capacity orders each grasp's predicted capacity and the executed (first) rank.
Json run_execute_stage(const fs::path& run_dir, const Json& config);

// Checks a configuration as run_execute_stage would (unknown fields, types, ranges) without reading
// any file, so the driver can refuse a typo before the upstream stages run. Throws InputError.
void check_execute_config(const Json& config, const std::string& source = "execute config");

}  // namespace pong::execute
