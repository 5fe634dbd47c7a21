// Grasp-metric benchmarks, single-threaded, side by side in one run:
//  - PongFast/*: L_fc + full gradient, 4 fingers, n_s = 4, K = 8, 16 nodes, warm-started dense ray shooter
//  - PongGlpk/*: the straightforward path, one GLPK LP per (finger, edge, direction) from GLPK's
//    standard basis (n_f n_s K = 128 LPs) and GLPK's l*, same quadrature and gradient assembly
//  - MinWeightGrad: l* + gradient (dense simplex); MinWeightGlpk: l* by GLPK
//  - FerrariCanny: L1 epsilon via qhull
// Each benchmark cycles through the same 64 random force-closure grasps (fixed seed).
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "grasp/ferrari_canny.h"
#include "grasp/glpk_reference.h"
#include "grasp/min_weight.h"
#include "grasp/pong_bound.h"

namespace {

using namespace pong::grasp;

struct Fixture {
  std::vector<ContactSet> grasps;
  std::vector<Eigen::Matrix2Xd> sigmas;
};

const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture f;
    std::mt19937_64 rng(2024);
    std::normal_distribution<double> N(0.0, 1.0);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    auto unit = [&] { return Eigen::Vector3d(N(rng), N(rng), N(rng)).normalized(); };
    while (f.grasps.size() < 64) {
      const double R = 0.02 + 0.04 * U(rng);
      Eigen::Matrix3Xd x(3, 4), n(3, 4);
      for (int i = 0; i < 4; ++i) {
        const Eigen::Vector3d d = unit();
        x.col(i) = R * d;
        n.col(i) = (-d + 0.4 * U(rng) * unit()).normalized();
      }
      const ContactSet c = make_contacts(x, n);
      const MinWeightResult m = min_weight(c, PyramidOptions{});
      if (!m.force_closure || m.lbar_star < 0.05) continue;
      f.grasps.push_back(c);
      Eigen::Matrix2Xd s(2, 4);
      for (int i = 0; i < 4; ++i) s.col(i) = Eigen::Vector2d(0.05 + 0.3 * U(rng), 0.05 + 0.3 * U(rng));
      f.sigmas.push_back(s);
    }
    return f;
  }();
  return f;
}

PongOptions bench_options() {
  PongOptions o;
  o.K = 8;
  o.nodes = 16;
  return o;
}

void PongFast(benchmark::State& st) {
  const Fixture& f = fixture();
  PongEvaluator ev(bench_options(), PyramidOptions{});
  size_t i = 0;
  double sum = 0.0;
  for (auto _ : st) {
    const PongResult& r = ev.evaluate(f.grasps[i % 64], f.sigmas[i % 64], true);
    sum += r.L + r.gradient.x(0, 0);
    ++i;
  }
  benchmark::DoNotOptimize(sum);
  st.counters["lps_per_eval"] = 4 * 4 * 8;
}
BENCHMARK(PongFast)->Name("PongFast/L_fc+grad/nf4_ns4_K8_nodes16")->Unit(benchmark::kMicrosecond);

void PongFastValueOnly(benchmark::State& st) {
  const Fixture& f = fixture();
  PongEvaluator ev(bench_options(), PyramidOptions{});
  size_t i = 0;
  double sum = 0.0;
  for (auto _ : st) {
    sum += ev.evaluate(f.grasps[i % 64], f.sigmas[i % 64], false).L;
    ++i;
  }
  benchmark::DoNotOptimize(sum);
}
BENCHMARK(PongFastValueOnly)->Name("PongFast/L_fc/nf4_ns4_K8_nodes16")->Unit(benchmark::kMicrosecond);

void PongGlpk(benchmark::State& st) {
  const Fixture& f = fixture();
  size_t i = 0;
  double sum = 0.0;
  for (auto _ : st) {
    const PongResult r = pong_bound_glpk(f.grasps[i % 64], f.sigmas[i % 64], PyramidOptions{}, bench_options(), true);
    sum += r.L + r.gradient.x(0, 0);
    ++i;
  }
  benchmark::DoNotOptimize(sum);
  st.counters["lps_per_eval"] = 4 * 4 * 8;
}
BENCHMARK(PongGlpk)->Name("PongGlpk/L_fc+grad/nf4_ns4_K8_nodes16")->Unit(benchmark::kMicrosecond);

void MinWeightGrad(benchmark::State& st) {
  const Fixture& f = fixture();
  size_t i = 0;
  double sum = 0.0;
  for (auto _ : st) {
    const MinWeightResult r = min_weight(f.grasps[i % 64], PyramidOptions{}, MinWeightOptions{}, true);
    sum += r.l_star + r.gradient.x(0, 0);
    ++i;
  }
  benchmark::DoNotOptimize(sum);
}
BENCHMARK(MinWeightGrad)->Name("MinWeight/l*+grad/nf4_ns4")->Unit(benchmark::kMicrosecond);

void MinWeightGlpk(benchmark::State& st) {
  const Fixture& f = fixture();
  size_t i = 0;
  double sum = 0.0;
  for (auto _ : st) {
    sum += glpk_min_weight(wrench_matrix(f.grasps[i % 64], PyramidOptions{})).value;
    ++i;
  }
  benchmark::DoNotOptimize(sum);
}
BENCHMARK(MinWeightGlpk)->Name("MinWeightGlpk/l*/nf4_ns4")->Unit(benchmark::kMicrosecond);

void FerrariCanny(benchmark::State& st) {
  const Fixture& f = fixture();
  size_t i = 0;
  double sum = 0.0;
  for (auto _ : st) {
    sum += ferrari_canny_l1(f.grasps[i % 64], PyramidOptions{}).epsilon;
    ++i;
  }
  benchmark::DoNotOptimize(sum);
}
BENCHMARK(FerrariCanny)->Name("FerrariCanny/L1_qhull/nf4_ns4")->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
