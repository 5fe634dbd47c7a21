// Fitting the grid to a capture with Ceres.
//
// Objective (both solvers minimise the same function of the active grid values x):
//   F(x) = 1/2 [ mean_rays( w_rgb |C - gt|^2 + w_mask (O - M)^2 + w_dist L_dist + w_depth L_depth )
//                + w_tv_density * sum_edges (d_p - d_q)^2 / A + w_tv_color * sum_edges |c_p - c_q|^2 / A ]
// over a fixed random subset of training rays, resampled between solves (L-BFGS needs a
// deterministic function within one solve). Edges are grid neighbours with at least one active
// point; d, c are raw values; A is the number of active points.
//
// Solvers (FitOptions::solver):
//  - kLbfgs: ceres::GradientProblemSolver, L-BFGS with a Wolfe line search; the renderer runs its
//    forward + backward pass over `threads` fixed ray partitions with one gradient buffer each,
//    reduced in partition order, so results are bit-identical for a fixed thread count.
//  - kLmCgnr: ceres::Solver, Levenberg-Marquardt with CGNR + Jacobi preconditioner; one residual
//    block per ray (3 colour residuals + 1 mask residual) over the parameter blocks (4 values per
//    grid point) its samples touch, one per TV edge. Measured against L-BFGS in
//    tools/bench/reconstruct_bench.cpp; L-BFGS is the default because it won (see README figures).
// Coarse to fine: levels of resolution/2^(L-1), ..., resolution cells; after each level the grid is
// upsampled, and the cells whose density is negligible (and outside the masks' visual hull) are
// dropped from the occupancy, so the finer levels only march and optimise near the surface.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "reconstruct/bounds.h"
#include "reconstruct/data.h"
#include "reconstruct/grid.h"
#include "reconstruct/volume_render.h"

