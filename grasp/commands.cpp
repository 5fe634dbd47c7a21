#include "grasp/commands.h"

#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "datasets/core/error.h"
#include "datasets/core/json_io.h"
#include "grasp/grasp_json.h"
#include "grasp/synthesis_stage.h"

namespace pong::grasp {
namespace {

struct EvalArgs {
  std::string input;
  std::string out;
  std::optional<double> mu, sigma;
  std::optional<int> n_s, K, nodes;
  bool gradient = false;
  int64_t mc_samples = 0;
  uint64_t seed = 1;
};

void run_eval(const EvalArgs& a) {
  GraspFile file = read_grasp_file(a.input);
  if (a.mu) file.pyramid.mu = *a.mu;
  if (a.n_s) file.pyramid.n_s = *a.n_s;
  if (a.K) file.pong.K = *a.K;
  if (a.nodes) file.pong.nodes = *a.nodes;
  try {
    file.pyramid.check();
    file.pong.check();
    if (a.sigma && !(*a.sigma > 0.0)) throw InputError("sigma: must be > 0, got " + std::to_string(*a.sigma));
    if (a.mc_samples < 0) throw InputError("mc-samples: must be >= 0");
  } catch (const InputError& e) {
    throw InputError(std::string("option --") + e.what());
  }
  EvalSettings st;
  st.gradient = a.gradient;
  st.mc_samples = a.mc_samples;
  st.seed = a.seed;
  st.sigma = a.sigma;
  const auto metrics = evaluate_grasps(file, st);
  std::fputs(metrics_table(metrics).c_str(), stdout);
  if (!a.out.empty()) {
    write_json_atomic(a.out, metrics_to_json(file, st, metrics));
    std::printf("wrote %s\n", a.out.c_str());
  }
}

}  // namespace

// `pong grasp synthesize`: the grasp stage (synthesis_stage.h) on a surface folder or a dataset object.
static void add_synthesize(CLI::App& group) {
  struct Args {
    std::string input, out, config, objective, mode;
    std::optional<int> grasps;
    std::optional<int64_t> seed;
    std::optional<double> time_limit;
    std::optional<int> max_evaluations;
    bool quiet = false;
  };
  auto a = std::make_shared<Args>();
  auto* c = group.add_subcommand(
      "synthesize",
      "Synthesise grasps maximising the PONG bound (problem 13, NLopt SLSQP) for FR3 + Allegro (or a free hand) on a "
      "surface folder or a dataset object; writes grasps.json, scene.ply, preview.png");
  c->add_option("input", a->input, "surface folder (surface.json, mesh.ply, hulls/) or object (builtin name / folder)")
      ->required();
  c->add_option("--out,-o", a->out, "output folder (e.g. runs/x/grasp)")->required();
  c->add_option("--config", a->config, "JSON config (fields: grasp/synthesis_stage.h); flags below override it");
  c->add_option("--objective", a->objective, "pong (default), min_weight or ferrari_canny")
      ->check(CLI::IsMember({"pong", "min_weight", "ferrari_canny"}));
  c->add_option("--mode", a->mode, "arm_hand (default, 23 DoF) or free_hand (6 + 16 DoF)")
      ->check(CLI::IsMember({"arm_hand", "free_hand"}));
  c->add_option("--grasps", a->grasps, "independent starts (default 4)");
  c->add_option("--seed", a->seed, "sampler seed (default 0)");
  c->add_option("--max-evaluations", a->max_evaluations,
                "evaluation budget per SLSQP solve (default 1000; deterministic, unlike the time limit)");
  c->add_option("--time-limit", a->time_limit, "wall-clock safety limit per SLSQP solve, s (default 5)");
  c->add_flag("--quiet", a->quiet, "no progress output");
  c->callback([a] {
    Json cfg = Json::object();
    if (!a->config.empty()) cfg = JsonReader::from_file(a->config).raw();
    if (!a->objective.empty()) cfg["objective"] = a->objective;
    if (!a->mode.empty()) cfg["mode"] = a->mode;
    if (a->grasps) cfg["grasps"] = *a->grasps;
    if (a->seed) cfg["seed"] = *a->seed;
    if (a->time_limit) cfg["time_limit_s"] = *a->time_limit;
    if (a->max_evaluations) cfg["max_evaluations"] = *a->max_evaluations;
    if (a->quiet) cfg["quiet"] = true;
    const Json s = run_grasp_stage(a->input, a->out, cfg);
    std::printf("%s\n", s.dump(2).c_str());
  });
}

void add_commands(CLI::App& app) {
  auto* group = app.add_subcommand("grasp", "Grasp metrics (min-weight, Ferrari-Canny, the PONG bound) and grasp synthesis");
  group->require_subcommand(1);
  auto args = std::make_shared<EvalArgs>();
  auto* eval = group->add_subcommand("eval", "Evaluate grasps given as JSON (schema: grasp/grasp_json.h)");
  eval->add_option("grasps", args->input, "grasps.json: contacts, inward normals, optional frames and sigmas")
      ->required();
  eval->add_option("--out,-o", args->out, "write every metric to this JSON file");
  eval->add_option("--mu", args->mu, "friction coefficient (overrides the file; default 0.7)");
  eval->add_option("--n-s", args->n_s, "friction pyramid sides (overrides the file; default 4)");
  eval->add_option("--K", args->K, "PONG search directions per finger (overrides the file; default 8)");
  eval->add_option("--nodes", args->nodes, "Gauss-Legendre nodes per polygon edge (default 16)");
  eval->add_option("--sigma", args->sigma, "sigma for grasps that give none (else PONG is skipped for them)");
  eval->add_flag("--gradient", args->gradient, "include dL_fc/d(x, n, t1, t2, sigma) in the output");
  eval->add_option("--mc-samples", args->mc_samples, "Monte Carlo samples of P_fc per grasp (0: off)");
  eval->add_option("--seed", args->seed, "Monte Carlo seed (grasp g uses seed + g)");
  eval->callback([args] { run_eval(*args); });
  add_synthesize(*group);
}

}  // namespace pong::grasp
