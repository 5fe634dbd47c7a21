// Surface-stage benchmarks (see surface_bench.cmake). Inputs are synthetic and deterministic:
// a density grid of a smooth non-convex blob (a sphere with a bump and a dent), the builtin
// objects for the decomposition.
#include <benchmark/benchmark.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <cmath>
#include <functional>
#include <map>
#include <memory>
#include <random>

#include "datasets/mesher.h"
#include "datasets/object.h"
#include "reconstruct/grid.h"
#include "surface/column_winding.h"
#include "surface/concavity_decomposition.h"
#include "surface/convex_decomposition.h"
#include "surface/density_surface.h"
#include "surface/enclosed_voids.h"
#include "surface/extract.h"
#include "surface/marching_cubes.h"
#include "surface/mesh_sdf_surface.h"

using namespace pong;
using namespace pong::surface;
using Eigen::Vector3d;

namespace {

double blob_sdf(const Vector3d& x) {
  const double s = x.norm() - 0.05;
  const double bump = (x - Vector3d(0.04, 0, 0.02)).norm() - 0.02;
  const double dent = (x - Vector3d(-0.05, 0.0, 0.0)).norm() - 0.02;
  return std::max(std::min(s, bump), -dent);
}

reconstruct::Grid blob_grid(int cells) {
  reconstruct::Grid g = reconstruct::Grid::covering(
      Eigen::AlignedBox3d(Vector3d::Constant(-0.08), Vector3d::Constant(0.08)), cells, 1.0, 0.0f);
  for (int i = 0; i < g.dims.x(); ++i)
    for (int j = 0; j < g.dims.y(); ++j)
      for (int k = 0; k < g.dims.z(); ++k) {
        const double rho = std::max(100 * reconstruct::sigmoid(-blob_sdf(g.point_position(i, j, k)) / 1e-3), 1e-30);
        g.at(i, j, k)[0] = float(reconstruct::softplus_inverse(rho));
      }
  return g;
}

const DensitySurface& blob_surface(int cells) {
  static std::map<int, std::unique_ptr<DensitySurface>> cache;
  auto& s = cache[cells];
  if (!s) s = std::make_unique<DensitySurface>(blob_grid(cells), 1.0, 50.0);
  return *s;
}

// Marching cubes + cleaning (largest component, Newton projection, orientation); arg 1: with the
// CGAL watertight check; arg 2: with the extraction's default mesh smoothing (ExtractOptions, 0: none).
void BM_MarchingCubes(benchmark::State& state) {
  const int n = int(state.range(0));
  const DensitySurface& s = blob_surface(n);
  MeshOptions o;
  o.check = state.range(1) != 0;
  if (state.range(2) != 0) o.smoothing = ExtractOptions{}.mesh_smoothing;
  MeshStats st;
  for (auto _ : state) {
    TriangleMesh m = extract_mesh(s.smoothed_density(), 50.0, true, o, &s, &st);
    benchmark::DoNotOptimize(m.vertices.data());
  }
  state.counters["faces"] = double(st.faces);
  state.counters["contour_s"] = st.seconds_contour;
  state.counters["clean_s"] = st.seconds_clean;
  state.counters["check_s"] = st.seconds_check;
  state.counters["smooth_s"] = st.smoothing.seconds;
}
BENCHMARK(BM_MarchingCubes)
    ->Args({128, 0, 0})->Args({128, 1, 0})->Args({256, 0, 0})->Args({256, 1, 0})
    ->Args({128, 0, 1})->Args({256, 0, 1})->Args({256, 1, 1})
    ->Unit(benchmark::kMillisecond)->UseRealTime();

// Filling the enclosed voids of the blob's smoothed density (enclosed_voids.h, radius 2 voxels, the
// extract default) at 128^3 and 256^3: the step the surface stage runs before marching cubes.
void BM_FillEnclosedVoids(benchmark::State& state) {
  const DensitySurface& s = blob_surface(int(state.range(0)));
  VoidFilling st;
  for (auto _ : state) {
    state.PauseTiming();
    ScalarGrid d = s.smoothed_density();
    state.ResumeTiming();
    st = fill_enclosed_voids(d, 50.0, 2);
    benchmark::DoNotOptimize(d.values.data());
  }
  state.counters["points"] = double(s.smoothed_density().num_points());
  state.counters["filled"] = double(st.filled_points);
}
BENCHMARK(BM_FillEnclosedVoids)->Arg(128)->Arg(256)->Unit(benchmark::kMillisecond)->UseRealTime();

// Guided cavity filling (enclosed_voids.h fill_cavities_guided) of the blob's smoothed density at
// 128^3 and 256^3, with a table plane under it (z = -0.05: the blob's lowest point) closing the
// outside from below; arg 1: the guide sigma in voxels (0: the density itself, no extra smoothing).
// The default blob smoothing is 1.5 voxels, so a 2.5-voxel guide adds a 2-voxel Gaussian.
void BM_FillCavitiesGuided(benchmark::State& state) {
  const DensitySurface& s = blob_surface(int(state.range(0)));
  CavityFillOptions o;
  o.enabled = true;
  o.guide_sigma_voxels = double(state.range(1)) / 10;
  CavityFilling st;
  for (auto _ : state) {
    state.PauseTiming();
    ScalarGrid d = s.smoothed_density();
    state.ResumeTiming();
    st = fill_cavities_guided(d, 50.0, s.smoothing_m(), o, -0.05);
    benchmark::DoNotOptimize(d.values.data());
  }
  state.counters["points"] = double(s.smoothed_density().num_points());
  state.counters["filled"] = double(st.filled_points);
}
BENCHMARK(BM_FillCavitiesGuided)->Args({128, 0})->Args({128, 25})->Args({256, 0})->Args({256, 25})
    ->Unit(benchmark::kMillisecond)->UseRealTime();

// One query: value + gradient + Hessian (arg 0), or the full SurfacePoint with curvature (arg 1).
void BM_DensityQuery(benchmark::State& state) {
  const DensitySurface& s = blob_surface(128);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-0.06, 0.06);
  std::vector<Vector3d> xs(4096);
  for (auto& x : xs) x = Vector3d(u(rng), u(rng), u(rng));
  size_t i = 0;
  double v;
  Vector3d g;
  Eigen::Matrix3d h;
  for (auto _ : state) {
    const Vector3d& x = xs[i++ & 4095];
    if (state.range(0) == 0) {
      s.evaluate(x, &v, &g, &h);
      benchmark::DoNotOptimize(h.data());
    } else {
      SurfacePoint p = s.point(x);
      benchmark::DoNotOptimize(p.curvature.kappa1);
    }
  }
}
BENCHMARK(BM_DensityQuery)->Arg(0)->Arg(1);

