// Benchmarks of the reconstruct stage (JSON on stdout, progress on stderr).
//
// solvers <capture>: L-BFGS (GradientProblemSolver) against Levenberg-Marquardt with CGNR on the same
//   data: the same initial grid (visual hull at --cells), the same sequence of ray subsets; each
//   method runs solves until --budget-s seconds of solver time, and after each solve the held-out
//   PSNR is measured (not timed). Reports the curves and the time each method needs to reach
//   fixed PSNR levels.
// objects <work dir>: for each dataset object, `pong capture render <object> --views 64 --size
//   200x200` then `pong reconstruct fit` (defaults, extra options after `--`) in a separate process,
//   and reports held-out PSNR / SSIM, depth errors, fit time, CPU time, peak RSS and the load average
//   from its metrics.json; the fits go to <work dir>/<object>/<--fit-name, default fit>.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "capture/transforms.h"
#include "datasets/core/error.h"
#include "datasets/core/json_io.h"
#include "reconstruct/fit.h"
#include "reconstruct/render.h"

using namespace pong;
using namespace pong::reconstruct;
namespace fs = std::filesystem;

namespace {

std::string arg_value(int argc, char** argv, const std::string& name, const std::string& fallback) {
  for (int i = 0; i + 1 < argc; ++i)
    if (argv[i] == name) return argv[i + 1];
  return fallback;
}

// 1-minute load average of the machine (/proc/loadavg), NaN where unavailable: absolute times on a
// shared machine mean little without it.
double load_average() {
  std::FILE* f = std::fopen("/proc/loadavg", "r");
  double l = std::nan("");
  if (f) {
    if (std::fscanf(f, "%lf", &l) != 1) l = std::nan("");
    std::fclose(f);
  }
  return l;
}

Json run_solver(const Dataset& data, const FitOptions& o, Solver solver, int cells, double budget, int rays, int iters) {
  Grid grid;
  Occupancy occ;
  const Bounds bounds = choose_bounds(data, o.bounds);
  FitOptions fo = o;
  fo.resolution = cells;
  initial_grid(data, bounds, fo, cells, &grid, &occ);
  Trainer t(data, fo, grid, occ);
  MarchOptions m = fo.march;
  Json curve = Json::array();
  double solver_s = 0;
  const EvalResult e0 = evaluate_views(t.grid(), render_occupancy(t.grid(), m), m, data.test, o.threads);
  curve.push_back({{"seconds", 0.0}, {"heldout_psnr_db", e0.psnr}, {"loss", t.objective(nullptr)}});
  for (int s = 0; solver_s < budget; ++s) {
    t.sample_rays(rays, 1000 + s);  // same subsets for both solvers
    const auto t0 = std::chrono::steady_clock::now();
    const SolveReport r = solver == Solver::kLbfgs ? t.solve_lbfgs(iters) : t.solve_lm(iters);
    solver_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const EvalResult e = evaluate_views(t.grid(), render_occupancy(t.grid(), m), m, data.test, o.threads);
    curve.push_back({{"seconds", solver_s}, {"heldout_psnr_db", e.psnr}, {"loss", r.loss}, {"iterations", r.iterations},
                     {"evaluations", r.evaluations}});
    std::fprintf(stderr, "[bench] %s solve %d: %.1f s, held-out PSNR %.2f dB, loss %.4g\n", solver_name(solver).c_str(),
                 s + 1, solver_s, e.psnr, r.loss);
  }
  Json to = Json::object();
  for (double target : {20.0, 22.0, 24.0, 26.0, 28.0, 30.0}) {
    Json v = nullptr;
    for (const auto& p : curve)
      if (p["heldout_psnr_db"].get<double>() >= target) {
        v = p["seconds"];
        break;
      }
    char key[32];
    std::snprintf(key, sizeof key, "%.0f_db", target);
    to[key] = v;
  }
  return {{"solver", solver_name(solver)}, {"rays_per_solve", rays}, {"iterations_per_solve", iters},
          {"curve", curve}, {"seconds_to_psnr", to}};
}

int solvers(int argc, char** argv) {
  const fs::path cap_path = argv[2];
  const int cells = std::stoi(arg_value(argc, argv, "--cells", "64"));
  const double budget = std::stod(arg_value(argc, argv, "--budget-s", "40"));
  const int rays_lbfgs = std::stoi(arg_value(argc, argv, "--rays", "16384"));
  const int rays_lm = std::stoi(arg_value(argc, argv, "--lm-rays", arg_value(argc, argv, "--rays", "16384")));
  const int it_lbfgs = std::stoi(arg_value(argc, argv, "--lbfgs-iterations", "30"));
  const int it_lm = std::stoi(arg_value(argc, argv, "--lm-iterations", "5"));
  const capture::Capture cap = capture::read_capture(cap_path);
  const Dataset data = load_dataset(cap, {});
  FitOptions o;
  o.loss.distortion = 0;  // the LM residuals have no distortion term: both solvers minimise the same F
  o.threads = std::stoi(arg_value(argc, argv, "--threads", "2"));
  o.march.background = fit_background(data);
  Json out = {{"benchmark", "reconstruct solvers"},
              {"capture", fs::absolute(cap_path).string()},
              {"cells", cells},
              {"threads", o.threads},
              {"budget_s", budget},
              {"results", {run_solver(data, o, Solver::kLbfgs, cells, budget, rays_lbfgs, it_lbfgs),
                           run_solver(data, o, Solver::kLmCgnr, cells, budget, rays_lm, it_lm)}}};
  std::printf("%s\n", out.dump(2).c_str());
  return 0;
}

int objects(int argc, char** argv) {
  const fs::path work = argv[2];
  std::string list = arg_value(argc, argv, "--objects", "camera,teacup,rubiks_cube,tape_dispenser,teddy_bear,sphere,box,rounded_box,cylinder");
  const std::string views = arg_value(argc, argv, "--views", "64"), size = arg_value(argc, argv, "--size", "200");
  // Fits go to <work>/<object>/<fit name>: several settings can share one set of captures.
  const std::string fit_name = arg_value(argc, argv, "--fit-name", "fit");
  if (fit_name.empty() || fit_name == "capture" || fit_name.find('/') != std::string::npos)
    throw InputError("--fit-name: '" + fit_name + "' must be a plain folder name other than 'capture'");
  std::string extra;
  for (int i = 0; i < argc; ++i)
    if (std::string(argv[i]) == "--")
      for (int k = i + 1; k < argc; ++k) extra += std::string(" ") + argv[k];
  fs::create_directories(work);
  Json rows = Json::array();
  size_t pos = 0;
  while (pos <= list.size()) {
    const size_t comma = list.find(',', pos);
    const std::string obj = list.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
    pos = comma == std::string::npos ? list.size() + 1 : comma + 1;
    const fs::path cap = work / obj / "capture", fit = work / obj / fit_name;
    if (!fs::exists(cap / "transforms.json")) {
      const std::string cmd = std::string(PONG_BINARY) + " capture render " + obj + " --views " + views + " --size " +
                              size + "x" + size + " -q --out " + cap.string() + " 1>&2";
      if (std::system(cmd.c_str()) != 0) throw Error("bench: failed: " + cmd);
    }
    // The child's stdout goes to stderr: stdout carries only this benchmark's JSON.
    const std::string cmd = std::string(PONG_BINARY) + " reconstruct fit " + cap.string() + " --out " + fit.string() + extra + " 1>&2";
    std::fprintf(stderr, "[bench] %s\n", cmd.c_str());
    const double load_before = load_average();
    if (std::system(cmd.c_str()) != 0) throw Error("bench: failed: " + cmd);
    const JsonReader m = JsonReader::from_file(fit / "metrics.json");
    rows.push_back({{"object", obj},
                    {"heldout_psnr_db", m.at("heldout").at("psnr_db").number()},
                    {"heldout_psnr_object_db", m.at("heldout").at("psnr_object_db").raw()},
                    {"heldout_ssim", m.at("heldout").at("ssim").number()},
                    {"heldout_depth_error_median_m", m.at("heldout").at("depth_error_median").raw()},
                    {"heldout_median_depth_error_median_m",
                     m.at("heldout").has("median_depth_error_median") ? m.at("heldout").at("median_depth_error_median").raw()
                                                                      : Json(nullptr)},
                    {"train_psnr_db_last_solve", m.at("solves").raw().back().at("train_psnr_db")},
                    {"load_average_before", load_before},
                    {"load_average_after", load_average()},
                    {"fit_seconds", m.at("fit").at("fit_seconds").number()},
                    {"process_cpu_seconds", m.at("process_cpu_seconds").number()},
                    {"peak_rss_bytes", m.at("peak_rss_bytes").integer()},
                    {"active_points", m.at("active_points").integer()}});
    std::fprintf(stderr, "[bench] %s: PSNR %.2f dB, fit %.1f s\n", obj.c_str(), rows.back()["heldout_psnr_db"].get<double>(),
                 rows.back()["fit_seconds"].get<double>());
  }
  Json out = {{"benchmark", "reconstruct objects"}, {"views", views}, {"size", size}, {"fit_options", extra}, {"results", rows}};
  std::printf("%s\n", out.dump(2).c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string mode = argc > 2 ? argv[1] : "";
    if (mode == "solvers") return solvers(argc, argv);
    if (mode == "objects") return objects(argc, argv);
    std::fprintf(stderr,
                 "usage: pong_bench_reconstruct solvers <capture> [--cells 64] [--budget-s 40] [--rays N] [--lm-rays N]\n"
                 "       pong_bench_reconstruct objects <work dir> [--objects a,b] [--views 64] [--size 200] [--fit-name fit] [-- fit options]\n");
    return 64;
  } catch (const Error& e) {
    std::fprintf(stderr, "pong_bench_reconstruct: error: %s\n", e.what());
    return e.exit_code();
  }
}
