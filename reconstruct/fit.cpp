#include "reconstruct/fit.h"

#include <ceres/ceres.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <unordered_map>
#include <utility>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "datasets/core/error.h"
#include "datasets/core/random.h"
#include "reconstruct/memory.h"

namespace pong::reconstruct {

std::string solver_name(Solver s) { return s == Solver::kLbfgs ? "lbfgs" : "lm"; }

Solver parse_solver(const std::string& name) {
  if (name == "lbfgs") return Solver::kLbfgs;
  if (name == "lm" || name == "lm-cgnr") return Solver::kLmCgnr;
  throw InputError("--solver: '" + name + "' is not a solver (lbfgs, lm)");
}

void FitOptions::check() const {
  auto fail = [](const std::string& m) { throw InputError(m); };
  if (levels < 1 || levels > 6) fail("levels: must be 1..6, got " + std::to_string(levels));
  const int coarse = resolution >> (levels - 1);
  if (resolution < 4 || (coarse << (levels - 1)) != resolution || coarse < 4)
    fail("resolution: " + std::to_string(resolution) + " must be a multiple of 2^(levels-1) = " +
         std::to_string(1 << (levels - 1)) + " with at least 4 cells at the coarsest level");
  if (rays.empty() || solves.empty() || iterations.empty()) fail("rays, solves, iterations: need a value per level");
  for (int r : rays)
    if (r < 1) fail("rays: must be positive");
  for (int s : solves)
    if (s < 1) fail("solves: must be positive");
  for (int i : iterations)
    if (i < 1) fail("iterations: must be positive");
  if (!(loss.rgb >= 0) || !(loss.mask >= 0) || !(tv_density >= 0) || !(tv_color >= 0))
    fail("loss weights must be non-negative");
  // Terms only the L-BFGS objective has (the LM residuals do not carry them).
  auto lbfgs_only_weight = [&](const std::string& name, double w, const std::string& term) {
    if (!(w >= 0) || !std::isfinite(w)) fail(name + ": weight must be finite and non-negative, got " + std::to_string(w));
    if (w > 0 && solver == Solver::kLmCgnr)
      fail(name + ": not available with the lm solver (its residuals have no " + term + " term); use lbfgs");
  };
  lbfgs_only_weight("distortion", loss.distortion, "distortion");
  lbfgs_only_weight("laplacian_density", laplacian_density, "Laplacian");
  lbfgs_only_weight("depth", loss.depth, "depth");
  lbfgs_only_weight("depth_spread", loss.depth_spread, "depth spread");
  if (!(init_alpha > 0 && init_alpha < 1)) fail("init_alpha: must be in (0, 1)");
  if (!(march.step_ratio > 0 && march.step_ratio <= 2)) fail("step_ratio: must be in (0, 2]");
  if (threads < 1) fail("threads: must be at least 1");
  if (lbfgs_rank < 1) fail("lbfgs_rank: must be at least 1");
}

namespace {

using Clock = std::chrono::steady_clock;

int per_level(const std::vector<int>& v, int level) { return v[std::min<size_t>(level, v.size() - 1)]; }

double psnr_from_mse(double mse) { return mse > 0 ? -10.0 * std::log10(mse) : 99.0; }

struct RayRef {
  int32_t view, pixel;
};

}  // namespace

// ---------------------------------------------------------------------------------------------------
struct Trainer::Impl {
  const Dataset& data;
  FitOptions o;
  Grid grid;
  Occupancy occ;
  ParameterMap pm;
  std::vector<RayRef> candidates;
  std::vector<Ray> rays;
  std::vector<RayTarget> targets;
  std::vector<std::vector<double>> thread_grad;
  std::unique_ptr<tbb::task_arena> arena;
  double last_psnr = 0;
  int evaluations = 0;
  Clock::time_point start = Clock::now();

  Impl(const Dataset& d, const FitOptions& opt, Grid g, Occupancy oc)
      : data(d), o(opt), grid(std::move(g)), occ(std::move(oc)) {
    pm = make_parameter_map(grid, occ);
    arena = std::make_unique<tbb::task_arena>(o.threads);
    find_candidates();
  }

  Ray ray_of(const RayRef& r) const {
    const View& v = data.train[r.view];
    return pixel_ray(v.K, v.c2w_gl, r.pixel % v.width + 0.5, r.pixel / v.width + 0.5);
  }

