// pong_bench_synthesis: grasp synthesis on the dataset objects with ground-truth surfaces (issue 6's
// targets): median time per feasible grasp, the share of (object, start) pairs feasible within the
// resamples, and the curvature at the contacts of PONG versus min-weight grasps on the same starts.
//
//   pong_bench_synthesis [--objects camera,teacup,...] [--starts 8] [--mode arm_hand|free_hand]
//                        [--objectives pong,min_weight] [--seed 0] [--out synthesis.json]
//                        [--time-limit 1] [--resamples 3] [--no-warm-start] [--warm-until-feasible]
//                        [--support off,0.2]   support-constraint variants (synthesis_problem.h, ours):
//                                              "off" or a margin; each run on the same starts per object,
//                                              alternated inside each object, reported as "<objective>@<variant>"
// Prints one JSON document (per object and objective: feasible/starts, median and all per-grasp
// seconds (wall clock and CPU time of the solving thread), L_fc, lbar*, mean |mean curvature| and max
// |kappa| at the contacts, and per start every attempt with the constraint classes violated at its end:
// "ik" (no initial guess), "joint_limits", "surface", "lbar", "penetration", "collision", "table", "self")
// and a summary table.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "datasets/core/error.h"
#include "datasets/core/json_io.h"
#include "datasets/mesher.h"
#include "datasets/object.h"
#include "grasp/synthesis.h"
#include "grasp/synthesis_stage.h"
#include "surface/extract.h"

using namespace pong;

namespace {

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  size_t a = 0;
  while (a <= s.size()) {
    const size_t b = s.find(',', a);
    out.push_back(s.substr(a, b == std::string::npos ? std::string::npos : b - a));
    if (b == std::string::npos) break;
    a = b + 1;
  }
  return out;
}

