#include "execute/execute_stage.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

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

// The holding squeeze's planned forces (squeeze.h, holding_forces.h).
Json holding_json(const HoldingForces& h) {
  return {{"solved", h.solved},
          {"holds", h.holds},
          {"friction_reserve_N", h.margin_N},
          {"static_friction_reserve_N", h.static_margin_N},
          {"accel_box_m_s2", {h.accel_box_m_s2.x(), h.accel_box_m_s2.y(), h.accel_box_m_s2.z()}},
          {"forces_world_N", vecs_json(h.forces_world)},
          {"normal_forces_N", h.normal_N},
          {"total_normal_force_N", h.total_normal_N},
          {"planned_normal_force_N", h.planned_normal_N},
          {"joint_torque_Nm", h.joint_torque_Nm},
          {"mass_kg", h.mass_kg},
          {"com_world_m", {h.com_world.x(), h.com_world.y(), h.com_world.z()}}};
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

// The pieces folder of a request: the given one, else the grasp file's object.hulls.
fs::path pieces_folder(const SimulateRequest& rq, const GraspsFile& file) {
  if (!rq.pieces.empty()) return rq.pieces;
  if (!file.hulls) throw InputError(rq.grasps.string() + ": object.hulls: null and no pieces folder given (--pieces)");
  return *file.hulls;
}

// The simulated object's mass: the request's mass_kg, else its object's, else density x the pieces' volume.
double object_mass(const SimulateRequest& rq, const std::vector<TriangleMesh>& pieces, std::string& source) {
  if (rq.mass_kg) {
    if (!(*rq.mass_kg > 0) || !std::isfinite(*rq.mass_kg)) throw InputError("mass_kg: must be finite and > 0");
    source = rq.mass_source.empty() ? "given" : rq.mass_source;
    return *rq.mass_kg;
  }
  if (!rq.object.empty()) {
    source = "object " + rq.object;
    return datasets::resolve_object(rq.object).mass_kg;
  }
  if (!(rq.density_kg_m3 > 0) || !std::isfinite(rq.density_kg_m3)) throw InputError("density_kg_m3: must be finite and > 0");
  source = "density " + std::to_string(rq.density_kg_m3) + " kg/m^3 x summed piece volume";
  return rq.density_kg_m3 * pieces_volume(pieces);
}

// One simulation of an already loaded grasp file and pieces (the stage loads them once for all its runs).
Json simulate_loaded(const SimulateRequest& rq, const GraspsFile& file, std::vector<TriangleMesh> pieces,
                     const fs::path& pieces_dir, const fs::path& out_dir, PickupResult* result_out) {
  const GraspRecord& g = grasp_by_rank(file, rq.rank);
  std::string mass_source;
  const double mass = object_mass(rq, pieces, mass_source);
  PickupOptions options = rq.options;
  if (options.seed == 0) options.seed = g.seed;  // 0 = the grasp's own seed
  std::unique_ptr<grasp::RobotModel> hand;
  const PreparedGrasp p = prepare_grasp(file, g, std::move(pieces), mass, options.squeeze_spec(), hand, options.robot);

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
              {"mode", squeeze_mode_name(p.squeeze.mode)},
              {"depths_m", p.squeeze.depths_m},
              {"stiffness_per_kp", p.squeeze.stiffness_rel},
              {"net_force_per_kp", {p.squeeze.net_force_rel.x(), p.squeeze.net_force_rel.y(), p.squeeze.net_force_rel.z()}},
              {"no_downward_push", p.squeeze.balanced},
              {"tip_centres_world_m", vecs_json(p.squeeze.tip_centres_world)},
              {"tip_targets_world_m", vecs_json(p.squeeze.tip_targets_world)},
              {"q_star_hand", to_json_vector(p.scene.q_hand_star)},
              {"q_new_hand", to_json_vector(p.scene.q_hand_new)},
              {"ik_residual_m", p.squeeze.ik.residual_m},
              {"ik_converged", p.squeeze.ik.converged}}},
            {"result", r.to_json()},
            {"timing", {{"wall_s", r.wall_s}, {"realtime_factor", r.wall_s > 0 ? r.simulated_s / r.wall_s : 0.0}}}};
  if (p.squeeze.mode == SqueezeMode::Holding) j["squeeze"]["holding"] = holding_json(p.squeeze.holding);
  write_json_atomic(out_dir / "sim.json", j);
  if (result_out) *result_out = r;
  return j;
}

}  // namespace