  // Rays that meet an occupied cell; the others render the background exactly and carry no gradient.
  void find_candidates() {
    std::vector<std::vector<RayRef>> per_view(data.train.size());
    arena->execute([&] {
      tbb::parallel_for(size_t(0), data.train.size(), [&](size_t vi) {
        const View& v = data.train[vi];
        for (int p = 0; p < v.width * v.height; ++p) {
          const RayRef ref{int32_t(vi), p};
          if (ray_hits_occupied(grid, occ, ray_of(ref), o.march)) per_view[vi].push_back(ref);
        }
      });
    });
    candidates.clear();
    for (auto& v : per_view) candidates.insert(candidates.end(), v.begin(), v.end());
  }

  void sample(int count, uint64_t seed) {
    Rng rng(seed);
    rays.resize(count);
    targets.resize(count);
    if (candidates.empty()) throw NumericalError("fit: no training ray meets the occupied region");
    std::vector<RayRef> refs(count);
    for (auto& r : refs) r = candidates[rng.below(candidates.size())];
    // Neighbouring pixels of one view cross neighbouring voxels: in (view, pixel) order the
    // renderer's grid reads and gradient writes hit the cache (measured ~2x on 128^3 vs random order).
    std::sort(refs.begin(), refs.end(), [](const RayRef& a, const RayRef& b) {
      return a.view != b.view ? a.view < b.view : a.pixel < b.pixel;
    });
    for (int i = 0; i < count; ++i) {
      const RayRef r = refs[i];
      rays[i] = ray_of(r);
      const View& v = data.train[r.view];
      for (int c = 0; c < 3; ++c) targets[i].rgb[c] = v.rgb[size_t(r.pixel) * 3 + c];
      targets[i].mask = v.mask.empty() ? -1.0f : v.mask[r.pixel];
      // Depth target: this ray's own pixel of its own (training) view's sensor map, valid (> 0),
      // and with masks on object pixels only (a background pixel's depth is the table's, which the
      // mask term says must render empty). The map holds depth along the optical axis: the ray
      // distance is z / cos(angle to the axis), the axis being -z of the OpenGL camera.
      targets[i].depth = 0;
      if ((o.loss.depth > 0 || o.loss.depth_spread > 0) && !v.sensor_depth.empty()) {
        const float z = v.sensor_depth[r.pixel];
        const bool object = v.mask.empty() || v.mask[r.pixel] > 0;
        if (z > 0 && object) {
          const double cos_axis = -rays[i].dir.dot(v.c2w_gl.block<3, 1>(0, 2));
          targets[i].depth = float(z / cos_axis);
        }
      }
    }
  }

  void write_params(const double* x) {
    for (int64_t a = 0; a < pm.num_active(); ++a) {
      float* q = grid.data.data() + pm.point_of_param[a] * kChannels;
      for (int c = 0; c < kChannels; ++c) q[c] = float(x[a * kChannels + c]);
    }
  }

  std::vector<double> read_params() const {
    std::vector<double> x(pm.num_active() * kChannels);
    for (int64_t a = 0; a < pm.num_active(); ++a) {
      const float* q = grid.data.data() + pm.point_of_param[a] * kChannels;
      for (int c = 0; c < kChannels; ++c) x[a * kChannels + c] = q[c];
    }
    return x;
  }

  // Calls edge(p, q) for each grid edge with at least one active end, in a fixed order.
  template <typename F>
  void for_each_edge(F&& edge) const {
    const int64_t stride[3] = {int64_t(grid.dims.y()) * grid.dims.z(), grid.dims.z(), 1};
    for (int64_t a = 0; a < pm.num_active(); ++a) {
      const int64_t p = pm.point_of_param[a];
      int idx[3] = {int(p / stride[0]), int(p / stride[1] % grid.dims.y()), int(p % grid.dims.z())};
      for (int axis = 0; axis < 3; ++axis) {
        if (idx[axis] + 1 < grid.dims[axis]) edge(p, p + stride[axis]);
        if (idx[axis] > 0 && pm.param_of_point[p - stride[axis]] < 0) edge(p - stride[axis], p);
      }
    }
  }

