#include "execute/execute_stage.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "datasets/core/error.h"
#include "datasets/core/files.h"
#include "datasets/object.h"
#include "execute/squeeze.h"
#include "execute/trajectory_export.h"

namespace pong::execute {
namespace {

Json vecs_json(const std::vector<Eigen::Vector3d>& v) {
  Json a = Json::array();
  for (const auto& x : v) a.push_back({x.x(), x.y(), x.z()});
  return a;
}

double pieces_volume(const std::vector<TriangleMesh>& pieces) {
  double total = 0;
  for (const TriangleMesh& m : pieces) {
    double v = 0;
    for (Eigen::Index f = 0; f < m.num_faces(); ++f)
      v += Eigen::Vector3d(m.vertices.row(m.faces(f, 0))).dot(
               Eigen::Vector3d(m.vertices.row(m.faces(f, 1))).cross(Eigen::Vector3d(m.vertices.row(m.faces(f, 2))))) / 6.0;
    total += std::abs(v);
  }
  return total;
}

}  // namespace

Json simulate_grasp_file(const SimulateRequest& rq, const fs::path& out_dir, PickupResult* result_out) {
  require_file(rq.grasps, "grasp file");
  const GraspsFile file = read_grasps_file(rq.grasps);
  const GraspRecord& g = grasp_by_rank(file, rq.rank);
  fs::path pieces_dir = rq.pieces;
  if (pieces_dir.empty()) {
    if (!file.hulls) throw InputError(rq.grasps.string() + ": object.hulls: null and no pieces folder given (--pieces)");
    pieces_dir = *file.hulls;
  }
  std::vector<TriangleMesh> pieces = load_convex_pieces(pieces_dir);
  double mass = 0;
  std::string mass_source;
  if (rq.mass_kg) {
    if (!(*rq.mass_kg > 0) || !std::isfinite(*rq.mass_kg)) throw InputError("mass_kg: must be finite and > 0");
    mass = *rq.mass_kg;
    mass_source = "given";
  } else if (!rq.object.empty()) {
    mass = datasets::resolve_object(rq.object).mass_kg;
    mass_source = "object " + rq.object;
  } else {
    if (!(rq.density_kg_m3 > 0) || !std::isfinite(rq.density_kg_m3)) throw InputError("density_kg_m3: must be finite and > 0");
    mass = rq.density_kg_m3 * pieces_volume(pieces);
    mass_source = "density " + std::to_string(rq.density_kg_m3) + " kg/m^3 x summed piece volume";
  }
  PickupOptions options = rq.options;
  if (options.seed == 0) options.seed = g.seed;  // 0 = the grasp's own seed
  std::unique_ptr<grasp::RobotModel> hand;
  const PreparedGrasp p = prepare_grasp(file, g, std::move(pieces), mass, options.squeeze_depth_m, hand);

  fs::create_directories(out_dir);
  const std::string xml = pickup_mjcf(p.scene, options);
  write_file_atomic(out_dir / "model.xml", xml);
  FrameRequest fr;
  if (rq.frames) {
    const double tl = options.squeeze_duration_s;
    fr.times_s = {0.0, tl, tl + 0.5 * options.lift_duration_s, tl + options.lift_duration_s, options.total_duration_s()};
    fr.dir = out_dir / "frames";
    fr.width = rq.frame_width;
    fr.height = rq.frame_height;
    fs::remove_all(fr.dir);
    fs::create_directories(fr.dir);
  }
  const PickupResult r = simulate_pickup(p.scene, options, rq.frames ? &fr : nullptr);
  Json j = {{"format", "pong.sim"},
            {"version", 1},
            {"grasps", rq.grasps.string()},
            {"rank", rq.rank},
            {"L_fc", std::isfinite(g.L_fc) ? Json(g.L_fc) : Json(nullptr)},
            {"pieces", pieces_dir.string()},
            {"pieces_source", rq.pieces_source},
            {"object_mass_kg", mass},
            {"mass_source", mass_source},
            {"seed", options.seed},
            {"settings", options.to_json()},
            {"squeeze",
             {{"depth_m", p.squeeze.depth_m},
              {"tip_centres_world_m", vecs_json(p.squeeze.tip_centres_world)},
              {"tip_targets_world_m", vecs_json(p.squeeze.tip_targets_world)},
              {"q_star_hand", to_json_vector(p.scene.q_hand_star)},
              {"q_new_hand", to_json_vector(p.scene.q_hand_new)},
              {"ik_residual_m", p.squeeze.ik.residual_m},
              {"ik_converged", p.squeeze.ik.converged}}},
            {"result", r.to_json()},
            {"timing", {{"wall_s", r.wall_s}, {"realtime_factor", r.wall_s > 0 ? r.simulated_s / r.wall_s : 0.0}}}};
  write_json_atomic(out_dir / "sim.json", j);
  if (result_out) *result_out = r;
  return j;
}

}  // namespace pong::execute

