#include "execute/commands.h"

#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "datasets/core/error.h"
#include "datasets/core/json_io.h"
#include "datasets/core/text.h"
#include "execute/execute_stage.h"

namespace pong::execute {
namespace {

// A copied run folder's grasp file names robot files of the machine that planned it (grasp_input.h RobotFiles).
void add_robot_file_options(CLI::App* c, std::string& urdf, std::string& config) {
  c->add_option("--robot-urdf", urdf, "robot URDF replacing the grasp file's robot.urdf (same joints; for a copied run folder)");
  c->add_option("--robot-config", config, "robot config JSON replacing the grasp file's robot.config");
}

struct SimArgs {
  std::string grasps, pieces, object, out, options_file, frequency, robot, robot_urdf, robot_config;
  int rank = 0;
  bool ground_truth = false, perturb = false, frames = false;
  std::optional<double> mass_kg, density, amplitude, lift, kp, squeeze_depth;
  std::string squeeze_mode;
  uint64_t seed = 0;
  int width = 640, height = 480;
};

void add_simulate(CLI::App& group) {
  auto a = std::make_shared<SimArgs>();
  auto* c = group.add_subcommand(
      "simulate",
      "Simulate the pick of one grasp in MuJoCo (squeeze 1 cm in by eq. 14 + IK, P control eq. 15, lift, optional "
      "shaky pickup) and score it with FRoGGeR's test; writes <out>/sim.json, model.xml, frames/");
  c->add_option("--grasps", a->grasps, "grasps.json (format pong.grasps v1)")->required();
  add_robot_file_options(c, a->robot_urdf, a->robot_config);
  c->add_option("--rank", a->rank, "rank of the grasp to simulate")->capture_default_str();
  c->add_option("--pieces", a->pieces, "convex pieces folder (default: the grasp file's object.hulls)");
  c->add_flag("--ground-truth", a->ground_truth,
              "record the pieces as the ground-truth object's (a grasp planned on the reconstruction, evaluated on the truth)");
  c->add_option("--object", a->object, "builtin object name or object folder (its mass)");
  c->add_option("--mass-kg", a->mass_kg, "object mass (overrides --object)");
  c->add_option("--density", a->density, "kg/m^3 x the pieces' volume when no mass or object is given (default 500)");
  c->add_option("--out", a->out, "output folder")->required();
  c->add_flag("--perturb", a->perturb, "shaky pickup: 3 cm sinusoidal perturbations of the wrist path");
  c->add_option("--frequency", a->frequency, "perturbation frequencies fx,fy,fz in Hz (default 2.5,2.0,1.5)");
  c->add_option("--amplitude", a->amplitude, "perturbation amplitude in m (default 0.03)");
  c->add_option("--lift", a->lift, "lift height in m (default 0.2)");
  c->add_option("--kp", a->kp, "hand joint P gain in N m/rad (eq. 15 K_p, default 3)");
  c->add_option("--squeeze-depth", a->squeeze_depth, "eq. 14 squeeze depth in m (default 0.01)");
  c->add_option("--squeeze-mode", a->squeeze_mode,
                "holding (default: set-points whose forces carry the weight with the largest friction reserve), uniform "
                "(eq. 14, the paper's 1 cm) or balanced (per-finger depths whose net push has no downward part)");
  c->add_option("--robot", a->robot,
                "what is simulated: arm_hand (FR3 + Allegro, joint impedance), hand (the hand on a welded free palm) or "
                "auto (arm_hand for arm_hand grasps; default)");
  c->add_option("--seed", a->seed, "seed of the perturbation phases (0 = the grasp's seed)")->capture_default_str();
  c->add_flag("--frames", a->frames, "render PNG frames of the pick (headless OSMesa)");
  c->add_option("--width", a->width, "frame width")->capture_default_str();
  c->add_option("--height", a->height, "frame height")->capture_default_str();
  c->add_option("--options", a->options_file, "JSON file of pickup options (keys of sim.json's settings)");
  c->callback([a] {
    SimulateRequest rq;
    rq.grasps = a->grasps;
    rq.robot_files = {a->robot_urdf, a->robot_config};
    rq.rank = a->rank;
    rq.pieces = a->pieces;
    rq.pieces_source = a->ground_truth ? "ground_truth" : "given";
    rq.object = a->object;
    rq.mass_kg = a->mass_kg;
    if (a->density) rq.density_kg_m3 = *a->density;
    if (!a->options_file.empty()) rq.options = PickupOptions::from_json(JsonReader::from_file(a->options_file).raw());
    rq.options.perturb = a->perturb || rq.options.perturb;
    if (!a->frequency.empty()) {
      const std::vector<double> f = parse_number_list(a->frequency, "--frequency");
      if (f.size() != 3) throw InputError("--frequency: expected fx,fy,fz (3 numbers)");
      rq.options.perturb_frequency_hz = {f[0], f[1], f[2]};
    }
    if (a->amplitude) rq.options.perturb_amplitude_m = *a->amplitude;
    if (a->lift) rq.options.lift_height_m = *a->lift;
    if (a->kp) rq.options.model.kp_hand = *a->kp;
    if (a->squeeze_depth) rq.options.squeeze_depth_m = *a->squeeze_depth;
    if (!a->squeeze_mode.empty()) rq.options.squeeze_mode = parse_squeeze_mode(a->squeeze_mode);
    if (!a->robot.empty()) rq.options.robot = parse_sim_robot(a->robot);
    rq.options.seed = a->seed;
    rq.options.check();
    rq.frames = a->frames;
    rq.frame_width = a->width;
    rq.frame_height = a->height;
    PickupResult r;
    simulate_grasp_file(rq, a->out, &r);
    std::printf("rank %d %s %s: %s%s%s in %.2f simulated s (%.1fx real time) -> %s/sim.json\n", a->rank, r.robot.c_str(),
                rq.options.perturb ? "perturbed" : "unperturbed", r.success ? "held, " : "FAILED: ",
                r.success ? "" : (r.reason + " at t = " + std::to_string(r.failure_time_s) + " s, ").c_str(), r.detail.c_str(),
                r.simulated_s, r.wall_s > 0 ? r.simulated_s / r.wall_s : 0.0, a->out.c_str());
  });
}

struct TrajArgs {
  std::string grasps, pieces, out, robot_urdf, robot_config;
  int rank = 0;
  double rate = 100, hand_rate = 100, velocity_scale = 0.4, lift = 0.2, backoff = 0.1, planning_time = 5;
  uint64_t seed = 1;
  std::string squeeze_mode = "uniform";
  std::optional<double> mass_kg;
};

void add_trajectory(CLI::App& group) {
  auto a = std::make_shared<TrajArgs>();
  auto* c = group.add_subcommand(
      "trajectory",
      "Plan the pick of an arm_hand grasp (home -> pre-grasp -> approach -> close -> squeeze -> lift; OMPL RRTConnect "
      "with FCL distances, trapezoidal time parameterisation), check it independently and write "
      "<out>/trajectory.csv and trajectory.json (ROS JointTrajectory + Allegro joint_cmd stream)");
  c->add_option("--grasps", a->grasps, "grasps.json (format pong.grasps v1, mode arm_hand)")->required();
  add_robot_file_options(c, a->robot_urdf, a->robot_config);
  c->add_option("--rank", a->rank, "rank of the grasp")->capture_default_str();
  c->add_option("--pieces", a->pieces, "convex pieces folder (default: the grasp file's object.hulls)");
  c->add_option("--out", a->out, "output folder")->required();
  c->add_option("--rate", a->rate, "arm trajectory samples per second")->capture_default_str();
  c->add_option("--hand-rate", a->hand_rate, "Allegro joint_cmd stream rate (Hz)")->capture_default_str();
  c->add_option("--velocity-scale", a->velocity_scale, "fraction of the URDF velocity limits")->capture_default_str();
  c->add_option("--lift", a->lift, "lift height (m)")->capture_default_str();
  c->add_option("--backoff", a->backoff, "pre-grasp back-off along the approach (m)")->capture_default_str();
  c->add_option("--planning-time", a->planning_time, "RRTConnect budget (s)")->capture_default_str();
  c->add_option("--seed", a->seed, "OMPL seed")->capture_default_str();
  c->add_option("--squeeze-mode", a->squeeze_mode,
                "the squeeze set-points q_new: uniform (eq. 14), balanced or holding (needs --mass-kg); the execute "
                "stage passes its simulated mode (default holding)")
      ->capture_default_str();
  c->add_option("--mass-kg", a->mass_kg, "object mass, for --squeeze-mode holding");
  c->callback([a] {
    TrajectoryRequest rq;
    rq.squeeze.mode = parse_squeeze_mode(a->squeeze_mode);
    if (a->mass_kg) rq.squeeze.mass_kg = *a->mass_kg;
    rq.grasps = a->grasps;
    rq.robot_files = {a->robot_urdf, a->robot_config};
    rq.rank = a->rank;
    rq.pieces = a->pieces;
    rq.hand_rate_hz = a->hand_rate;
    rq.options.rate_hz = a->rate;
    rq.options.velocity_scale = a->velocity_scale;
    rq.options.lift_m = a->lift;
    rq.options.backoff_m = a->backoff;
    rq.options.planning_time_s = a->planning_time;
    rq.options.seed = a->seed;
    const Json j = plan_trajectory_file(rq, a->out);
    std::printf("trajectory: %.2f s, %zu samples, planned in %.2f s, check %s -> %s/trajectory.csv, trajectory.json\n",
                j["duration_s"].get<double>(), j["samples"].get<size_t>(), j["planning_s"].get<double>(),
                j["check"]["ok"].get<bool>() ? "ok" : "FAILED", a->out.c_str());
    if (!j["check"]["ok"].get<bool>())
      throw NumericalError("trajectory check failed: " + j["check"]["violations"][0].get<std::string>());
  });
}


struct RunArgs {
  std::string run_dir, grasps, pieces, pieces_source, object, config_file, robot, robot_urdf, robot_config;
  int count = 1;
  bool all = false, ground_truth = false, no_perturbed = false, no_frames = false, no_trajectory = false;
  std::optional<double> mass_kg, kp, squeeze_depth;
  std::string squeeze_mode, order;
};

// The driver's execute stage (run_execute_stage) on a folder laid out like a run directory
// (RUN/grasp/grasps.json, RUN/surface/hulls), for the dataset evaluation (tools/eval): the flags are
// the stage's config keys; --config gives the rest (e.g. "pickup").
void add_run(CLI::App& group) {
  auto a = std::make_shared<RunArgs>();
  auto* c = group.add_subcommand(
      "run",
      "Run the execute stage on a run folder: simulate the top N feasible grasps of RUN/grasp/grasps.json unperturbed and "
      "perturbed (and plan the best one's trajectory); writes RUN/execute/sim.json with the success rates");
  c->add_option("run", a->run_dir, "run folder (RUN/grasp/grasps.json; pieces default RUN/surface/hulls)")->required();
  c->add_option("--grasps", a->grasps, "grasp file instead of RUN/grasp/grasps.json");
  add_robot_file_options(c, a->robot_urdf, a->robot_config);
  c->add_option("--count", a->count, "simulate the N best feasible grasps")->capture_default_str();
  c->add_flag("--all", a->all, "simulate every feasible grasp (overrides --count)");
  c->add_option("--pieces", a->pieces,
                "convex pieces to simulate ('grasp' = the grasp file's object.hulls, the pieces the grasp was planned on)");
  c->add_flag("--ground-truth", a->ground_truth, "record the pieces as the true object's (pieces_source ground_truth)");
  c->add_option("--pieces-source", a->pieces_source, "recorded pieces_source (default: ground_truth with --ground-truth, else given)");
  c->add_option("--object", a->object, "builtin object name or object folder (its mass)");
  c->add_option("--mass-kg", a->mass_kg, "object mass (overrides --object)");
  c->add_flag("--no-perturbed", a->no_perturbed, "unperturbed simulations only");
  c->add_flag("--no-frames", a->no_frames, "no rendered frames");
  c->add_flag("--no-trajectory", a->no_trajectory, "no pick trajectory");
  c->add_option("--kp", a->kp, "hand joint P gain in N m/rad (pickup.model.kp_hand)");
  c->add_option("--squeeze-depth", a->squeeze_depth, "eq. 14 squeeze depth in m (pickup.squeeze_depth_m)");
  c->add_option("--squeeze-mode", a->squeeze_mode, "holding (default), uniform (eq. 14) or balanced (pickup.squeeze_mode)");
  c->add_option("--order", a->order,
                "which feasible grasps first: rank (L_fc), static_capacity or squeeze_capacity (predicted hold, default)");
  c->add_option("--robot", a->robot, "auto | arm_hand | hand (pickup.robot)");
  c->add_option("--config", a->config_file, "JSON file of execute config keys (execute/execute_stage.h); flags override it");
  c->callback([a] {
    Json cfg = a->config_file.empty() ? Json::object() : JsonReader::from_file(a->config_file).raw();
    if (!cfg.is_object()) throw InputError(a->config_file + ": expected a JSON object of execute config keys");
    if (!a->grasps.empty()) cfg["grasps"] = a->grasps;
    if (!a->robot_urdf.empty()) cfg["robot_urdf"] = a->robot_urdf;
    if (!a->robot_config.empty()) cfg["robot_config"] = a->robot_config;
    if (a->count < 1) throw InputError("--count: must be >= 1 (got " + std::to_string(a->count) + ")");
    // --all: every grasp of the file is a candidate; the stage keeps the feasible ones.
    cfg["count"] = a->all ? 1000000 : a->count;
    if (!a->pieces.empty()) cfg["pieces"] = a->pieces == "grasp" ? std::string() : a->pieces;
    if (!a->pieces_source.empty()) cfg["pieces_source"] = a->pieces_source;
    else if (a->ground_truth) cfg["pieces_source"] = "ground_truth";
    if (!a->object.empty()) cfg["object"] = a->object;
    if (a->mass_kg) cfg["mass_kg"] = *a->mass_kg;
    if (a->no_perturbed) cfg["perturbed"] = false;
    if (a->no_frames) cfg["frames"] = false;
    if (a->no_trajectory) cfg["trajectory"] = false;
    if (a->kp) cfg["pickup"]["model"]["kp_hand"] = *a->kp;
    if (a->squeeze_depth) cfg["pickup"]["squeeze_depth_m"] = *a->squeeze_depth;
    if (!a->squeeze_mode.empty()) cfg["pickup"]["squeeze_mode"] = a->squeeze_mode;
    if (!a->order.empty()) cfg["order"] = a->order;
    if (!a->robot.empty()) cfg["pickup"]["robot"] = a->robot;
    const Json f = run_execute_stage(a->run_dir, cfg);
    if (f.value("skipped", false)) {
      std::printf("execute: skipped: %s\n", f["reason"].get<std::string>().c_str());
      return;
    }
    auto rate = [&](const char* k) { return f[k].is_number() ? f[k].get<double>() : -1.0; };
    std::printf("execute: %d grasps simulated on %s pieces: success unperturbed %.3f, perturbed %.3f (%.1fx real time) -> %s/execute/sim.json\n",
                f["simulated_grasps"].get<int>(), f["pieces_source"].get<std::string>().c_str(), rate("success_rate_unperturbed"),
                rate("success_rate_perturbed"), f["realtime_factor"].get<double>(), a->run_dir.c_str());
  });
}

}  // namespace

void add_commands(CLI::App& app) {
  auto* group = app.add_subcommand("execute", "Execute a grasp: MuJoCo pickup simulation, pick trajectory and export");
  group->require_subcommand(1);
  add_simulate(*group);
  add_trajectory(*group);
  add_run(*group);
}

}  // namespace pong::execute