  // F at the current grid; gradient (4 per active point) when asked.
  double evaluate(double* gradient) {
    ++evaluations;
    const int T = o.threads;
    const int64_t P = pm.num_active() * kChannels;
    const int R = int(rays.size());
    std::vector<double> loss(T, 0.0), se(T, 0.0);
    if (gradient) thread_grad.resize(T);
    arena->execute([&] {
      tbb::parallel_for(0, T, 1, [&](int t) {
        double* g = nullptr;
        if (gradient) {
          thread_grad[t].assign(P, 0.0);
          g = thread_grad[t].data();
        }
        std::vector<Sample> scratch;
        double l = 0, e = 0;
        // Interleaved partition: ray i belongs to partition i % T (fixed), summed in ray order.
        for (int i = t; i < R; i += T) {
          double sq = 0;
          l += ray_loss(grid, occ, pm, rays[i], targets[i], o.loss, o.march, 0.5 / R, g, &scratch, &sq);
          e += sq;
        }
        loss[t] = l;
        se[t] = e;
      });
    });
    double L = 0, E = 0;
    for (int t = 0; t < T; ++t) L += loss[t], E += se[t];
    if (gradient) {
      // Ordered reduction over the partitions: deterministic for a fixed thread count.
      arena->execute([&] {
        tbb::parallel_for(tbb::blocked_range<int64_t>(0, P, 1 << 16), [&](const tbb::blocked_range<int64_t>& r) {
          for (int64_t k = r.begin(); k < r.end(); ++k) {
            double s = 0;
            for (int t = 0; t < T; ++t) s += thread_grad[t][k];
            gradient[k] = s;
          }
        });
      });
    }
    last_psnr = psnr_from_mse(E / (3.0 * std::max(R, 1)));
    double F = 0.5 * L / std::max(R, 1);
    // Total variation on raw values (see fit.h).
    const double A = std::max<int64_t>(pm.num_active(), 1);
    const double wd = 0.5 * o.tv_density / A, wc = 0.5 * o.tv_color / A;
    if (wd > 0 || wc > 0) {
      double tv = 0;
      const float* d = grid.data.data();
      for_each_edge([&](int64_t p, int64_t q) {
        const float* a = d + p * kChannels;
        const float* b = d + q * kChannels;
        double diff[kChannels];
        for (int c = 0; c < kChannels; ++c) diff[c] = double(a[c]) - b[c];
        tv += wd * diff[0] * diff[0] + wc * (diff[1] * diff[1] + diff[2] * diff[2] + diff[3] * diff[3]);
        if (gradient) {
          const int32_t ip = pm.param_of_point[p], iq = pm.param_of_point[q];
          for (int c = 0; c < kChannels; ++c) {
            const double gc = 2 * (c == 0 ? wd : wc) * diff[c];
            if (ip >= 0) gradient[int64_t(ip) * kChannels + c] += gc;
            if (iq >= 0) gradient[int64_t(iq) * kChannels + c] -= gc;
          }
        }
      });
      F += tv;
    }
    // Second-order smoothness of the raw density (see fit.h): wl * sum_p (sum_n d_n - 6 d_p)^2.
    const double wl = 0.5 * o.laplacian_density / A;
    if (wl > 0) {
      const int64_t stride[3] = {int64_t(grid.dims.y()) * grid.dims.z(), grid.dims.z(), 1};
      const float* d = grid.data.data();
      double lap_sum = 0;
      for (int64_t a = 0; a < pm.num_active(); ++a) {
        const int64_t p = pm.point_of_param[a];
        const int idx[3] = {int(p / stride[0]), int(p / stride[1] % grid.dims.y()), int(p % grid.dims.z())};
        bool interior = true;
        for (int axis = 0; axis < 3; ++axis)
          if (idx[axis] == 0 || idx[axis] + 1 >= grid.dims[axis]) interior = false;
        if (!interior) continue;
        double lap = -6.0 * d[p * kChannels];
        for (int axis = 0; axis < 3; ++axis)
          lap += double(d[(p + stride[axis]) * kChannels]) + d[(p - stride[axis]) * kChannels];
        lap_sum += wl * lap * lap;
        if (gradient) {
          const double g = 2 * wl * lap;
          gradient[a * kChannels] -= 6 * g;
          for (int axis = 0; axis < 3; ++axis)
            for (const int64_t q : {p + stride[axis], p - stride[axis]}) {
              const int32_t iq = pm.param_of_point[q];
              if (iq >= 0) gradient[int64_t(iq) * kChannels] += g;
            }
        }
      }
      F += lap_sum;
    }
    return F;
  }

  double seconds() const { return std::chrono::duration<double>(Clock::now() - start).count(); }
  void build_lm_problem(std::vector<double>& x, ceres::Problem* problem);
};

// ---- L-BFGS ------------------------------------------------------------------------------------------
namespace {

class LbfgsFunction : public ceres::FirstOrderFunction {
 public:
  LbfgsFunction(Trainer::Impl* impl, int n) : impl_(impl), n_(n) {}
  bool Evaluate(const double* x, double* cost, double* gradient) const override {
    impl_->write_params(x);
    *cost = impl_->evaluate(gradient);
    return std::isfinite(*cost);
  }
  int NumParameters() const override { return n_; }