namespace pong::reconstruct {

enum class Solver { kLbfgs, kLmCgnr };
std::string solver_name(Solver s);
Solver parse_solver(const std::string& name);  // "lbfgs" | "lm"; InputError otherwise

struct FitOptions {
  int resolution = 128;           // cells along the longest side of the box at the finest level
  int levels = 3;                 // coarse-to-fine levels (each halves the resolution of the next)
  Solver solver = Solver::kLbfgs;
  // Per level: `solves` solves, each on `rays` fresh rays for `iterations` iterations. The lists
  // hold one value per level (coarsest first); a shorter list repeats its last value.
  // Defaults measured on the dataset objects (64 views, 200x200, reconstruct/README.md): at 128^3 a
  // 65k-ray subset was overfitted (rubiks_cube: 36 dB on its rays, 26.9 dB held-out); two fresh
  // subsets of 131k rays x 8 iterations generalise better (29.9 dB with the TV weights below) at a
  // similar cost, the distortion loss's early termination paying for the extra rays. A third fresh
  // subset at 128^3 (3 x 131k rays x 8 iterations) lifted rubiks_cube 29.96 -> 30.29 dB (with the
  // density TV below 30.55 dB) for ~40% more CPU; a fourth gave 30.69 dB but ~100 CPU-s on the teacup.
  std::vector<int> rays = {16384, 32768, 131072};
  std::vector<int> solves = {3, 2, 3};
  std::vector<int> iterations = {30, 25, 8};
  double time_budget_s = 0;       // > 0: stop starting new solves once this much time has passed
  // Loss weights (F above). w_rgb 1 on sRGB in [0, 1]; the mask weight makes empty space empty and
  // gives the silhouette; TV weights as Plenoxels' order of magnitude for density / colour.
  // The distortion weight (volume_render.h) makes each ray's weights compact, i.e. the density a
  // thin opaque shell; L-BFGS only. Measured (README): 0.1 halves the box's depth error (4.8 ->
  // 2.3 mm) and cuts its CPU time 3x (early termination); 1.0 gets 0.75 mm but loses 5.6 dB there.
  // TV weights: 10x / 30x the earlier 1e-5 / 1e-4 lifted rubiks_cube's held-out PSNR ~1.5 dB and the
  // teacup's ~1 dB (the colour of a voxel seen by few rays follows its neighbours). Density TV 3e-4
  // (was 1e-4): rubiks_cube +0.26 dB with 3 solves at 128^3 (3e-5: -0.6 dB); 3/4 of that MSE drop is
  // outside the true silhouette (the 1-pixel ring just outside, which held 40% of the cube's
  // held-out MSE, and stray density further out).
  // Depth supervision (loss.depth, volume_render.h L_depth; L-BFGS only): on training rays whose
  // view has a depth map (View::sensor_depth, load with LoadOptions::train_depth) and whose pixel is
  // valid and, with masks, on the object. Off in the library; the commands' "auto" default turns it on
  // for captures with depth maps (auto_depth_weight below); figures in the README (Surface, "Depth
  // supervision"). loss.depth_spread (volume_render.h L_spread) on the same rays: also off in the
  // library, "auto" in the commands (auto_depth_spread below).
  RayLossWeights loss = {1.0, 0.1, 0.1, 0.0};
  double tv_density = 3e-4;
  double tv_color = 3e-3;
  // Second-order smoothness of the raw density: w_lap * sum_p (Laplacian_p d)^2 / A over active
  // points p with six grid neighbours (7-point Laplacian on the raw values, in voxel units). The
  // first-order TV above penalises any slope, i.e. also the ramp that carries the surface; the
  // Laplacian is zero on a linear ramp (a flat level set at any sharpness) and grows with the
  // square of a bump's spatial frequency. L-BFGS only. Off by default: measured on the dataset
  // objects (README Surface, "Second-order density prior"), 1e-3 closes the camera's hole (Chamfer
  // halved) but costs 0.7-1.6 dB held-out PSNR on all five and does not flatten the well-seen flat
  // faces, whose bumps are 4-8 mm long (many voxels), not per voxel.
  double laplacian_density = 0;
  // Initial field: opacity per step inside the visual hull (DVGO-style small initial opacity, so
  // the first iterations see through the volume), raw density of empty space.
  double init_alpha = 0.01;
  float empty_raw = -12.0f;
  // Occupancy between levels: keep cells whose opacity per step exceeds this, dilated by `dilate`.
  double occupancy_alpha = 1e-4;
  int occupancy_dilate = 2;
  MarchOptions march;             // background is set from the data (mask compositing colour)
  int lbfgs_rank = 8;             // L-BFGS memory (vectors of the size of the parameter vector)
  int lm_max_cg_iterations = 30;  // CGNR iterations per LM step
  int threads = 2;
  uint64_t seed = 0;
  bool quiet = false;
  double memory_limit_bytes = 0;  // 0: the machine's available memory
  BoundsOptions bounds;

  void check() const;             // InputError naming the option
};

struct SolveReport {
  int level = 0, cells = 0, solve = 0, iterations = 0, evaluations = 0;
  double loss = 0, train_psnr = 0, seconds = 0;  // seconds: since the fit started
};

struct FitResult {
  Grid grid;
  Occupancy occupancy;
  Bounds bounds;
  std::vector<SolveReport> solves;
  double seconds = 0;
  int64_t active_points = 0;      // at the finest level
  Eigen::Vector3d background = Eigen::Vector3d::Ones();
};

// The state of one level: grid, occupancy, active parameters, candidate rays. Exposed for the
// solver benchmark (same data for both solvers) and the tests; fit() drives it.
class Trainer {
 public:
  Trainer(const Dataset& data, const FitOptions& options, Grid grid, Occupancy occupancy);
  ~Trainer();

