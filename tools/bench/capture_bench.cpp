// Synthetic capture benchmark (issue 2 target: 64 views at 256x256 of a 100k-triangle object in
// under 10 s on 2 cores). Run:
//   build/release/tools/bench/pong_bench_capture --benchmark_format=json --benchmark_out=capture_bench.json
// The object is the builtin teddy bear decimated to 100k triangles; wall-clock (real) time is reported
// because rendering uses every core.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <unistd.h>

#include "capture/plan.h"
#include "capture/renderer.h"
#include "capture/synthetic.h"
#include "datasets/object.h"

namespace {

using namespace pong;

const datasets::Object& bench_object() {
  static const datasets::Object object = [] {
    datasets::BuiltinOptions o;
    o.target_faces = 100000;
    return datasets::make_builtin_object("teddy_bear", o);
  }();
  return object;
}

capture::SyntheticOptions bench_options() {
  capture::SyntheticOptions o;
  o.plan.views = 64;
  o.plan.width = o.plan.height = 256;
  o.quiet = true;
  return o;
}

void BM_BuildBvh(benchmark::State& state) {
  const auto& obj = bench_object();
  for (auto _ : state) {
    capture::Renderer r(obj.mesh, capture::RenderOptions{});
    benchmark::DoNotOptimize(&r);
  }
  state.counters["triangles"] = static_cast<double>(obj.mesh.num_faces());
}
BENCHMARK(BM_BuildBvh)->Unit(benchmark::kMillisecond)->UseRealTime();

// Rendering only (colour with 4 samples per pixel, mask, depth, normals), 64 views.
void BM_Render64Views256(benchmark::State& state) {
  const auto& obj = bench_object();
  const auto opts = bench_options();
  const capture::Plan plan = capture::synthetic_plan(obj, opts);
  capture::Renderer r(obj.mesh, opts.render);
  for (auto _ : state)
    for (size_t i = 0; i < plan.views.size(); ++i)
      benchmark::DoNotOptimize(r.render(plan.intrinsics, plan.views[i].c2w_gl, static_cast<int>(i)));
  state.counters["triangles"] = static_cast<double>(obj.mesh.num_faces());
  state.counters["views"] = 64;
}
BENCHMARK(BM_Render64Views256)->Unit(benchmark::kMillisecond)->UseRealTime();

// The whole synthetic capture: BVH, 64 views, PNG images, masks, depth and normal maps, JSON.
void BM_SyntheticCapture64Views256(benchmark::State& state) {
  const auto& obj = bench_object();
  const auto opts = bench_options();
  const auto dir = std::filesystem::temp_directory_path() / ("pong_bench_capture_" + std::to_string(::getpid()));
  for (auto _ : state) capture::render_synthetic_capture(obj, opts, dir);
  std::filesystem::remove_all(dir);
  state.counters["triangles"] = static_cast<double>(obj.mesh.num_faces());
}
BENCHMARK(BM_SyntheticCapture64Views256)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);

}  // namespace

BENCHMARK_MAIN();