 private:
  Trainer::Impl* impl_;
  int n_;
};

class ReportCallback : public ceres::IterationCallback {
 public:
  ReportCallback(Trainer::Impl* impl, SolveReport* rep, const std::function<void(const SolveReport&)>* cb)
      : impl_(impl), rep_(rep), cb_(cb) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    rep_->iterations = s.iteration;
    rep_->loss = s.cost;
    rep_->train_psnr = impl_->last_psnr;
    rep_->evaluations = impl_->evaluations;
    rep_->seconds = impl_->seconds();
    if (*cb_) (*cb_)(*rep_);
    return ceres::SOLVER_CONTINUE;
  }

 private:
  Trainer::Impl* impl_;
  SolveReport* rep_;
  const std::function<void(const SolveReport&)>* cb_;
};

// ---- Levenberg-Marquardt: one residual block per ray ----------------------------------------------------
class RayCost : public ceres::CostFunction {
 public:
  // Builds the block structure from the ray's samples; `blocks` receives the point index of each
  // parameter block, in block order.
  RayCost(const Grid& grid, const std::vector<Sample>& samples, const RayTarget& target, const FitOptions& o,
          double ray_weight, std::vector<int64_t>* blocks)
      : target_(target), has_mask_(target.mask >= 0) {
    const int64_t sy = grid.dims.z(), sx = int64_t(grid.dims.y()) * grid.dims.z();
    const int64_t off[8] = {0, 1, sy, sy + 1, sx, sx + 1, sx + sy, sx + sy + 1};
    blocks->clear();
    std::unordered_map<int64_t, int> local;  // a residual block may list each parameter block once
    corner_.reserve(samples.size() * 8);
    frac_.reserve(samples.size() * 3);
    for (const Sample& s : samples) {
      for (int c = 0; c < 8; ++c) {
        const int64_t p = s.base + off[c];
        auto [it, inserted] = local.emplace(p, int(blocks->size()));
        if (inserted) blocks->push_back(p);
        corner_.push_back(it->second);
      }
      for (int a = 0; a < 3; ++a) frac_.push_back(s.f[a]);
    }
    for (size_t b = 0; b < blocks->size(); ++b) mutable_parameter_block_sizes()->push_back(kChannels);
    set_num_residuals(has_mask_ ? 4 : 3);
    sr_ = std::sqrt(o.loss.rgb * ray_weight);
    sm_ = std::sqrt(o.loss.mask * ray_weight);
    dt_ = o.march.step_ratio * grid.voxel;
    scale_ = grid.density_scale;
    bg_ = o.march.background;
    min_t_ = o.march.min_transmittance;
  }

  bool Evaluate(double const* const* x, double* residuals, double** jacobians) const override {
    const size_t n = frac_.size() / 3;
    thread_local std::vector<double> tau, rgb, dsig;
    tau.resize(n);
    rgb.resize(3 * n);
    dsig.resize(n);
    double T = 1;
    double C[3] = {0, 0, 0};
    size_t m = 0;
    for (; m < n && T >= min_t_; ++m) {
      const double fx = frac_[3 * m], fy = frac_[3 * m + 1], fz = frac_[3 * m + 2];
      const double w[8] = {(1 - fx) * (1 - fy) * (1 - fz), (1 - fx) * (1 - fy) * fz, (1 - fx) * fy * (1 - fz),
                           (1 - fx) * fy * fz,             fx * (1 - fy) * (1 - fz), fx * (1 - fy) * fz,
                           fx * fy * (1 - fz),             fx * fy * fz};
      double v[4] = {0, 0, 0, 0};
      for (int c = 0; c < 8; ++c) {
        const double* q = x[corner_[8 * m + c]];
        for (int ch = 0; ch < 4; ++ch) v[ch] += w[c] * q[ch];
      }
      tau[m] = scale_ * softplus(v[0]) * dt_;
      dsig[m] = scale_ * sigmoid(v[0]) * dt_;
      const double alpha = -std::expm1(-tau[m]);
      for (int ch = 0; ch < 3; ++ch) {
        rgb[3 * m + ch] = sigmoid(v[ch + 1]);
        C[ch] += T * alpha * rgb[3 * m + ch];
      }
      T *= 1 - alpha;
    }
    for (int ch = 0; ch < 3; ++ch) C[ch] += T * bg_[ch];
    for (int ch = 0; ch < 3; ++ch) residuals[ch] = sr_ * (C[ch] - target_.rgb[ch]);
    if (has_mask_) residuals[3] = sm_ * (1 - T - target_.mask);
    if (!jacobians) return true;
    const int nr = num_residuals();
    for (size_t b = 0; b < parameter_block_sizes().size(); ++b)
      if (jacobians[b]) std::fill(jacobians[b], jacobians[b] + nr * kChannels, 0.0);
    double Tk = 1, P[3] = {0, 0, 0};
    for (size_t k = 0; k < m; ++k) {
      const double alpha = -std::expm1(-tau[k]);
      const double w = Tk * alpha, Tn = Tk * (1 - alpha);
      double dC[3], dc[3];
      for (int ch = 0; ch < 3; ++ch) {
        const double c = rgb[3 * k + ch];
        P[ch] += w * c;
        dC[ch] = (Tn * c - (C[ch] - P[ch])) * dsig[k];  // dC / d raw density
        dc[ch] = w * c * (1 - c);                        // dC / d raw colour
      }
      const double dO = T * dsig[k];
      Tk = Tn;
      const double fx = frac_[3 * k], fy = frac_[3 * k + 1], fz = frac_[3 * k + 2];
      const double tw[8] = {(1 - fx) * (1 - fy) * (1 - fz), (1 - fx) * (1 - fy) * fz, (1 - fx) * fy * (1 - fz),
                            (1 - fx) * fy * fz,             fx * (1 - fy) * (1 - fz), fx * (1 - fy) * fz,
                            fx * fy * (1 - fz),             fx * fy * fz};
      for (int c = 0; c < 8; ++c) {
        double* J = jacobians[corner_[8 * k + c]];
        if (!J) continue;
        for (int ch = 0; ch < 3; ++ch) {
          J[ch * 4 + 0] += sr_ * tw[c] * dC[ch];
          J[ch * 4 + 1 + ch] += sr_ * tw[c] * dc[ch];
        }
        if (has_mask_) J[3 * 4 + 0] += sm_ * tw[c] * dO;
      }
    }
    return true;
  }