  // Rays (view, pixel) whose rays meet the occupied region.
  int64_t num_candidates() const;
  // Draws `count` rays (with replacement) from the candidates.
  void sample_rays(int count, uint64_t seed);
  // One solve on the current rays. Returns the report (level/cells filled by the caller).
  SolveReport solve_lbfgs(int iterations, const std::function<void(const SolveReport&)>& on_iteration = {});
  SolveReport solve_lm(int iterations, const std::function<void(const SolveReport&)>& on_iteration = {});
  // F and its gradient at the current grid (for tests); gradient sized 4 * active points.
  double objective(std::vector<double>* gradient, double* psnr = nullptr);
  // The same objective as Ceres sees it in the LM problem (1/2 sum of squared residuals) and its
  // gradient J^T r, for checking the residual Jacobians against objective().
  double lm_objective(std::vector<double>* gradient);
  std::vector<double> parameters() const;
  void set_parameters(const std::vector<double>& x);

  const Grid& grid() const;
  const Occupancy& occupancy() const;
  const ParameterMap& parameter_map() const;

 public:
  struct Impl;  // public so the Ceres adaptors in fit.cpp can reach it; defined only there

 private:
  std::unique_ptr<Impl> impl_;
};

// The grid and occupancy a fit starts from: `cells` over the bounds, init_alpha inside the masks'
// visual hull (everywhere without masks), empty_raw elsewhere.
void initial_grid(const Dataset& data, const Bounds& bounds, const FitOptions& o, int cells, Grid* grid,
                  Occupancy* occupancy);

// Background colour the fit uses: the mask compositing colour with masks, else the median colour
// of the training images' border pixels (a simple automatic background for real captures).
Eigen::Vector3d fit_background(const Dataset& data);

// Fits the grid to the training views of `data`. Throws InputError / ResourceError (memory) before
// any work, NumericalError if the solve diverges (non-finite loss).
FitResult fit(const Dataset& data, const FitOptions& options);

// The depth weight "auto" (the default of `pong reconstruct fit --depth-weight` and of `pong run`'s
// reconstruct.depth_weight): kAutoDepthWeight when the solver is L-BFGS and some training view has a
// depth map (load with LoadOptions::train_depth), else 0, so a capture without depth maps fits as
// before. W 10 measured on the sim5 objects with a simulated stereo camera's noisy maps (README,
// Surface, "Depth supervision"): Chamfer within 0.5% of the diagonal on all five (1 of 5 without).
constexpr double kAutoDepthWeight = 10.0;
double auto_depth_weight(const Dataset& data, Solver solver);
// The depth spread weight "auto" (`--depth-spread`, reconstruct.depth_spread): kAutoDepthSpread when
// the depth term is on (depth_weight > 0 after its own "auto"), else 0. Measured at 96^3 on the sim5
// objects and four held-out builtins, extracted with the surface stage's defaults (README Surface,
// "Session 15"): the expected-depth term alone left a haze over the teacup's cavity floor, 2.5 mm too
// high. W 20 brings the Chamfer distance within 0.5% of the diagonal on all nine (teacup 0.587 ->
// 0.461%; seed 1: the six tried, teacup 0.457%) and lowers the median normal error on seven (teacup
// 2.60 -> 2.26 deg, box 1.58 -> 0.97); held-out PSNR -0.4..+0.2 dB (box -0.75 dB). W 5 and 10 gain
// less on the teacup (0.537%, 0.500%); W 10 and above leave the sphere's unseen inside empty, which
// the surface stage's unseen-space fill (surface/unseen_space.h) then fills.
constexpr double kAutoDepthSpread = 20.0;
double auto_depth_spread(double depth_weight);
// Whether to load the training views' depth maps (LoadOptions::train_depth) for a fit with options o:
// an explicit depth weight > 0, or "auto" (auto_depth) with a solver that has the depth term, or an
// explicit depth spread weight > 0.
bool wants_depth_maps(const FitOptions& o, bool auto_depth);

// Occupancy for rendering a fitted grid (the fit's rule at its finest level).
Occupancy render_occupancy(const Grid& grid, const MarchOptions& march);

}  // namespace pong::reconstruct
