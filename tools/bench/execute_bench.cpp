// Simulation speed of the execute stage: simulated seconds per wall second and per CPU second of the
// stepping loop (target >= 5x real time on one core for the hand + a 16-piece object). Prints JSON.
//
// Cases: the test sphere grasp (1 piece and 16 pieces, unperturbed and perturbed, always the full 3 s), or
// with --grasps the ranks of a real grasp file (`pong execute simulate`'s inputs; stops at the first
// failure as the stage does). Every case is run under each --variants model setting, alternating
// variant by variant inside each repeat, so that the ratios between variants are measured under the same
// load. Variants:
//   default   the current SimModelOptions defaults
//   baseline  the model before the speed work (table box, full hulls, every hand link vs the table,
//             solver defaults), to measure what each change bought
//   hand      the default model, hand-only simulation (free palm welded to the commanded path)
//   arm_hand  the default model, arm + hand simulation (FR3 joint impedance + differential IK): on an
//             arm_hand grasp file, and on the arm test grasp (make_arm_sphere_grasp, a 4.5 cm sphere, 1 piece;
//             the FreeHand sphere cases report the variant as skipped)
//   (see variant_options() for the others)
// --profile installs a clock in mjcb_time and reports MuJoCo's timer breakdown (collision, solver, ...).
#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mujoco/mujoco.h>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

#include "datasets/core/error.h"
#include "datasets/core/json_io.h"
#include "datasets/mesh_check.h"
#include "execute/execute_stage.h"
#include "execute/grasp_input.h"
#include "execute/simulation.h"
#include "test_grasps.h"

namespace fs = std::filesystem;
using namespace pong::execute;