 private:
  std::vector<int32_t> corner_;
  std::vector<float> frac_;
  RayTarget target_;
  bool has_mask_;
  double sr_ = 1, sm_ = 1, dt_ = 1, scale_ = 1, min_t_ = 1e-4;
  Eigen::Vector3d bg_;
};

// TV residuals between two active points, or an active point and a fixed one.
class TvCost : public ceres::SizedCostFunction<4, 4, 4> {
 public:
  TvCost(double sd, double sc) : s_{sd, sc, sc, sc} {}
  bool Evaluate(double const* const* x, double* r, double** J) const override {
    for (int c = 0; c < 4; ++c) r[c] = s_[c] * (x[0][c] - x[1][c]);
    for (int b = 0; b < 2; ++b)
      if (J && J[b]) {
        std::fill(J[b], J[b] + 16, 0.0);
        for (int c = 0; c < 4; ++c) J[b][c * 4 + c] = b == 0 ? s_[c] : -s_[c];
      }
    return true;
  }

 private:
  double s_[4];
};

class TvFixedCost : public ceres::SizedCostFunction<4, 4> {
 public:
  TvFixedCost(double sd, double sc, const float* fixed, bool active_first)
      : s_{sd, sc, sc, sc}, sign_(active_first ? 1 : -1) {
    for (int c = 0; c < 4; ++c) q_[c] = fixed[c];
  }
  bool Evaluate(double const* const* x, double* r, double** J) const override {
    for (int c = 0; c < 4; ++c) r[c] = sign_ * s_[c] * (x[0][c] - q_[c]);
    if (J && J[0]) {
      std::fill(J[0], J[0] + 16, 0.0);
      for (int c = 0; c < 4; ++c) J[0][c * 4 + c] = sign_ * s_[c];
    }
    return true;
  }

 private:
  double s_[4], q_[4];
  double sign_;
};

}  // namespace

// ---------------------------------------------------------------------------------------------------
Trainer::Trainer(const Dataset& data, const FitOptions& options, Grid grid, Occupancy occupancy)
    : impl_(std::make_unique<Impl>(data, options, std::move(grid), std::move(occupancy))) {}
Trainer::~Trainer() = default;
int64_t Trainer::num_candidates() const { return int64_t(impl_->candidates.size()); }
void Trainer::sample_rays(int count, uint64_t seed) { impl_->sample(count, seed); }
const Grid& Trainer::grid() const { return impl_->grid; }
const Occupancy& Trainer::occupancy() const { return impl_->occ; }
const ParameterMap& Trainer::parameter_map() const { return impl_->pm; }
std::vector<double> Trainer::parameters() const { return impl_->read_params(); }
void Trainer::set_parameters(const std::vector<double>& x) { impl_->write_params(x.data()); }

double Trainer::objective(std::vector<double>* gradient, double* psnr) {
  if (gradient) gradient->assign(impl_->pm.num_active() * kChannels, 0.0);
  const double f = impl_->evaluate(gradient ? gradient->data() : nullptr);
  if (psnr) *psnr = impl_->last_psnr;
  return f;
}

