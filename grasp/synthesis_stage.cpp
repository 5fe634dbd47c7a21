#include "grasp/synthesis_stage.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include "capture/plan.h"
#include "capture/renderer.h"
#include "datasets/core/error.h"
#include "datasets/core/files.h"
#include "datasets/mesh_io.h"
#include "datasets/mesher.h"
#include "datasets/object.h"
#include "grasp/ferrari_canny.h"
#include "grasp/robot_scene.h"
#include "grasp/synthesis.h"
#include "surface/concavity_decomposition.h"
#include "surface/convex_decomposition.h"
#include "surface/extract.h"
#include "surface/mesh_sdf_surface.h"

namespace pong::grasp {

namespace {

const std::set<std::string> kKeys = {
    "objective", "mode", "grasps", "resamples", "seed", "time_limit_s", "max_evaluations", "warm_start", "mu", "n_s", "K", "nodes", "lbar_min",
    "fingertip_penetration_m", "sigma", "object_position_m", "object_yaw_rad", "table", "urdf", "robot_config",
    "hand_urdf", "pieces", "decomposition", "preview", "quiet", "surface_model", "initial_guess", "support"};

const char* kFingerNames[] = {"index", "middle", "ring", "thumb"};

struct StageInput {
  std::string source;                         // what was loaded
  std::unique_ptr<surface::ImplicitSurface> surface;
  TriangleMesh mesh;                          // object frame
  std::vector<TriangleMesh> pieces;           // convex pieces, object frame
  fs::path hulls_dir;                         // where the pieces came from (empty: computed here)
  Json decomposition;                         // how they were computed (when computed here)
};

double mean_edge_length(const TriangleMesh& m) {
  double total = 0;
  for (Eigen::Index f = 0; f < m.num_faces(); ++f)
    for (int k = 0; k < 3; ++k)
      total += (m.vertices.row(m.faces(f, k)) - m.vertices.row(m.faces(f, (k + 1) % 3))).norm();
  return m.num_faces() ? total / (3.0 * static_cast<double>(m.num_faces())) : 0.0;
}

bool is_surface_folder(const fs::path& p) { return fs::is_directory(p) && fs::exists(p / "surface.json"); }

std::vector<TriangleMesh> read_hulls(const fs::path& dir) {
  const fs::path summary = dir / "decomposition.json";
  const JsonReader j = JsonReader::from_file(summary);
  std::vector<TriangleMesh> pieces;
  for (const JsonReader& h : j.at("hulls").items()) {
    const fs::path obj = dir / h.at("obj").string();
    require_file(obj, "convex piece");
    pieces.push_back(datasets::read_mesh(obj));
  }
  if (pieces.empty()) throw InputError(summary.string() + ": hulls: no convex pieces");
  return pieces;
}

std::vector<TriangleMesh> decompose(const TriangleMesh& mesh, const JsonReader& cfg, Json& how) {
  // Validated by parse_settings before anything is loaded.
  const int n = static_cast<int>(cfg.has("pieces") ? cfg.at("pieces").integer() : 16);
  const std::string method = cfg.string_or("decomposition", "ours");
  return collision_pieces(mesh, n, method, method == "hacd" ? 4000 : 20000, &how);
}

StageInput load_input(const std::string& input, const JsonReader& cfg) {
  StageInput in;
  const fs::path p = input;
  if (is_surface_folder(p)) {
    in.source = fs::absolute(p).string();
    const fs::path mesh = p / "mesh.ply";
    require_file(mesh, "surface mesh");
    in.mesh = datasets::read_mesh(mesh);
    if (cfg.string_or("surface_model", "mesh_sdf") == "density") {
      in.surface = surface::load_surface(p.string());
    } else {
      // The fingertip contact model evaluates s and its normal at the fingertip centre, a fingertip
      // radius (12 mm) off the surface, where a reconstruction's density is flat (density_surface.h):
      // grasp on the signed distance of the level set's mesh instead (the same surface, distance-like
      // everywhere), smoothed over the mesh's own edge length so its facets do not show up as curvature.
      surface::MeshSdfOptions o;
      o.spacing_m = std::max((in.mesh.bbox_max() - in.mesh.bbox_min()).norm() / 160, mean_edge_length(in.mesh));
      in.surface = std::make_unique<surface::MeshSdfSurface>(in.mesh, o);
    }
    if (fs::exists(p / "hulls" / "decomposition.json")) {
      in.hulls_dir = p / "hulls";
      in.pieces = read_hulls(in.hulls_dir);
      return in;
    }
  } else {
    // A dataset object: its exact geometry (ground truth).
    const datasets::Object object = datasets::resolve_object(input);
    in.source = input;
    in.surface = surface::load_surface(input);
    in.mesh = object.mesh;
  }
  in.pieces = decompose(in.mesh, cfg, in.decomposition);
  return in;
}

// support: c_i = n_z + mu sqrt(1 - n_z^2) of the world-frame normal (synthesis_problem.h), recorded
// whether or not the support constraint was on.
Json contact_json(const FingertipContact& c, int i, double support) {
  return Json{{"finger", i < 4 ? kFingerNames[i] : std::to_string(i)},
              {"support", support},
              {"point_m", to_json_vector(c.point)},
              {"normal", to_json_vector(c.normal)},
              {"t1", to_json_vector(c.t1)},
              {"t2", to_json_vector(c.t2)},
              {"sigma", {c.sigma1, c.sigma2}},
              {"kappa", {c.kappa1, c.kappa2}},
              {"surface_value_m", c.surface_value}};
}

Json grasp_json(const GraspCandidate& g, int rank, const PyramidOptions& pyramid) {
  const Evaluation& e = g.evaluation;
  Json contacts = Json::array(), centres = Json::array();
  for (size_t i = 0; i < e.contacts.size(); ++i) {
    contacts.push_back(contact_json(e.contacts[i], static_cast<int>(i), i < e.support.size() ? e.support[i] : 0.0));
    centres.push_back(to_json_vector(e.fingertip_centres_world[i]));
  }
  double fc = e.ferrari_canny;
  if (fc < 0 && !e.contacts.empty()) fc = ferrari_canny_l1(e.contact_set(), pyramid).epsilon;
  return Json{{"rank", rank},
              {"start", g.index},
              {"feasible", g.feasible},
              {"q", to_json_vector(g.q)},
              {"q_initial", to_json_vector(g.q_initial)},
              {"L_fc", e.L_fc},
              {"lbar_star", e.lbar_star},
              {"ferrari_canny", fc},
              {"contacts", contacts},
              {"fingertip_centres_world_m", centres},
              {"solve_seconds", g.solve_seconds},
              {"solver_status", g.solver_status},
              {"solver_evaluations", g.solver_evaluations},
              {"attempts", g.attempts},
              {"violations", g.check.to_json()},
              {"seed", std::to_string(g.seed)}};
}

// Renders the object and the hand from a camera looking at the grasp from the palm's side.
void write_preview(const TriangleMesh& scene, const Eigen::Vector3d& target, const Eigen::Vector3d& eye_dir,
                   const fs::path& path) {
  capture::RenderOptions ro;
  ro.table = true;
  capture::Renderer renderer(scene, ro);
  capture::Intrinsics K;
  K.width = 480;
  K.height = 360;
  K.fx = K.fy = 480;
  K.cx = 240;
  K.cy = 180;
  const Eigen::Vector3d eye = target + 0.45 * eye_dir.normalized();
  const Eigen::Matrix4d c2w = capture::look_at(eye, target, Eigen::Vector3d::UnitZ());
  capture::write_image_atomic(path, renderer.render(K, c2w).rgb);
}

}  // namespace

std::vector<TriangleMesh> collision_pieces(const TriangleMesh& mesh, int max_pieces, const std::string& method,
                                           int64_t max_faces, Json* how) {
  std::string why;
  for (int64_t faces = max_faces;; faces *= 2) {
    const bool full = faces >= mesh.num_faces();
    const TriangleMesh coarse = full ? mesh : datasets::decimate_mesh(mesh, faces);
    std::vector<surface::ConvexPiece> pieces;
    double seconds = 0;
    try {
      if (method == "hacd") {
        surface::DecompositionOptions o;
        o.max_pieces = max_pieces;
        pieces = surface::decompose_hacd(coarse, o, &seconds);
      } else {
        surface::ConcavityOptions o;
        o.max_pieces = max_pieces;
        pieces = surface::decompose_concavity(coarse, o, &seconds);
      }
    } catch (const InputError& e) {
      // A decimated copy that is no longer closed / manifold: try a finer one.
      if (full) throw;
      why = e.what();
      continue;
    }
    if (how)
      *how = {{"method", method}, {"max_pieces", max_pieces}, {"pieces", pieces.size()}, {"seconds", seconds},
              {"input_faces", coarse.num_faces()}, {"retried_because", why}};
    std::vector<TriangleMesh> out;
    for (auto& p : pieces) out.push_back(std::move(p.mesh));
    return out;
  }
}

namespace {

// Everything the configuration says, parsed and checked before anything is loaded or solved.
struct StageSettings {
  std::string mode_name;
  RobotMode mode = RobotMode::ArmHand;
  fs::path urdf, robot_config;
  ProblemOptions po;
  SynthesisOptions so;
  Eigen::Isometry3d T_world_object = Eigen::Isometry3d::Identity();
  bool table = true;
};

StageSettings parse_settings(const JsonReader& cfg) {
  if (!cfg.raw().is_object()) cfg.fail("must be a JSON object");
  for (const auto& k : cfg.keys())
    if (!kKeys.count(k)) cfg.at(k).fail("unknown field");
  StageSettings st;
  st.mode_name = cfg.string_or("mode", "arm_hand");
  if (st.mode_name != "arm_hand" && st.mode_name != "free_hand") cfg.at("mode").fail("expected arm_hand or free_hand");
  st.mode = st.mode_name == "arm_hand" ? RobotMode::ArmHand : RobotMode::FreeHand;
  st.urdf = st.mode == RobotMode::ArmHand ? fs::path(cfg.string_or("urdf", default_urdf().string()))
                                          : fs::path(cfg.string_or("hand_urdf", default_hand_urdf().string()));
  st.robot_config = cfg.string_or("robot_config", default_robot_config().string());

  ProblemOptions& po = st.po;
  const std::string objective = cfg.string_or("objective", "pong");
  if (objective != "pong" && objective != "min_weight" && objective != "ferrari_canny")
    cfg.at("objective").fail("expected pong, min_weight or ferrari_canny, got '" + objective + "'");
  po.objective = parse_objective(objective);
  po.pyramid.mu = cfg.number_or("mu", po.pyramid.mu);
  po.pyramid.n_s = static_cast<int>(cfg.number_or("n_s", po.pyramid.n_s));
  po.pong.K = static_cast<int>(cfg.number_or("K", po.pong.K));
  po.pong.nodes = static_cast<int>(cfg.number_or("nodes", po.pong.nodes));
  po.lbar_min = cfg.number_or("lbar_min", po.lbar_min);
  po.fingertip_penetration_m = cfg.number_or("fingertip_penetration_m", po.fingertip_penetration_m);
  if (auto s = cfg.find("sigma")) {
    if (s->has("model")) {
      const std::string model = s->at("model").string();
      if (model != "shifted_log" && model != "paper_log") s->at("model").fail("expected shifted_log or paper_log");
      po.contact.sigma.model = surface::parse_sigma_model(model);
    }
    po.contact.sigma.k_curv_m = s->number_or("k_curv_m", po.contact.sigma.k_curv_m);
    po.contact.sigma.sigma0 = s->number_or("sigma0", po.contact.sigma.sigma0);
    po.contact.sigma.epsilon = s->number_or("epsilon", po.contact.sigma.epsilon);
  }
  if (auto sp = cfg.find("support")) {
    static const std::set<std::string> keys = {"enabled", "margin"};
    if (!sp->raw().is_object()) sp->fail("must be a JSON object");
    for (const auto& k : sp->keys())
      if (!keys.count(k)) sp->at(k).fail("unknown field");
    po.support.enabled = !sp->has("enabled") || sp->at("enabled").boolean();
    po.support.margin = sp->number_or("margin", po.support.margin);
    try {
      po.support.check();
    } catch (const InputError& e) {
      sp->at("margin").fail(e.what());
    }
  }
  try {
    po.check();
  } catch (const InputError& e) {
    cfg.fail(e.what());
  }
  SynthesisOptions& so = st.so;
  so.grasps = static_cast<int>(cfg.number_or("grasps", so.grasps));
  so.resamples = static_cast<int>(cfg.number_or("resamples", so.resamples));
  so.seed = static_cast<uint64_t>(cfg.number_or("seed", 0));
  so.solver.time_limit_s = cfg.number_or("time_limit_s", so.solver.time_limit_s);
  so.solver.max_evaluations = static_cast<int>(cfg.number_or("max_evaluations", so.solver.max_evaluations));
  if (cfg.has("warm_start")) {
    const std::string w = cfg.at("warm_start").string();
    if (w != "until_feasible" && w != "converge" && w != "none")
      cfg.at("warm_start").fail("expected until_feasible, converge or none, got '" + w + "'");
    so.min_weight_warm_start = w != "none";
    so.warm_start_until_feasible = w == "until_feasible";
  }
  so.quiet = cfg.has("quiet") && cfg.at("quiet").boolean();
  if (auto g = cfg.find("initial_guess")) {
    static const std::set<std::string> keys = {"low_approach", "side_tilt_deg", "top_down_height_m", "standoff_m"};
    if (!g->raw().is_object()) g->fail("must be a JSON object");
    for (const auto& k : g->keys())
      if (!keys.count(k)) g->at(k).fail("unknown field");
    InitialGuessOptions& io = so.guess;
    if (g->has("low_approach")) {
      try {
        io.low_approach = parse_low_approach(g->at("low_approach").string());
      } catch (const InputError&) {
        g->at("low_approach").fail("expected top_down or sides");
      }
    }
    io.side_tilt_deg = g->number_or("side_tilt_deg", io.side_tilt_deg);
    io.top_down_height_m = g->number_or("top_down_height_m", io.top_down_height_m);
    io.standoff_m = g->number_or("standoff_m", io.standoff_m);
    try {
      io.check();
    } catch (const InputError& e) {
      g->fail(e.what());
    }
  }
  try {
    so.check();
  } catch (const InputError& e) {
    cfg.fail(e.what());
  }

  Eigen::Vector3d position(0.5, 0.0, 0.0);
  if (cfg.has("object_position_m")) position = cfg.at("object_position_m").vector(3);
  const double yaw = cfg.number_or("object_yaw_rad", 0.0);
  st.T_world_object.translation() = position;
  st.T_world_object.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  st.table = !cfg.has("table") || cfg.at("table").boolean();
  if (cfg.has("preview")) (void)cfg.at("preview").boolean();
  if (cfg.has("pieces") && cfg.at("pieces").integer() < 1) cfg.at("pieces").fail("must be >= 1");
  const std::string method = cfg.string_or("decomposition", "ours");
  if (method != "ours" && method != "hacd") cfg.at("decomposition").fail("expected ours or hacd, got '" + method + "'");
  const std::string model = cfg.string_or("surface_model", "mesh_sdf");
  if (model != "mesh_sdf" && model != "density") cfg.at("surface_model").fail("expected mesh_sdf or density, got '" + model + "'");
  return st;
}

}  // namespace

void check_grasp_config(const Json& config, const std::string& source) {
  parse_settings(JsonReader(config, source, "grasp"));
}

Json run_grasp_stage(const std::string& input, const fs::path& out_dir, const Json& config_json) {
  const JsonReader cfg(config_json, "grasp config", "grasp");
  StageSettings st = parse_settings(cfg);
  const std::string& mode_name = st.mode_name;
  const RobotMode mode = st.mode;
  const fs::path& urdf = st.urdf;
  const fs::path& robot_config = st.robot_config;
  RobotModel robot = RobotModel::load(urdf, RobotConfig::from_file(robot_config), mode);
  const ProblemOptions& po = st.po;
  const SynthesisOptions& so = st.so;
  const Eigen::Isometry3d T_world_object = st.T_world_object;
  if (mode == RobotMode::FreeHand)
    robot.set_nominal_palm_pose(Eigen::Isometry3d(Eigen::Translation3d(T_world_object.translation())));

  // Surface, mesh, pieces.
  StageInput in = load_input(input, cfg);
  CollisionWorld world(robot);
  world.set_object(in.pieces, T_world_object);
  const bool table = st.table;
  if (table) world.set_default_table();

  // The object must fit in the hand: the Allegro spans about 0.25 m fingertip to thumb tip.
  const ObjectBox box = object_box(in.mesh);
  if (2 * box.half.minCoeff() > 0.25)
    throw InputError(in.source + ": the object's smallest extent " + std::to_string(2 * box.half.minCoeff()) +
                     " m is larger than the hand can span (~0.25 m)");

  GraspProblem problem(robot, *in.surface, world, T_world_object, po);
  const SynthesisResult result = synthesize(problem, *in.surface, box, so);

  // Outputs.
  StagingDir stage(out_dir);
  Json grasps = Json::array();
  for (size_t r = 0; r < result.grasps.size(); ++r) grasps.push_back(grasp_json(result.grasps[r], static_cast<int>(r), po.pyramid));
  fs::path hulls = in.hulls_dir;
  if (hulls.empty()) {
    // Computed here: keep them beside the grasps so the execute stage simulates the same pieces.
    fs::create_directories(stage.path() / "hulls");
    Json files = Json::array();
    for (size_t i = 0; i < in.pieces.size(); ++i) {
      char name[32];
      std::snprintf(name, sizeof name, "hull_%02zu", i);
      datasets::write_obj(in.pieces[i], stage.path() / "hulls" / (std::string(name) + ".obj"));
      datasets::write_stl(in.pieces[i], stage.path() / "hulls" / (std::string(name) + ".stl"));
      files.push_back({{"obj", std::string(name) + ".obj"}, {"stl", std::string(name) + ".stl"}});
    }
    Json d = in.decomposition;
    d["hulls"] = files;
    write_json_atomic(stage.path() / "hulls" / "decomposition.json", d);
    hulls = out_dir / "hulls";
  }
  const GraspCandidate* best = !result.grasps.empty() && result.grasps[0].feasible ? &result.grasps[0] : nullptr;
  Json summary{{"grasps", result.grasps.size()},
               {"feasible", result.feasible},
               {"seconds", result.seconds},
               {"seconds_per_feasible", result.feasible ? Json(result.seconds_per_feasible()) : Json(nullptr)},
               {"best_L_fc", best ? Json(best->evaluation.L_fc) : Json(nullptr)},
               {"best_lbar_star", best ? Json(best->evaluation.lbar_star) : Json(nullptr)},
               {"objective", objective_name(po.objective)},
               {"mode", mode_name}};
  if (!best) summary["reason"] = result.grasps.empty() ? "no grasp attempted" : "no feasible grasp: " + result.grasps[0].solver_status;

  Json doc{{"format", "pong.grasps"},
           {"version", 1},
           {"robot", {{"urdf", fs::absolute(urdf).string()}, {"config", fs::absolute(robot_config).string()},
                      {"mode", mode_name}, {"joint_names", robot.joint_names()}, {"dof", robot.dof()},
                      {"fingertip_radius_m", robot.fingertip_radius()},
                      // free_hand: q = (t, r, hand) is relative to this palm pose (robot_model.h)
                      {"nominal_palm_pose", to_json(robot.nominal_palm_pose().matrix())}}},
           {"object", {{"source", in.source}, {"T_world_object", to_json(T_world_object.matrix())},
                       {"hulls", fs::absolute(hulls).string()}, {"pieces", in.pieces.size()}, {"table", table},
                       {"surface", in.surface->description()}}},
           {"objective", objective_name(po.objective)},
           {"options", {{"mu", po.pyramid.mu}, {"n_s", po.pyramid.n_s}, {"K", po.pong.K}, {"nodes", po.pong.nodes},
                        {"lbar_min", po.lbar_min}, {"fingertip_penetration_m", po.fingertip_penetration_m},
                        {"sigma", {{"model", surface::sigma_model_name(po.contact.sigma.model)},
                                   {"k_curv_m", po.contact.sigma.k_curv_m}, {"sigma0", po.contact.sigma.sigma0},
                                   {"epsilon", po.contact.sigma.epsilon}}},
                        {"grasps", so.grasps}, {"resamples", so.resamples}, {"seed", so.seed},
                        {"time_limit_s", so.solver.time_limit_s},
                        {"max_evaluations", so.solver.max_evaluations},
                        {"warm_start", !so.min_weight_warm_start      ? "none"
                                       : so.warm_start_until_feasible ? "until_feasible"
                                                                      : "converge"},
                        // ours, not the paper's (synthesis_problem.h SupportOptions)
                        {"support", {{"enabled", po.support.enabled}, {"margin", po.support.margin},
                                     {"min_normal_z", po.support.min_normal_z(po.pyramid.mu)}}},
                        {"initial_guess", {{"low_approach", low_approach_name(so.guess.low_approach)},
                                           {"side_tilt_deg", so.guess.side_tilt_deg},
                                           {"top_down_height_m", so.guess.top_down_height_m},
                                           {"standoff_m", so.guess.standoff_m}}}}},
           {"summary", summary},
           {"grasps", grasps}};
  write_json_atomic(stage.path() / "grasps.json", doc);

  if (best) {
    Kinematics kin(robot);
    kin.update(best->q);
    const TriangleMesh hand = robot_mesh(kin, T_world_object.inverse());
    const TriangleMesh scene = merge_meshes({&in.mesh, &hand}, SceneOptions{}.object_colour);
    datasets::write_ply(scene, stage.path() / "scene.ply");
    if (!cfg.has("preview") || cfg.at("preview").boolean()) {
      // Look from the side of the palm, a little from above.
      const Eigen::Vector3d palm_x = T_world_object.inverse().linear() * kin.palm_pose().linear().col(0);
      Eigen::Vector3d dir = -palm_x + Eigen::Vector3d(0, 0, 0.6);
      if (std::abs(palm_x.z()) > 0.8) dir = Eigen::Vector3d(1.0, -0.7, 0.45);  // top-down: a low oblique view
      write_preview(scene, box.centre, dir, stage.path() / "preview.png");
    }
  }
  stage.commit();
  return summary;
}

}  // namespace pong::grasp