namespace pong::execute {

Json plan_trajectory_file(const TrajectoryRequest& rq, const fs::path& out_dir) {
  require_file(rq.grasps, "grasp file");
  const GraspsFile file = read_grasps_file(rq.grasps);
  if (file.mode != grasp::RobotMode::ArmHand)
    throw InputError(rq.grasps.string() + ": robot.mode: the pick trajectory needs an arm_hand grasp (this file is free_hand)");
  const GraspRecord& g = grasp_by_rank(file, rq.rank);
  fs::path pieces_dir = rq.pieces;
  if (pieces_dir.empty()) {
    if (!file.hulls) throw InputError(rq.grasps.string() + ": object.hulls: null and no pieces folder given (--pieces)");
    pieces_dir = *file.hulls;
  }
  const std::vector<TriangleMesh> pieces = load_convex_pieces(pieces_dir);
  const grasp::RobotModel model = load_grasp_robot(file);
  const SqueezeTargets sq = squeeze_targets(model, g.q, g.contacts, file.T_world_object, rq.squeeze_depth_m);
  const PickTrajectory t = plan_pick(model, g.q, sq.ik.q, pieces, file.T_world_object, rq.options);
  const TrajectoryCheck c = check_trajectory(model, t, pieces, file.T_world_object, rq.options);
  fs::create_directories(out_dir);
  write_trajectory(out_dir, model, t, rq.options, rq.hand_rate_hz, c);
  return {{"duration_s", t.duration_s}, {"planning_s", t.planning_s}, {"samples", t.samples.size()},
          {"lift_line_deviation_m", t.lift_line_deviation_m}, {"check", c.to_json()}};
}

Json run_execute_stage(const fs::path& run_dir, const Json& config) {
  if (!config.is_object()) throw InputError("config: execute: expected an object");
  static const std::vector<std::string> known = {"grasps", "pieces", "pieces_source", "object", "mass_kg", "density_kg_m3",
                                                 "frames", "trajectory", "pickup", "count", "perturbed"};
  for (const auto& [k, v] : config.items())
    if (std::find(known.begin(), known.end(), k) == known.end()) throw InputError("config: execute." + k + ": unknown field");
  SimulateRequest rq;
  rq.grasps = config.contains("grasps") ? fs::path(config["grasps"].get<std::string>()) : run_dir / "grasp" / "grasps.json";
  rq.pieces = config.contains("pieces") ? fs::path(config["pieces"].get<std::string>()) : run_dir / "surface" / "hulls";
  rq.pieces_source = config.value("pieces_source", config.contains("pieces") ? "given" : "reconstructed");
  if (config.contains("mass_kg")) rq.mass_kg = config["mass_kg"].get<double>();
  if (config.contains("density_kg_m3")) rq.density_kg_m3 = config["density_kg_m3"].get<double>();
  rq.object = config.value("object", "");
  if (rq.object.empty() && !rq.mass_kg && fs::exists(run_dir / "run.json")) {
    // The driver's object (a builtin or an object folder) gives the mass.
    const Json run = JsonReader::from_file(run_dir / "run.json").raw();
    if (run.contains("config") && run["config"].contains("object") && run["config"]["object"].is_string() &&
        !run["config"].contains("capture_from"))
      rq.object = run["config"]["object"].get<std::string>();
  }
  if (config.contains("pickup")) rq.options = PickupOptions::from_json(config["pickup"]);
  const bool frames = config.value("frames", true);
  const int count = config.value("count", 1);
  const bool perturbed = config.value("perturbed", true);
  if (count < 1) throw InputError("config: execute.count: must be >= 1");

  const GraspsFile file = read_grasps_file(rq.grasps);
  std::vector<int> ranks;
  for (const GraspRecord& g : file.grasps)
    if (g.feasible && static_cast<int>(ranks.size()) < count) ranks.push_back(g.rank);
  if (ranks.empty()) {
    // Not an error of this stage: the grasp stage found nothing feasible (its grasps.json says why).
    // The run goes on and records the stage as skipped, so reports and evaluations keep the object.
    StagingDir stage(run_dir / "execute");
    const Json skipped{{"format", "pong.sim_summary"}, {"version", 1}, {"skipped", true},
                       {"reason", "no feasible grasp in " + rq.grasps.string()}};
    write_json_atomic(stage.path() / "sim.json", skipped);
    stage.commit();
    return Json{{"skipped", true}, {"reason", skipped["reason"]}};
  }

  StagingDir stage(run_dir / "execute");
  Json runs = Json::array();
  int ok[2] = {0, 0}, n[2] = {0, 0};
  double sim_s = 0, wall_s = 0;
  for (int rank : ranks) {
    for (int pert = 0; pert <= (perturbed ? 1 : 0); ++pert) {
      SimulateRequest r = rq;
      r.rank = rank;
      r.options.perturb = pert == 1;
      r.frames = frames && rank == ranks.front() && pert == 0;
      const std::string name = "rank_" + std::to_string(rank) + (pert ? "_perturbed" : "_unperturbed");
      PickupResult res;
      const Json j = simulate_grasp_file(r, stage.path() / name, &res);
      runs.push_back({{"rank", rank}, {"perturbed", pert == 1}, {"folder", name}, {"success", res.success},
                      {"reason", j["result"]["reason"]}, {"failure_time_s", j["result"]["failure_time_s"]},
                      {"L_fc", j["L_fc"]}});
      ++n[pert];
      ok[pert] += res.success ? 1 : 0;
      sim_s += res.simulated_s;
      wall_s += res.wall_s;
      std::printf("execute: rank %d %s: %s%s%s\n", rank, pert ? "perturbed" : "unperturbed", res.success ? "held" : "failed (",
                  res.success ? "" : res.reason.c_str(), res.success ? "" : ")");
    }
  }
  Json figures = {{"simulated_grasps", static_cast<int>(ranks.size())},
                  {"success_rate_unperturbed", n[0] ? Json(static_cast<double>(ok[0]) / n[0]) : Json(nullptr)},
                  {"success_rate_perturbed", n[1] ? Json(static_cast<double>(ok[1]) / n[1]) : Json(nullptr)},
                  {"pieces_source", rq.pieces_source},
                  {"realtime_factor", wall_s > 0 ? sim_s / wall_s : 0.0}};
  write_json_atomic(stage.path() / "sim.json", {{"format", "pong.sim_summary"}, {"version", 1}, {"grasps", rq.grasps.string()},
                                                {"pieces", rq.pieces.string()}, {"runs", runs}, {"figures", figures}});
  if (config.value("trajectory", true)) {
    if (file.mode == grasp::RobotMode::ArmHand) {
      TrajectoryRequest tr;
      tr.grasps = rq.grasps;
      tr.rank = ranks.front();
      tr.pieces = rq.pieces;
      const Json tj = plan_trajectory_file(tr, stage.path());
      figures["trajectory_duration_s"] = tj["duration_s"];
      figures["trajectory_check_ok"] = tj["check"]["ok"];
    } else {
      figures["trajectory"] = "skipped: free_hand grasps have no arm configuration";
    }
  }
  stage.commit();
  return figures;
}

}  // namespace pong::execute