SolveReport Trainer::solve_lbfgs(int iterations, const std::function<void(const SolveReport&)>& on_iteration) {
  Impl& m = *impl_;
  std::vector<double> x = m.read_params();
  SolveReport rep;
  if (x.empty()) return rep;
  ceres::GradientProblem problem(new LbfgsFunction(&m, int(x.size())));
  ceres::GradientProblemSolver::Options so;
  so.line_search_direction_type = ceres::LBFGS;
  so.max_lbfgs_rank = m.o.lbfgs_rank;
  // The gradient's scale is set by the ray subset (tiny per parameter); Oren's scaling makes the
  // first quasi-Newton step well sized without a long line-search bracketing phase.
  so.use_approximate_eigenvalue_bfgs_scaling = true;
  so.max_num_iterations = iterations;
  so.function_tolerance = 1e-10;
  so.gradient_tolerance = 0;  // per-parameter gradients are legitimately ~1e-10
  so.parameter_tolerance = 1e-12;
  so.logging_type = ceres::SILENT;
  ReportCallback cb(&m, &rep, &on_iteration);
  so.callbacks.push_back(&cb);
  ceres::GradientProblemSolver::Summary summary;
  m.evaluations = 0;
  ceres::Solve(so, problem, x.data(), &summary);
  if (!std::isfinite(summary.final_cost))
    throw NumericalError("fit: L-BFGS produced a non-finite loss (" + summary.message + ")");
  m.write_params(x.data());
  rep.iterations = int(summary.iterations.size()) - 1;
  rep.evaluations = m.evaluations;
  rep.loss = summary.final_cost;
  m.evaluate(nullptr);  // PSNR at the final parameters
  rep.train_psnr = m.last_psnr;
  rep.seconds = m.seconds();
  return rep;
}

// The LM problem over x (the active values): one residual block per ray with samples, one per TV edge.
void Trainer::Impl::build_lm_problem(std::vector<double>& x, ceres::Problem* problem) {
  for (int64_t a = 0; a < pm.num_active(); ++a) problem->AddParameterBlock(x.data() + a * kChannels, kChannels);
  const int R = int(rays.size());
  std::vector<Sample> samples;
  std::vector<int64_t> blocks;
  std::vector<double*> ptrs;
  for (int i = 0; i < R; ++i) {
    ray_structure(grid, occ, rays[i], o.march, &samples);
    if (samples.empty()) continue;  // renders the background whatever x is: a constant
    auto* cost = new RayCost(grid, samples, targets[i], o, 1.0 / R, &blocks);
    ptrs.clear();
    for (int64_t p : blocks) ptrs.push_back(x.data() + int64_t(pm.param_of_point[p]) * kChannels);
    problem->AddResidualBlock(cost, nullptr, ptrs);
  }
  const double A = std::max<int64_t>(pm.num_active(), 1);
  const double sd = std::sqrt(o.tv_density / A), sc = std::sqrt(o.tv_color / A);
  if (sd > 0 || sc > 0)
    for_each_edge([&](int64_t p, int64_t q) {
      const int32_t ip = pm.param_of_point[p], iq = pm.param_of_point[q];
      if (ip >= 0 && iq >= 0)
        problem->AddResidualBlock(new TvCost(sd, sc), nullptr, x.data() + int64_t(ip) * kChannels,
                                  x.data() + int64_t(iq) * kChannels);
      else if (ip >= 0)
        problem->AddResidualBlock(new TvFixedCost(sd, sc, grid.data.data() + q * kChannels, true), nullptr,
                                  x.data() + int64_t(ip) * kChannels);
      else
        problem->AddResidualBlock(new TvFixedCost(sd, sc, grid.data.data() + p * kChannels, false), nullptr,
                                  x.data() + int64_t(iq) * kChannels);
    });
}

double Trainer::lm_objective(std::vector<double>* gradient) {
  Impl& m = *impl_;
  std::vector<double> x = m.read_params();
  ceres::Problem problem;
  m.build_lm_problem(x, &problem);
  double cost = 0;
  ceres::Problem::EvaluateOptions eo;
  eo.num_threads = m.o.threads;
  problem.Evaluate(eo, &cost, nullptr, gradient, nullptr);
  return cost;
}