namespace {

mjtNum steady_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

SimRobot variant_robot(const std::string& name) {
  if (name == "hand") return SimRobot::Hand;
  if (name == "arm_hand") return SimRobot::ArmHand;
  return SimRobot::Auto;
}

SimModelOptions variant_options(const std::string& name) {
  SimModelOptions m;
  if (name == "default" || name == "hand" || name == "arm_hand") return m;
  if (name == "baseline") {
    m.table_plane = false;
    m.max_piece_vertices = 0;
    return m;
  }
  if (name == "box_table") {  // the default with the table as a box
    m.table_plane = false;
    return m;
  }
  if (name.rfind("cap", 0) == 0) {  // capN: the default with max_piece_vertices = N
    m.max_piece_vertices = std::stoi(name.substr(3));
    m.check();
    return m;
  }
  if (name == "full_hulls") {  // the default without simplified pieces
    m.max_piece_vertices = 0;
    return m;
  }
  throw pong::InputError("--variants: unknown variant '" + name + "'");
}

struct Case {
  std::string label;
  int pieces = 0;
  bool perturb = false;
  // sphere cases (arm_scene: the same sphere grasped with the arm, 1 piece only)
  const PickupScene* scene = nullptr;
  const PickupScene* arm_scene = nullptr;
  // grasp-file cases
  SimulateRequest request;
};

struct Tally {
  std::vector<double> wall_ratio, cpu_ratio;
  PickupResult last;
  bool skipped = false;
};

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

pong::Json result_summary(const PickupResult& r) {
  pong::Json j = {{"success", r.success},
                  {"reason", r.reason},
                  {"failure_time_s", std::isfinite(r.failure_time_s) ? pong::Json(r.failure_time_s) : pong::Json(nullptr)},
                  {"simulated_s", r.simulated_s},
                  {"max_rigid_carry_position_error_m", r.max_position_error_m},
                  {"max_rigid_carry_angle_error_deg", r.max_angle_error_deg},
                  {"max_penetration_m", r.max_penetration_m},
                  {"hand_object_contacts_at_lift", r.hand_object_contacts_at_lift},
                  {"robot", r.robot},
                  {"max_wrist_position_error_m", r.max_wrist_position_error_m},
                  {"max_wrist_angle_error_deg", r.max_wrist_angle_error_deg},
                  {"mean_contacts", r.mean_contacts},
                  {"mean_constraint_rows", r.mean_constraint_rows},
                  {"mean_solver_iterations", r.mean_solver_iterations}};
  if (!r.mujoco_timers_s.empty()) {
    pong::Json t = pong::Json::object();
    const double step = r.mujoco_timers_s[0].second;
    for (const auto& [name, s] : r.mujoco_timers_s)
      t[name] = {{"s", s}, {"share_of_step", step > 0 ? s / step : 0.0}};
    j["mujoco_timers"] = t;
  }
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  int repeats = 3, ranks = 1;
  bool profile = false;
  std::string piece_report;
  int piece_cap = SimModelOptions{}.max_piece_vertices;
  double piece_tol = SimModelOptions{}.piece_tolerance_m;
  std::string variants = "default", grasps, object, pieces, mass;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--repeats") repeats = std::stoi(next());
    else if (a == "--variants") variants = next();
    else if (a == "--profile") profile = true;
    else if (a == "--grasps") grasps = next();
    else if (a == "--ranks") ranks = std::stoi(next());
    else if (a == "--object") object = next();
    else if (a == "--pieces") pieces = next();
    else if (a == "--mass-kg") mass = next();
    else if (a == "--piece-report") piece_report = next();
    else if (a == "--cap") piece_cap = std::stoi(next());
    else if (a == "--tolerance") piece_tol = std::stod(next());
    else if (a == "--help" || a == "-h") {
      std::printf(
          "pong_bench_execute [--repeats N] [--variants default,baseline,hand,arm_hand,...] [--profile]\n"
          "                   [--grasps FILE [--ranks N] [--object NAME] [--pieces DIR] [--mass-kg M]]\n"
          "pong_bench_execute --piece-report HULLS_DIR [--cap N] [--tolerance M]   (bounding_hull per piece)\n"
          "Simulated seconds per wall / CPU second of the pickup simulation; JSON on stdout.\n");
      return 0;
    } else {
      std::fprintf(stderr, "unknown argument %s (see --help)\n", a.c_str());
      return 2;
    }
  }
  if (!piece_report.empty()) {  // what bounding_hull does to each piece of a folder (vertices, excess, volume)
    pong::Json rows = pong::Json::array();
    for (const auto& piece : load_convex_pieces(piece_report)) {
      const auto t0 = std::chrono::steady_clock::now();
      double excess = 0;
      const pong::TriangleMesh hull = bounding_hull(piece, 0, 0), simple = bounding_hull(piece, piece_cap, piece_tol, &excess);
      rows.push_back({{"input_vertices", piece.num_vertices()}, {"hull_vertices", hull.num_vertices()},
                      {"simplified_vertices", simple.num_vertices()}, {"excess_m", excess},
                      {"volume_ratio", pong::datasets::signed_volume(simple) / pong::datasets::signed_volume(hull)},
                      {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()}});
    }
    std::printf("%s\n", pong::Json{{"pieces", piece_report}, {"max_vertices", piece_cap}, {"tolerance_m", piece_tol}, {"rows", rows}}.dump(1).c_str());
    return 0;
  }
  if (profile) mjcb_time = steady_seconds;
  const std::vector<std::string> names = split(variants);
  for (const auto& n : names) (void)variant_options(n);  // unknown names fail before any run

