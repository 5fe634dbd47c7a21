#include "grasp/commands.h"

#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "datasets/core/error.h"
#include "datasets/core/json_io.h"
#include "grasp/grasp_json.h"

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

void add_commands(CLI::App& app) {
  auto* group = app.add_subcommand("grasp", "Grasp metrics: min-weight, Ferrari-Canny, the PONG bound");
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
}

}  // namespace pong::grasp