double median(std::vector<double> v) {
  if (v.empty()) return -1;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> objects = {"camera", "teacup", "rubiks_cube", "tape_dispenser", "teddy_bear"};
  std::vector<std::string> objectives = {"pong", "min_weight"};
  int starts = 8;
  uint64_t seed = 0;
  std::string mode = "arm_hand", out;
  // Collision broad phase variants (grasp/collision.h DistanceOptions::box_bounds): "box" (default,
  // separating-axis bounds), "sphere" (bounding spheres only); several are run one after the other per
  // object and objective, on the same starts, and reported as "<objective>@<bounds>".
  std::vector<std::string> bounds = {"box"};
  std::vector<std::string> supports = {"off"};
  // The summary key of an objective under a broad-phase and a support variant.
  const auto label = [&bounds, &supports](const std::string& objective, const std::string& bound,
                                          const std::string& support) {
    std::string l = bounds.size() > 1 ? objective + "@" + bound : objective;
    if (supports.size() > 1 || supports[0] != "off") l += "@support_" + support;
    return l;
  };
  double cutoff = grasp::DistanceOptions{}.cutoff;
  grasp::SynthesisOptions defaults;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "pong_bench_synthesis: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--objects") objects = split(next());
    else if (a == "--objectives") objectives = split(next());
    else if (a == "--starts") starts = std::stoi(next());
    else if (a == "--seed") seed = std::stoull(next());
    else if (a == "--mode") mode = next();
    else if (a == "--out") out = next();
    else if (a == "--time-limit") defaults.solver.time_limit_s = std::stod(next());
    else if (a == "--max-evaluations") defaults.solver.max_evaluations = std::stoi(next());
    else if (a == "--bounds") bounds = split(next());
    else if (a == "--support") supports = split(next());
    else if (a == "--cutoff") cutoff = std::stod(next());
    else if (a == "--resamples") defaults.resamples = std::stoi(next());
    else if (a == "--no-warm-start") defaults.min_weight_warm_start = false;
    else if (a == "--warm-until-feasible") defaults.warm_start_until_feasible = true;
    else if (a == "--warm-converge") defaults.warm_start_until_feasible = false;
    else {
      std::fprintf(stderr, "usage: pong_bench_synthesis [--objects a,b] [--starts N] [--mode arm_hand|free_hand] "
                           "[--objectives pong,min_weight] [--seed S] [--out file.json]\n"
                           "       [--time-limit S] [--max-evaluations N] [--resamples N] [--no-warm-start] "
                           "[--warm-until-feasible | --warm-converge]\n       [--bounds box,sphere] [--cutoff M] [--support off,0.2]\n");
      return a == "--help" ? 0 : 2;
    }
  }
  try {
    const grasp::RobotMode rm = mode == "free_hand" ? grasp::RobotMode::FreeHand : grasp::RobotMode::ArmHand;
    grasp::RobotModel robot = grasp::RobotModel::load(
        rm == grasp::RobotMode::ArmHand ? grasp::default_urdf() : grasp::default_hand_urdf(),
        grasp::RobotConfig::from_file(grasp::default_robot_config()), rm);
    Eigen::Isometry3d T = Eigen::Isometry3d(Eigen::Translation3d(0.5, 0, 0));
    if (rm == grasp::RobotMode::FreeHand) robot.set_nominal_palm_pose(T);
    Json results = Json::array();
    std::map<std::string, std::vector<double>> all_seconds, all_cpu, all_L;
    std::map<std::string, int> total_starts, total_feasible;
    std::map<std::string, std::map<std::string, int>> failures, final_failures;
    std::printf("%-15s %-11s %9s %10s %10s %10s %10s %12s\n", "object", "objective", "feasible", "median s",
                "median cpu", "mean L_fc", "mean lbar*", "|H| contacts");
    for (const std::string& name : objects) {
      const auto t0 = std::chrono::steady_clock::now();
      const datasets::Object object = datasets::resolve_object(name);
      const auto surface = surface::load_surface(name);
      std::vector<TriangleMesh> pieces;
      try {
        for (auto& p : grasp::collision_pieces(object.mesh)) pieces.push_back(std::move(p));
      } catch (const std::exception& e) {
        std::printf("%-15s decomposition failed: %s\n", name.c_str(), e.what());
        results.push_back({{"object", name}, {"error", e.what()}});
        continue;
      }
      const double setup_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      grasp::CollisionWorld world(robot);
      world.set_object(pieces, T);
      world.set_default_table();
      const grasp::ObjectBox box = grasp::object_box(object.mesh);
      for (const std::string& objective_name : objectives)
      for (const std::string& bound : bounds)
      for (const std::string& support : supports) {
        if (bound != "box" && bound != "sphere") throw InputError("--bounds: expected box or sphere, got '" + bound + "'");
        const std::string objective = label(objective_name, bound, support);
        grasp::ProblemOptions po;
        if (support != "off") {
          po.support.enabled = true;
          try {
            po.support.margin = std::stod(support);
          } catch (const std::exception&) {
            throw InputError("--support: expected off or a margin, got '" + support + "'");
          }
        }
        po.objective = grasp::parse_objective(objective_name);
        po.distance.box_bounds = bound == "box";
        po.distance.cutoff = cutoff;
        grasp::GraspProblem problem(robot, *surface, world, T, po);
        grasp::SynthesisOptions so = defaults;
        so.grasps = starts;
        so.seed = seed;
        so.quiet = true;
        const grasp::SynthesisResult r = grasp::synthesize(problem, *surface, box, so);
        std::vector<double> secs, cpu, L, lbar, H, kmax;
        Json per = Json::array();
        for (const auto& g : r.grasps) {
          Json history = Json::array();
          for (const auto& a : g.history) history.push_back(a.to_json());
          per.push_back({{"start", g.index}, {"feasible", g.feasible}, {"attempts", g.attempts},
                         {"seconds", g.solve_seconds}, {"cpu_seconds", g.cpu_seconds}, {"status", g.solver_status},
                         {"L_fc", g.evaluation.L_fc}, {"lbar_star", g.evaluation.lbar_star},
                         {"failure", g.failure_kind()}, {"warm_started", g.warm_started}, {"history", history}});
          // Every failed attempt (also of grasps feasible on a later resample) by its first violated class.
          for (const auto& a : g.history)
            if (!a.feasible) ++failures[objective][a.kinds.empty() ? "unknown" : a.kinds.front()];
          if (!g.feasible) {
            ++final_failures[objective][g.failure_kind()];
            continue;
          }
          secs.push_back(g.solve_seconds);
          cpu.push_back(g.cpu_seconds);
          L.push_back(g.evaluation.L_fc);
          lbar.push_back(g.evaluation.lbar_star);
          for (const auto& c : g.evaluation.contacts) {
            H.push_back(std::abs(0.5 * (c.kappa1 + c.kappa2)));
            kmax.push_back(std::max(std::abs(c.kappa1), std::abs(c.kappa2)));
          }
        }
        auto mean = [](const std::vector<double>& v) {
          double s = 0;
          for (double x : v) s += x;
          return v.empty() ? -1.0 : s / v.size();
        };
        total_starts[objective] += starts;
        total_feasible[objective] += r.feasible;
        all_seconds[objective].insert(all_seconds[objective].end(), secs.begin(), secs.end());
        all_cpu[objective].insert(all_cpu[objective].end(), cpu.begin(), cpu.end());
        all_L[objective].insert(all_L[objective].end(), L.begin(), L.end());
        std::printf("%-15s %-11s %5d/%-3d %10.3f %10.3f %10.4f %10.3f %12.1f\n", name.c_str(), objective.c_str(),
                    r.feasible, starts, median(secs), median(cpu), mean(L), mean(lbar), mean(H));
        std::fflush(stdout);
        results.push_back({{"object", name}, {"objective", objective}, {"mode", mode}, {"starts", starts},
                           {"feasible", r.feasible}, {"median_seconds_per_feasible", median(secs)},
                           {"median_cpu_seconds_per_feasible", median(cpu)},
                           {"total_seconds", r.seconds}, {"setup_seconds", setup_s}, {"mean_L_fc", mean(L)},
                           {"mean_lbar_star", mean(lbar)}, {"mean_abs_mean_curvature_at_contacts", mean(H)},
                           {"mean_max_abs_kappa_at_contacts", mean(kmax)}, {"pieces", pieces.size()},
                           {"grasps", per}});
      }
    }
    auto mean_of = [](const std::vector<double>& v) {
      double sum = 0;
      for (double x : v) sum += x;
      return v.empty() ? -1.0 : sum / v.size();
    };
    Json summary = Json::object();
    std::vector<std::string> labels;
    for (const std::string& objective : objectives)
      for (const std::string& bound : bounds)
        for (const std::string& support : supports) labels.push_back(label(objective, bound, support));
    for (const std::string& objective : labels) {
      const int n = total_starts[objective], f = total_feasible[objective];
      summary[objective] = {{"starts", n}, {"feasible", f}, {"feasible_fraction", n ? double(f) / n : 0.0},
                            {"median_seconds_per_feasible", median(all_seconds[objective])},
                            {"median_cpu_seconds_per_feasible", median(all_cpu[objective])},
                            {"mean_L_fc", mean_of(all_L[objective])},
                            {"failed_attempts_by_kind", failures[objective]},
                            {"infeasible_starts_by_kind", final_failures[objective]}};
      std::printf("summary %-11s: %d/%d starts feasible within %d resamples; median %.3f s (cpu %.3f s) per feasible "
                  "grasp; mean L_fc %.4f; failed attempts:",
                  objective.c_str(), f, n, defaults.resamples, median(all_seconds[objective]),
                  median(all_cpu[objective]), mean_of(all_L[objective]));
      for (const auto& [k, c] : failures[objective]) std::printf(" %s %d", k.c_str(), c);
      std::printf("\n");
    }
    const Json doc{{"benchmark", "pong_bench_synthesis"},
                   {"objectives", objectives},
                   {"seed", seed},
                   {"time_limit_s", defaults.solver.time_limit_s},
                   {"max_evaluations", defaults.solver.max_evaluations},
                   {"bounds", bounds},
                   {"support", supports},
                   {"cutoff_m", cutoff},
                   {"resamples", defaults.resamples},
                   {"min_weight_warm_start", defaults.min_weight_warm_start},
                   {"warm_start_until_feasible", defaults.warm_start_until_feasible},
                   {"summary", summary},
                   {"results", results}};
    if (!out.empty()) write_json_atomic(out, doc);
    else std::printf("%s\n", doc.dump(2).c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pong_bench_synthesis: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