  const fs::path dir = fs::temp_directory_path() / ("pong_bench_execute_" + std::to_string(::getpid()));
  std::vector<Case> cases;
  std::vector<std::unique_ptr<pong::grasp::RobotModel>> hands;
  std::vector<std::unique_ptr<PreparedGrasp>> prepared;
  if (grasps.empty()) {
    for (int np : {1, 16}) {
      const auto tg = test_support::make_sphere_grasp(dir / std::to_string(np), 0.035, 0.1, Eigen::Vector3d::Zero(), np);
      const GraspsFile file = read_grasps_file(tg.grasps_json);
      hands.emplace_back();
      prepared.push_back(std::make_unique<PreparedGrasp>(
          prepare_grasp(file, file.grasps[0], load_convex_pieces(tg.hulls), tg.mass_kg, 0.01, hands.back())));
      const PickupScene* hand_scene = &prepared.back()->scene;
      for (bool perturb : {false, true}) {
        Case c;
        c.label = "sphere r=3.5 cm";
        c.pieces = np;
        c.perturb = perturb;
        c.scene = hand_scene;
        cases.push_back(c);
      }
    }
    // The arm + hand test grasp (a 4.5 cm sphere on FRoGGeR's table at x = 0.5 m; the arm reaches no
    // rotation of the 3.5 cm sphere's hand pose), simulated both ways.
    const auto ta = test_support::make_arm_sphere_grasp(dir / "arm");
    const GraspsFile af = read_grasps_file(ta.grasps_json);
    const PickupScene* both[2] = {nullptr, nullptr};
    for (int k = 0; k < 2; ++k) {
      hands.emplace_back();
      prepared.push_back(std::make_unique<PreparedGrasp>(prepare_grasp(af, af.grasps[0], load_convex_pieces(ta.hulls), ta.mass_kg,
                                                                       0.01, hands.back(), k ? SimRobot::ArmHand : SimRobot::Hand)));
      both[k] = &prepared.back()->scene;
    }
    for (bool perturb : {false, true}) {
      Case c;
      c.label = "arm sphere r=4.5 cm";
      c.pieces = 1;
      c.perturb = perturb;
      c.scene = both[0];
      c.arm_scene = both[1];
      cases.push_back(c);
    }
  } else {
    for (int r = 0; r < ranks; ++r)
      for (bool perturb : {false, true}) {
        Case c;
        c.label = grasps + " rank " + std::to_string(r);
        c.perturb = perturb;
        c.request.grasps = grasps;
        c.request.rank = r;
        c.request.pieces = pieces;
        c.request.object = object;
        if (!mass.empty()) c.request.mass_kg = std::stod(mass);
        cases.push_back(c);
      }
  }

  std::vector<std::vector<Tally>> tally(cases.size(), std::vector<Tally>(names.size()));
  for (int rep = 0; rep < repeats; ++rep)
    for (size_t c = 0; c < cases.size(); ++c)
      for (size_t v = 0; v < names.size(); ++v) {
        PickupOptions o;
        o.perturb = cases[c].perturb;
        o.model = variant_options(names[v]);
        o.robot = variant_robot(names[v]);
        PickupResult res;
        if (cases[c].scene) {
          o.stop_on_failure = false;  // always the full 3 s
          const PickupScene* scene = o.robot == SimRobot::ArmHand ? cases[c].arm_scene : cases[c].scene;
          if (!scene) {
            tally[c][v].skipped = true;
            continue;
          }
          res = simulate_pickup(*scene, o);
        } else {
          SimulateRequest rq = cases[c].request;
          rq.options = o;
          simulate_grasp_file(rq, dir / ("case" + std::to_string(c)) / names[v], &res);
        }
        tally[c][v].wall_ratio.push_back(res.simulated_s / res.wall_s);
        tally[c][v].cpu_ratio.push_back(res.simulated_s / res.cpu_s);
        tally[c][v].last = res;
      }

  double load[3] = {0, 0, 0};
  if (getloadavg(load, 3) != 3) load[0] = load[1] = load[2] = -1;
  pong::Json out = {{"benchmark", "execute"}, {"repeats", repeats}, {"variants", names}, {"load_average_1_5_15", {load[0], load[1], load[2]}},
                    {"cases", pong::Json::array()}};
  for (size_t c = 0; c < cases.size(); ++c) {
    pong::Json jc = {{"object", cases[c].label}, {"perturbed", cases[c].perturb}, {"variants", pong::Json::object()}};
    if (cases[c].scene) jc["pieces"] = cases[c].pieces;
    for (size_t v = 0; v < names.size(); ++v) {
      const Tally& t = tally[c][v];
      if (t.skipped) {
        jc["variants"][names[v]] = "skipped: no arm + hand version of this case";
        continue;
      }
      pong::Json jv = result_summary(t.last);
      jv["realtime_factor_wall"] = {{"best", *std::max_element(t.wall_ratio.begin(), t.wall_ratio.end())},
                                    {"median", median(t.wall_ratio)}};
      jv["realtime_factor_cpu"] = {{"best", *std::max_element(t.cpu_ratio.begin(), t.cpu_ratio.end())},
                                   {"median", median(t.cpu_ratio)}};
      jc["variants"][names[v]] = jv;
    }
    out["cases"].push_back(jc);
  }
  fs::remove_all(dir);
  std::printf("%s\n", out.dump(2).c_str());
  return 0;
}