// Builtin objects decimated to about `faces` triangles (cached: setup, not timed).
const TriangleMesh& decimated(const std::string& name, int faces) {
  static std::map<std::pair<std::string, int>, TriangleMesh> cache;
  auto it = cache.find({name, faces});
  if (it == cache.end()) {
    datasets::BuiltinOptions bo;
    bo.resolution = faces >= 50000 ? 0 : 64;
    bo.target_faces = faces;
    it = cache.emplace(std::make_pair(name, faces), datasets::make_builtin_object(name, bo).mesh).first;
  }
  return it->second;
}

void set_counters(benchmark::State& state, const TriangleMesh& mesh, const std::vector<ConvexPiece>& pieces, double secs) {
  const DecompositionMetrics m = decomposition_metrics(mesh, pieces);
  state.counters["triangles"] = double(mesh.num_faces());
  state.counters["pieces"] = m.pieces;
  state.counters["excess_volume_pct"] = 100 * m.excess_volume;
  state.counters["missing_volume_pct"] = 100 * m.missing_volume;
  state.counters["uncovered_pct_diag"] = m.uncovered_pct;
  state.counters["outside_pct_diag"] = m.outside_pct;
  state.counters["decompose_s"] = secs;
}

// Convex decomposition with 16 pieces on builtin objects decimated to `faces` triangles (arg 0),
// HACD baseline (arg 1 = 0) or ours (arg 1 = 1); metrics as counters. Both methods run in one
// process on the same meshes, so their times compare under the same load. cpu_time is the process's
// CPU time (all threads), the fairer figure on a loaded machine.
void BM_Decompose(benchmark::State& state, const std::string& name) {
  const TriangleMesh& mesh = decimated(name, int(state.range(0)));
  std::vector<ConvexPiece> pieces;
  double secs = 0;
  for (auto _ : state) {
    if (state.range(1) == 0) {
      DecompositionOptions o;
      o.max_pieces = 16;
      pieces = decompose_hacd(mesh, o, &secs);
    } else {
      ConcavityOptions o;
      o.max_pieces = 16;
      pieces = decompose_concavity(mesh, o, &secs);
    }
  }
  set_counters(state, mesh, pieces, secs);
}
#define DECOMPOSE_CASE(obj)                                                                                    \
  BENCHMARK_CAPTURE(BM_Decompose, obj, std::string(#obj))                                                      \
      ->ArgNames({"faces", "ours"})->Args({2000, 0})->Args({2000, 1})->Args({100000, 1})                       \
      ->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime()->MeasureProcessCPUTime()
DECOMPOSE_CASE(camera);
DECOMPOSE_CASE(teacup);
DECOMPOSE_CASE(rubiks_cube);
DECOMPOSE_CASE(tape_dispenser);
DECOMPOSE_CASE(teddy_bear);

// The volume metrics' inside test on a 96-point grid over the teacup at 50k triangles (about the
// default run's mesh.ply): one exact signed-distance query per grid point (arg 0, GroundTruthSurface:
// what decomposition_metrics did before ColumnWinding) against one vertical ray per column (arg 1).
// Counter `inside`: the grid points found inside (both must give the same count).
void BM_GridInsideTest(benchmark::State& state) {
  const TriangleMesh& mesh = decimated("teacup", 50000);
  const Eigen::Vector3d lo = mesh.bbox_min(), size = mesh.bbox_max() - lo;
  const double h = size.maxCoeff() / 96;
  const Eigen::Vector3i n = (size / h).array().ceil().cast<int>().matrix();
  int64_t inside = 0;
  for (auto _ : state) {
    inside = 0;
    if (state.range(0) == 0) {
      const datasets::GroundTruthSurface gt(mesh);
      inside = tbb::parallel_reduce(
          tbb::blocked_range<int>(0, n.x()), int64_t(0),
          [&](const tbb::blocked_range<int>& r, int64_t c) {
            for (int i = r.begin(); i != r.end(); ++i)
              for (int j = 0; j < n.y(); ++j)
                for (int k = 0; k < n.z(); ++k) c += gt.signed_distance(lo + h * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5)) < 0;
            return c;
          },
          std::plus<>());
    } else {
      const ColumnWinding w(mesh, lo.head<2>(), h, n.x(), n.y());
      for (int i = 0; i < n.x(); ++i)
        for (int j = 0; j < n.y(); ++j)
          for (int k = 0; k < n.z(); ++k) inside += w.inside(i, j, lo.z() + h * (k + 0.5));
    }
    benchmark::DoNotOptimize(inside);
  }
  state.counters["inside"] = double(inside);
  state.counters["triangles"] = double(mesh.num_faces());
}
BENCHMARK(BM_GridInsideTest)->ArgName("columns")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

// decomposition_metrics (volumes, coverage, outside) of our 16 pieces of that 50k-triangle teacup.
void BM_DecompositionMetrics(benchmark::State& state) {
  const TriangleMesh& mesh = decimated("teacup", 50000);
  static const std::vector<ConvexPiece> pieces = decompose_concavity(mesh);
  DecompositionMetrics m;
  for (auto _ : state) m = decomposition_metrics(mesh, pieces);
  state.counters["excess_volume_pct"] = 100 * m.excess_volume;
  state.counters["outside_pct_diag"] = m.outside_pct;
}
BENCHMARK(BM_DecompositionMetrics)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