Json simulate_grasp_file(const SimulateRequest& rq, const fs::path& out_dir, PickupResult* result_out) {
  require_file(rq.grasps, "grasp file");
  const GraspsFile file = read_grasps_file(rq.grasps, rq.robot_files);
  const fs::path pieces_dir = pieces_folder(rq, file);
  return simulate_loaded(rq, file, load_convex_pieces(pieces_dir), pieces_dir, out_dir, result_out);
}

}  // namespace pong::execute

namespace pong::execute {

Json plan_trajectory_file(const TrajectoryRequest& rq, const fs::path& out_dir) {
  require_file(rq.grasps, "grasp file");
  const GraspsFile file = read_grasps_file(rq.grasps, rq.robot_files);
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
  if (rq.squeeze.mode == SqueezeMode::Holding && !(rq.squeeze.mass_kg > 0))
    throw InputError("trajectory: the holding squeeze needs the object's mass (mass_kg > 0)");
  const SqueezeTargets sq = squeeze_targets(model, g.q, g.contacts, file.T_world_object,
                                            with_holding_load(rq.squeeze, file, pieces, rq.squeeze.mass_kg));
  const PickTrajectory t = plan_pick(model, g.q, sq.ik.q, pieces, file.T_world_object, rq.options);
  const TrajectoryCheck c = check_trajectory(model, t, pieces, file.T_world_object, rq.options);
  fs::create_directories(out_dir);
  write_trajectory(out_dir, model, t, rq.options, rq.hand_rate_hz, c);
  return {{"duration_s", t.duration_s}, {"planning_s", t.planning_s}, {"samples", t.samples.size()},
          {"lift_line_deviation_m", t.lift_line_deviation_m}, {"check", c.to_json()}};
}

namespace {

// The stage's settings from its configuration: every field is checked before any file is read.
struct ExecuteSettings {
  SimulateRequest rq;
  bool frames = true, perturbed = true, trajectory = true;
  int count = 1;
  ExecuteOrder order = ExecuteOrder::SqueezeCapacity;  // measured: README "Execute", predicted hold
  double capacity_threshold = 3.0;
};

ExecuteSettings parse_execute_settings(const fs::path& run_dir, const Json& config, const std::string& source) {
  const JsonReader cfg(config, source, "execute");
  if (!config.is_object()) cfg.fail("expected an object");
  static const std::vector<std::string> known = {"grasps", "pieces", "pieces_source", "object", "mass_kg", "density_kg_m3",
                                                 "frames", "trajectory", "pickup", "count", "perturbed", "order",
                                                 "capacity_threshold", "robot_urdf", "robot_config"};
  for (const auto& k : cfg.keys())
    if (std::find(known.begin(), known.end(), k) == known.end()) cfg.at(k).fail("unknown field");
  ExecuteSettings st;
  SimulateRequest& rq = st.rq;
  rq.grasps = cfg.has("grasps") ? fs::path(cfg.at("grasps").string()) : run_dir / "grasp" / "grasps.json";
  rq.pieces = cfg.has("pieces") ? fs::path(cfg.at("pieces").string()) : run_dir / "surface" / "hulls";
  rq.pieces_source = cfg.string_or("pieces_source", cfg.has("pieces") ? "given" : "reconstructed");
  if (cfg.has("mass_kg")) rq.mass_kg = cfg.at("mass_kg").number();
  if (cfg.has("density_kg_m3")) rq.density_kg_m3 = cfg.at("density_kg_m3").number();
  rq.object = cfg.string_or("object", "");
  rq.robot_files.urdf = cfg.string_or("robot_urdf", "");
  rq.robot_files.config = cfg.string_or("robot_config", "");
  if (cfg.has("pickup")) rq.options = PickupOptions::from_json(config["pickup"]);
  st.frames = !cfg.has("frames") || cfg.at("frames").boolean();
  st.perturbed = !cfg.has("perturbed") || cfg.at("perturbed").boolean();
  st.trajectory = !cfg.has("trajectory") || cfg.at("trajectory").boolean();
  st.count = cfg.has("count") ? static_cast<int>(cfg.at("count").integer()) : 1;
  if (st.count < 1) cfg.at("count").fail("must be >= 1");
  if (cfg.has("order")) {
    try {
      st.order = parse_execute_order(cfg.at("order").string());
    } catch (const InputError& e) {
      cfg.at("order").fail(e.what());
    }
  }
  st.capacity_threshold = cfg.number_or("capacity_threshold", st.capacity_threshold);
  if (!(st.capacity_threshold > 0) || !std::isfinite(st.capacity_threshold))
    cfg.at("capacity_threshold").fail("must be finite and > 0");
  rq.options.check();
  return st;
}

}  // namespace

const char* execute_order_name(ExecuteOrder o) {
  switch (o) {
    case ExecuteOrder::Rank: return "rank";
    case ExecuteOrder::StaticCapacity: return "static_capacity";
    case ExecuteOrder::SqueezeCapacity: return "squeeze_capacity";
  }
  return "rank";
}

ExecuteOrder parse_execute_order(const std::string& name) {
  if (name == "rank") return ExecuteOrder::Rank;
  if (name == "static_capacity") return ExecuteOrder::StaticCapacity;
  if (name == "squeeze_capacity") return ExecuteOrder::SqueezeCapacity;
  throw InputError("'" + name + "' is not rank, static_capacity or squeeze_capacity");
}

double predicted_capacity(const SimulateRequest& rq, const GraspsFile& file, const GraspRecord& g,
                          const std::vector<TriangleMesh>& pieces, ExecuteOrder order) {
  std::string mass_source;
  const double mass = object_mass(rq, pieces, mass_source);
  PickupOptions o = rq.options;
  o.perturb = false;
  if (o.seed == 0) o.seed = g.seed;
  const double a_peak = o.lift_peak_acceleration_m_s2();
  std::unique_ptr<grasp::RobotModel> hand;
  const PreparedGrasp p = prepare_grasp(file, g, order == ExecuteOrder::SqueezeCapacity ? pieces : std::vector<TriangleMesh>{},
                                        mass, o.squeeze_spec(), hand, o.robot);
  if (order == ExecuteOrder::StaticCapacity)
    return static_vertical_capacity(p.squeeze, o.model.kp_hand, o.model.friction, mass, a_peak);
  // The squeeze phase alone (0.5 s of the same simulation; what the pick's lift starts from), then the
  // fingertips' normal forces at its end.
  PickupOptions squeeze_only = o;
  squeeze_only.lift_height_m = 0;
  squeeze_only.lift_duration_s = 1e-3;
  squeeze_only.hold_duration_s = 0;
  const PickupResult r = simulate_pickup(p.scene, squeeze_only);
  size_t il = 0;
  while (il + 1 < r.t_s.size() && r.t_s[il + 1] <= o.squeeze_duration_s + 1e-9) ++il;
  if (r.tip_normal_force_N.size() <= il) return 0.0;  // the simulation stopped early (nan_state, penetration)
  return vertical_capacity(p.squeeze.normals_world, r.tip_normal_force_N[il], o.model.friction, mass, a_peak);
}

void check_execute_config(const Json& config, const std::string& source) {
  parse_execute_settings(fs::path("."), config, source);
}

Json run_execute_stage(const fs::path& run_dir, const Json& config) {
  ExecuteSettings st = parse_execute_settings(run_dir, config, "execute config");
  SimulateRequest& rq = st.rq;
  if (rq.object.empty() && !rq.mass_kg && fs::exists(run_dir / "run.json")) {
    // The driver's object (a builtin or an object folder) gives the mass.
    const Json run = JsonReader::from_file(run_dir / "run.json").raw();
    if (run.contains("config") && run["config"].contains("object") && run["config"]["object"].is_string() &&
        !run["config"].contains("capture_from"))
      rq.object = run["config"]["object"].get<std::string>();
  }
  if (!rq.object.empty() && !rq.mass_kg) {
    // Resolved once for every simulation below (building a builtin's mesh takes seconds).
    rq.mass_kg = datasets::resolve_object(rq.object).mass_kg;
    rq.mass_source = "object " + rq.object;
  }
  const bool frames = st.frames;
  const int count = st.count;
  const bool perturbed = st.perturbed;

  const GraspsFile file = read_grasps_file(rq.grasps, rq.robot_files);
  std::vector<int> feasible;
  for (const GraspRecord& g : file.grasps)
    if (g.feasible) feasible.push_back(g.rank);
  if (feasible.empty()) {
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
  const fs::path pieces_dir = pieces_folder(rq, file);
  const std::vector<TriangleMesh> pieces = load_convex_pieces(pieces_dir);
  // Which grasps are simulated: the first `count` feasible ones in the grasp file's rank order (L_fc), or
  // ordered by predicted hold first: those whose vertical capacity reaches capacity_threshold in rank order,
  // then the others by decreasing capacity (ties: rank).
  std::map<int, double> capacity;
  std::vector<int> order = feasible;
  if (st.order != ExecuteOrder::Rank) {
    for (int rank : feasible) capacity[rank] = predicted_capacity(rq, file, grasp_by_rank(file, rank), pieces, st.order);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
      return std::min(capacity[a], st.capacity_threshold) > std::min(capacity[b], st.capacity_threshold);
    });
  }
  const std::vector<int> ranks(order.begin(), order.begin() + std::min<size_t>(order.size(), static_cast<size_t>(count)));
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
      const Json j = simulate_loaded(r, file, pieces, pieces_dir, stage.path() / name, &res);
      runs.push_back({{"rank", rank}, {"perturbed", pert == 1}, {"folder", name}, {"robot", res.robot}, {"success", res.success},
                      {"reason", j["result"]["reason"]}, {"failure_time_s", j["result"]["failure_time_s"]},
                      {"L_fc", j["L_fc"]}});
      if (capacity.count(rank)) runs.back()["predicted_capacity"] = capacity[rank];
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
                  {"order", execute_order_name(st.order)},
                  {"realtime_factor", wall_s > 0 ? sim_s / wall_s : 0.0}};
  if (st.order != ExecuteOrder::Rank) {
    Json pred = Json::array();
    for (int rank : order) pred.push_back({{"rank", rank}, {"capacity", capacity[rank]}});
    figures["capacity_threshold"] = st.capacity_threshold;
    figures["predicted_capacity"] = pred;  // execution order
    figures["executed_rank"] = ranks.front();
  }
  if (st.trajectory) {
    if (file.mode == grasp::RobotMode::ArmHand) {
      // The first executed grasp's pick trajectory; when its pre-grasp or lift pose is out of the arm's
      // reach, no collision-free path is found, or the planned trajectory fails the independent check
      // (check_trajectory: limits, collisions per phase), the next feasible grasp's (execution order).
      // If every planned one fails its check, the last planned is kept (its files are the ones written)
      // with trajectory_check_ok false. Not finding one is a result of this run (recorded in sim.json and
      // the figures), not a failure of the simulations above.
      Json attempts = Json::array();
      Json chosen;  // {rank, duration_s, check_ok} of the trajectory whose files the stage keeps
      std::string mass_source;
      const double mass = object_mass(rq, pieces, mass_source);
      for (int rank : order) {
        const GraspRecord& g = grasp_by_rank(file, rank);
        TrajectoryRequest tr;
        tr.grasps = rq.grasps;
        tr.robot_files = rq.robot_files;
        tr.rank = g.rank;
        tr.pieces = rq.pieces;
        tr.squeeze = rq.options.squeeze_spec();  // the simulated squeeze, so the exported q_new is the simulated one
        tr.squeeze.mass_kg = mass;
        try {
          const Json tj = plan_trajectory_file(tr, stage.path());
          const bool check_ok = tj["check"]["ok"].get<bool>();
          chosen = {{"rank", g.rank}, {"duration_s", tj["duration_s"]}, {"check_ok", check_ok}};
          if (check_ok) break;
          const Json& v = tj["check"]["violations"];
          const std::string why = "independent check failed: " + (v.empty() ? std::string("(no detail)") : v[0].get<std::string>());
          std::printf("execute: trajectory for rank %d: %s\n", g.rank, why.c_str());
          attempts.push_back({{"rank", g.rank}, {"error", why}});
        } catch (const NumericalError& e) {
          std::printf("execute: trajectory for rank %d: %s\n", g.rank, e.what());
          attempts.push_back({{"rank", g.rank}, {"error", e.what()}});
        }
      }
      if (!chosen.is_null()) {
        figures["trajectory_rank"] = chosen["rank"];
        figures["trajectory_duration_s"] = chosen["duration_s"];
        figures["trajectory_check_ok"] = chosen["check_ok"];
      }
      if (!figures.contains("trajectory_rank")) {
        figures["trajectory"] = "failed: no feasible grasp has a pick trajectory";
        figures["trajectory_failures"] = attempts;
      } else if (!attempts.empty()) {
        figures["trajectory_failures"] = attempts;
      }
    } else {
      figures["trajectory"] = "skipped: free_hand grasps have no arm configuration";
    }
  }
  write_json_atomic(stage.path() / "sim.json", {{"format", "pong.sim_summary"}, {"version", 1}, {"grasps", rq.grasps.string()},
                                                {"pieces", rq.pieces.string()}, {"runs", runs}, {"figures", figures}});
  stage.commit();
  return figures;
}

}  // namespace pong::execute