SolveReport Trainer::solve_lm(int iterations, const std::function<void(const SolveReport&)>& on_iteration) {
  Impl& m = *impl_;
  std::vector<double> x = m.read_params();
  SolveReport rep;
  if (x.empty()) return rep;
  ceres::Problem problem;
  m.build_lm_problem(x, &problem);
  ceres::Solver::Options so;
  so.minimizer_type = ceres::TRUST_REGION;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  so.linear_solver_type = ceres::CGNR;
  so.preconditioner_type = ceres::JACOBI;
  so.max_linear_solver_iterations = m.o.lm_max_cg_iterations;
  so.max_num_iterations = iterations;
  so.num_threads = m.o.threads;
  so.function_tolerance = 1e-10;
  so.gradient_tolerance = 0;
  so.parameter_tolerance = 1e-12;
  so.logging_type = ceres::SILENT;
  ReportCallback cb(&m, &rep, &on_iteration);
  so.callbacks.push_back(&cb);
  so.update_state_every_iteration = false;
  ceres::Solver::Summary summary;
  m.evaluations = 0;
  ceres::Solve(so, &problem, &summary);
  if (!std::isfinite(summary.final_cost)) throw NumericalError("fit: LM produced a non-finite loss");
  m.write_params(x.data());
  rep.iterations = int(summary.iterations.size()) - 1;
  rep.evaluations = summary.num_residual_evaluations;
  rep.loss = summary.final_cost;
  m.evaluate(nullptr);
  rep.train_psnr = m.last_psnr;
  rep.seconds = m.seconds();
  return rep;
}

// ---------------------------------------------------------------------------------------------------
Eigen::Vector3d fit_background(const Dataset& data) {
  if (data.has_masks) return data.background;
  Eigen::Vector3d med;
  for (int c = 0; c < 3; ++c) {
    std::vector<float> border;
    for (const View& v : data.train)
      for (int y = 0; y < v.height; ++y)
        for (int x = 0; x < v.width; ++x)
          if (x == 0 || y == 0 || x == v.width - 1 || y == v.height - 1)
            border.push_back(v.rgb[(size_t(y) * v.width + x) * 3 + c]);
    std::nth_element(border.begin(), border.begin() + border.size() / 2, border.end());
    med[c] = border[border.size() / 2];
  }
  return med;
}

void initial_grid(const Dataset& data, const Bounds& bounds, const FitOptions& o, int cells, Grid* grid,
                  Occupancy* occupancy) {
  // density_scale makes softplus(raw) ~ optical depth per finest voxel: a fully opaque step at the
  // finest level needs raw ~ 10, and the scale does not depend on the capture's units.
  const double finest_voxel = bounds.box.sizes().maxCoeff() / o.resolution;
  *grid = Grid::covering(bounds.box, cells, 1.0 / finest_voxel, o.empty_raw);
  if (data.has_masks)
    *occupancy = visual_hull(*grid, data.train, 1.0);
  else {
    occupancy->cell_dims = grid->cells();
    occupancy->cells.assign(grid->num_cells(), 1);
    occupancy->finish(*grid);
  }
  const double dt = o.march.step_ratio * grid->voxel;
  const float init_raw = float(softplus_inverse(-std::log1p(-o.init_alpha) / (grid->density_scale * dt)));
  const ParameterMap pm = make_parameter_map(*grid, *occupancy);
  for (int64_t p : pm.point_of_param) grid->data[p * kChannels] = init_raw;
}

Occupancy render_occupancy(const Grid& grid, const MarchOptions& march) {
  return occupancy_from_density(grid, march.step_ratio * grid.voxel, FitOptions{}.occupancy_alpha, 1);
}

namespace {

// glibc serves blocks above its mmap threshold (at most 32 MB) with mmap and unmaps them on free, and
// Ceres' line search allocates several temporaries of the parameter vector's size per iteration
// (34 MB at 128^3 on the Rubik's cube): every iteration page-faulted fresh zero pages. perf on that
// fit: 26% of its CPU time in the kernel; serving them from the heap and keeping it cut the fit's
// CPU time 74 -> 41 s with bit-identical output. Process-wide and kept (idempotent); fit() gives the
// memory back with malloc_trim when it is done.
void keep_large_blocks_in_heap() {
#if defined(__GLIBC__)
  static std::once_flag once;
  std::call_once(once, [] {
    mallopt(M_MMAP_MAX, 0);
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
    mallopt(M_TOP_PAD, 64 << 20);
  });
#endif
}

void release_free_memory() {
#if defined(__GLIBC__)
  malloc_trim(0);
#endif
}

}  // namespace

double auto_depth_weight(const Dataset& data, Solver solver) {
  return solver == Solver::kLbfgs && data.train_depth_views > 0 ? kAutoDepthWeight : 0.0;
}

double auto_depth_spread(double depth_weight) { return depth_weight > 0 ? kAutoDepthSpread : 0.0; }

bool wants_depth_maps(const FitOptions& o, bool auto_depth) {
  return (auto_depth ? o.solver == Solver::kLbfgs : o.loss.depth > 0) || o.loss.depth_spread > 0;
}

FitResult fit(const Dataset& data, const FitOptions& options) {
  options.check();
  for (const auto& [name, w] : {std::pair{"depth", options.loss.depth}, std::pair{"depth_spread", options.loss.depth_spread}})
    if (w > 0 && data.train_depth_views == 0)
      throw InputError(std::string(name) + ": weight " + std::to_string(w) +
                       " but no training view has a depth map (depth_file_path, loaded with train_depth)");
  keep_large_blocks_in_heap();
  FitOptions o = options;
  const auto start = Clock::now();
  auto seconds = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };
  FitResult result;
  o.march.background = result.background = fit_background(data);
  result.bounds = choose_bounds(data, o.bounds);

  // Memory: refuse before any work (the finest level dominates).
  {
    const Grid probe = Grid::covering(result.bounds.box, 4, 1, 0);
    const Eigen::Vector3i dims = ((probe.dims - Eigen::Vector3i::Ones()) * (o.resolution / 4)) + Eigen::Vector3i::Ones();
    const MemoryEstimate est = estimate_memory(dims, count_pixels(data.train) + count_pixels(data.test), o);
    const int64_t limit = o.memory_limit_bytes > 0 ? int64_t(o.memory_limit_bytes) : available_memory_bytes();
    if (limit > 0 && est.total_bytes > limit)
      throw ResourceError("resolution " + std::to_string(o.resolution) + ": estimated peak memory " +
                          format_bytes(est.total_bytes) + " exceeds the " + format_bytes(limit) +
                          (o.memory_limit_bytes > 0 ? " limit (--memory-limit)" : " available") +
                          "; use a lower --resolution");
  }

  // Work units for the time estimate: rays x iterations x cells (march length grows with cells).
  double total_work = 0, done_work = 0;
  for (int l = 0; l < o.levels; ++l)
    total_work += double(per_level(o.rays, l)) * per_level(o.iterations, l) * per_level(o.solves, l) *
                  (o.resolution >> (o.levels - 1 - l));

  Grid grid;
  Occupancy occ;
  for (int l = 0; l < o.levels; ++l) {
    const int cells = o.resolution >> (o.levels - 1 - l);
    if (l == 0) {
      initial_grid(data, result.bounds, o, cells, &grid, &occ);
    } else {
      grid = grid.upsampled(2);
      Occupancy hull;
      if (data.has_masks) hull = visual_hull(grid, data.train, 1.0);
      occ = occupancy_from_density(grid, o.march.step_ratio * grid.voxel, o.occupancy_alpha, o.occupancy_dilate,
                                   data.has_masks ? &hull : nullptr);
    }
    if (occ.empty())
      throw NumericalError("fit: level " + std::to_string(l + 1) + " (" + std::to_string(cells) +
                           " cells): the occupancy is empty (everything was fitted as empty space)");
    Trainer trainer(data, o, std::move(grid), std::move(occ));
    const int solves = per_level(o.solves, l), rays = per_level(o.rays, l), iters = per_level(o.iterations, l);
    const double unit = double(rays) * cells;
    for (int s = 0; s < solves; ++s) {
      if (s > 0 && o.time_budget_s > 0 && seconds() > o.time_budget_s) break;
      trainer.sample_rays(rays, mix64(o.seed * 1000003 + l * 1009 + s));
      double last_print = -1;
      auto on_iter = [&](const SolveReport& r) {
        if (o.quiet) return;
        const double now = seconds();
        if (now - last_print < 1.0 && r.iterations < iters) return;
        last_print = now;
        const double work = done_work + unit * r.iterations;
        const double left = work > 0 ? now * (total_work - work) / work : 0;
        std::fprintf(stderr,
                     "[reconstruct] level %d/%d (%d^3) solve %d/%d iter %d/%d  loss %.4g  PSNR %.2f dB  %.1f s "
                     "elapsed, ~%.0f s left\n",
                     l + 1, o.levels, cells, s + 1, solves, r.iterations, iters, r.loss, r.train_psnr, now,
                     std::max(0.0, left));
      };
      SolveReport rep = o.solver == Solver::kLbfgs ? trainer.solve_lbfgs(iters, on_iter) : trainer.solve_lm(iters, on_iter);
      rep.level = l;
      rep.cells = cells;
      rep.solve = s;
      rep.seconds = seconds();
      result.solves.push_back(rep);
      done_work += unit * iters;
    }
    grid = trainer.grid();
    occ = trainer.occupancy();
    result.active_points = trainer.parameter_map().num_active();
  }
  result.grid = std::move(grid);
  result.occupancy = render_occupancy(result.grid, o.march);
  result.seconds = seconds();
  release_free_memory();
  return result;
}

}  // namespace pong::reconstruct
