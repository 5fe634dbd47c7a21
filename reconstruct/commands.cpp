// `pong reconstruct ...`: thin layer over the library (fit.h, render.h, grid_io.h).
#include "reconstruct/commands.h"

#include <cstdio>
#include <memory>
#include <sstream>

#include "capture/transforms.h"
#include "datasets/core/error.h"
#include "datasets/core/files.h"
#include "datasets/core/text.h"
#include "reconstruct/fit.h"
#include "reconstruct/grid_io.h"
#include "reconstruct/memory.h"
#include "reconstruct/render.h"

namespace pong::reconstruct {
namespace {

Json metrics_json(const EvalResult& e) {
  Json views = Json::array();
  for (const auto& v : e.views)
    views.push_back({{"frame", v.frame},
                     {"psnr_db", v.psnr},
                     {"ssim", v.ssim},
                     {"psnr_object_db", std::isfinite(v.psnr_object) ? Json(v.psnr_object) : Json(nullptr)},
                     {"depth_error_median", std::isfinite(v.depth_error_median) ? Json(v.depth_error_median) : Json(nullptr)},
                     {"median_depth_error_median",
                      std::isfinite(v.median_depth_error_median) ? Json(v.median_depth_error_median) : Json(nullptr)}});
  return {{"psnr_db", e.psnr},
          {"ssim", e.ssim},
          {"psnr_object_db", std::isfinite(e.psnr_object) ? Json(e.psnr_object) : Json(nullptr)},
          {"depth_error_median", std::isfinite(e.depth_error_median) ? Json(e.depth_error_median) : Json(nullptr)},
          {"median_depth_error_median",
           std::isfinite(e.median_depth_error_median) ? Json(e.median_depth_error_median) : Json(nullptr)},
          {"views", views},
          {"seconds", e.seconds}};
}

// A weight given as "auto" (true; *value untouched, resolved against the data later) or one number.
bool auto_or_number(const std::string& text, const std::string& flag, double* value) {
  if (text == "auto") return true;
  const std::vector<double> w = parse_number_list(text, flag + " (a number or auto)");
  if (w.size() != 1) throw InputError(flag + ": expected one number or auto, got '" + text + "'");
  *value = w[0];
  return false;
}

void add_fit(CLI::App& group) {
  struct Args {
    std::string capture, out, solver = "lbfgs", rays, solves, iterations, background = "1,1,1", depth_weight = "auto",
                depth_spread = "auto";
    FitOptions fit;
    int holdout = 8;
    bool no_masks = false, no_workspace = false;
    double memory_limit_gb = 0;
  };
  auto a = std::make_shared<Args>();
  a->rays = join_ints(a->fit.rays);
  a->solves = join_ints(a->fit.solves);
  a->iterations = join_ints(a->fit.iterations);
  auto* c = group.add_subcommand("fit", "Fit a density + colour grid to a capture (Ceres); writes grid.npy, grid.json, "
                                        "renders/ of the held-out views and metrics.json");
  c->add_option("capture", a->capture, "Capture folder or transforms.json")->required();
  c->add_option("-o,--out", a->out, "Output folder (replaced as a whole on success)")->required();
  FitOptions& f = a->fit;
  c->add_option("--resolution", f.resolution, "Cells along the longest side at the finest level")->capture_default_str();
  c->add_option("--levels", f.levels, "Coarse-to-fine levels (resolution halves per level)")->capture_default_str();
  c->add_option("--solver", a->solver, "lbfgs (GradientProblemSolver) or lm (Levenberg-Marquardt, CGNR)")->capture_default_str();
  c->add_option("--rays", a->rays, "Rays per solve, per level (comma list)")->capture_default_str();
  c->add_option("--solves", a->solves, "Solves (fresh ray subsets) per level")->capture_default_str();
  c->add_option("--iterations", a->iterations, "Iterations per solve, per level")->capture_default_str();
  c->add_option("--time-budget", f.time_budget_s, "Stop starting solves after this many seconds (0: none)")->capture_default_str();
  c->add_option("--rgb-weight", f.loss.rgb, "Photometric loss weight")->capture_default_str();
  c->add_option("--mask-weight", f.loss.mask, "Mask opacity loss weight (with masks)")->capture_default_str();
  auto* distortion = c->add_option("--distortion", f.loss.distortion,
                                   "Distortion loss weight (Mip-NeRF 360; thin opaque surfaces; lbfgs only: "
                                   "0 with --solver lm unless given)")->capture_default_str();
  c->add_option("--depth-weight", a->depth_weight,
                "Depth supervision weight (the training views' depth_file_path maps; lbfgs only); auto: " +
                    std::to_string(int(kAutoDepthWeight)) + " when the capture has depth maps and the solver is lbfgs, else 0")
      ->capture_default_str();
  c->add_option("--depth-spread", a->depth_spread,
                "Weight of the depth spread term (expected squared distance of the ray's termination from the "
                "depth map's: pays for a haze in front of the surface; lbfgs only); auto: " +
                    std::to_string(int(kAutoDepthSpread)) + " when the depth weight is > 0, else 0")
      ->capture_default_str();
  c->add_option("--tv-density", f.tv_density, "Density total-variation weight")->capture_default_str();
  c->add_option("--tv-color", f.tv_color, "Colour total-variation weight")->capture_default_str();
  c->add_option("--laplacian-density", f.laplacian_density,
                "Weight of the squared Laplacian of the raw density (second-order smoothness; lbfgs only)")
      ->capture_default_str();
  c->add_option("--init-alpha", f.init_alpha, "Initial opacity per step inside the visual hull")->capture_default_str();
  c->add_option("--step-ratio", f.march.step_ratio, "Ray-march step in voxels")->capture_default_str();
  c->add_option("--lbfgs-rank", f.lbfgs_rank, "L-BFGS memory")->capture_default_str();
  c->add_option("--threads", f.threads, "Threads (results are identical for a given count)")->capture_default_str();
  c->add_option("--seed", f.seed, "Seed of the ray subsets")->capture_default_str();
  c->add_option("--holdout-every", a->holdout, "Hold out frames i with i % N == 0 (0: none)")->capture_default_str();
  c->add_option("--background", a->background, "With masks: compositing colour r,g,b in 0..1")->capture_default_str();
  c->add_flag("--no-masks", a->no_masks, "Ignore the capture's masks");
  c->add_flag("--no-workspace", a->no_workspace, "Ignore the capture's workspace box (choose bounds from cameras/masks)");
  c->add_option("--memory-limit", a->memory_limit_gb, "Refuse a fit whose estimated peak exceeds this (GB; 0: available memory)");
  c->add_flag("-q,--quiet", f.quiet, "No progress output");
  c->callback([a, distortion] {
    FitOptions o = a->fit;
    o.solver = parse_solver(a->solver);
    if (o.solver == Solver::kLmCgnr && distortion->count() == 0) o.loss.distortion = 0;  // LM has no such term
    o.rays = parse_int_list(a->rays, "--rays");
    o.solves = parse_int_list(a->solves, "--solves");
    o.iterations = parse_int_list(a->iterations, "--iterations");
    o.memory_limit_bytes = a->memory_limit_gb * double(int64_t(1) << 30);
    o.bounds.use_workspace = !a->no_workspace;
    const bool auto_depth = auto_or_number(a->depth_weight, "--depth-weight", &o.loss.depth);
    const bool auto_spread = auto_or_number(a->depth_spread, "--depth-spread", &o.loss.depth_spread);
    o.check();
    const auto bg = parse_number_list(a->background, "--background");
    if (bg.size() != 3) throw InputError("--background: expected r,g,b");
    LoadOptions lo;
    lo.holdout_every = a->holdout;
    lo.use_masks = !a->no_masks;
    lo.train_depth = wants_depth_maps(o, auto_depth);
    lo.background = Eigen::Vector3d(bg[0], bg[1], bg[2]);
    const capture::Capture cap = capture::read_capture(a->capture);
    const Dataset data = load_dataset(cap, lo);
    if (auto_depth) o.loss.depth = auto_depth_weight(data, o.solver);
    if (auto_spread) o.loss.depth_spread = auto_depth_spread(o.loss.depth);
    const FitResult r = fit(data, o);
    GridFile gf;
    gf.grid = r.grid;
    gf.march = o.march;
    gf.march.background = r.background;
    gf.metres_per_unit = data.metres_per_unit;
    Json solves = Json::array();
    for (const auto& s : r.solves)
      solves.push_back({{"level", s.level},
                        {"cells", s.cells},
                        {"solve", s.solve},
                        {"iterations", s.iterations},
                        {"evaluations", s.evaluations},
                        {"loss", s.loss},
                        {"train_psnr_db", s.train_psnr},
                        {"seconds", s.seconds}});
    const Eigen::AlignedBox3d& b = r.bounds.box;
    gf.fit = {{"capture", fs::absolute(a->capture).string()},
              {"solver", solver_name(o.solver)},
              {"resolution", o.resolution},
              {"levels", o.levels},
              {"seed", o.seed},
              {"threads", o.threads},
              {"bounds_source", r.bounds.source},
              {"bounds_min", {b.min().x(), b.min().y(), b.min().z()}},
              {"bounds_max", {b.max().x(), b.max().y(), b.max().z()}},
              {"loss", {{"rgb", o.loss.rgb},
                        {"mask", o.loss.mask},
                        {"distortion", o.loss.distortion},
                        {"depth", o.loss.depth},
                        {"depth_spread", o.loss.depth_spread},
                        {"tv_density", o.tv_density},
                        {"tv_color", o.tv_color},
                        {"laplacian_density", o.laplacian_density}}},
              {"fit_seconds", r.seconds}};
    StagingDir staging(a->out);
    write_grid(staging.path(), gf);
    const fs::path renders = staging.path() / "renders";
    fs::create_directories(renders);
    const EvalResult e = evaluate_views(r.grid, r.occupancy, gf.march, data.test, o.threads, &renders,
                                        data.metres_per_unit);
    const MemoryEstimate est = estimate_memory(r.grid.dims, count_pixels(data.train) + count_pixels(data.test), o);
    Json metrics = {{"fit", gf.fit},
                    {"solves", solves},
                    {"train_views", data.train.size()},
                    {"heldout_views", data.test.size()},
                    {"holdout_every", a->holdout},
                    {"masks", data.has_masks},
                    {"active_points", r.active_points},
                    {"peak_rss_bytes", peak_rss_bytes()},
                    {"process_cpu_seconds", process_cpu_seconds()},
                    {"estimated_peak_bytes", est.total_bytes},
                    {"heldout", metrics_json(e)}};
    write_json_atomic(staging.path() / "metrics.json", metrics);
    staging.commit();
    std::printf("wrote %s: %dx%dx%d grid (%s), fit %.1f s, held-out PSNR %.2f dB, SSIM %.4f (%zu views), peak %s\n",
                a->out.c_str(), r.grid.dims.x() - 1, r.grid.dims.y() - 1, r.grid.dims.z() - 1,
                solver_name(o.solver).c_str(), r.seconds, e.psnr, e.ssim, data.test.size(),
                format_bytes(peak_rss_bytes()).c_str());
  });
}

// A camera file: one nerfstudio-style frame with its intrinsics,
//   {"w": 200, "h": 200, "fl_x": ..., "fl_y": ..., "cx": ..., "cy": ..., "transform_matrix": [[...]x4]}
void read_camera_file(const std::string& path, Eigen::Matrix3d* K, Eigen::Matrix4d* c2w, int* w, int* h) {
  const JsonReader r = JsonReader::from_file(path);
  *w = int(r.at("w").integer());
  *h = int(r.at("h").integer());
  if (*w < 1 || *h < 1) r.at("w").fail("image size must be positive");
  const double fx = r.at("fl_x").number(), fy = r.number_or("fl_y", fx);
  *K << fx, 0, r.number_or("cx", 0.5 * *w), 0, fy, r.number_or("cy", 0.5 * *h), 0, 0, 1;
  *c2w = r.at("transform_matrix").matrix(4, 4);
}

void add_render(CLI::App& group) {
  struct Args {
    std::string grid, capture, camera, frames, out;
    int orbit = 0, threads = 2;
    std::string size = "200x200";
  };
  auto a = std::make_shared<Args>();
  auto* c = group.add_subcommand("render", "Render colour, depth and opacity maps of a grid from cameras");
  c->add_option("grid", a->grid, "Grid folder (grid.json + grid.npy)")->required();
  c->add_option("--capture", a->capture, "Render the cameras of this capture");
  c->add_option("--frames", a->frames, "With --capture: comma list of frame indices (default all)");
  c->add_option("--camera", a->camera, "Render one camera file (w, h, fl_x, fl_y, cx, cy, transform_matrix)");
  c->add_option("--orbit", a->orbit, "Render N novel views on a ring around the grid (30 deg elevation)");
  c->add_option("--size", a->size, "Orbit image size WxH")->capture_default_str();
  c->add_option("--threads", a->threads, "Threads")->capture_default_str();
  c->add_option("-o,--out", a->out, "Output folder (replaced as a whole on success)")->required();
  c->callback([a] {
    const GridFile gf = read_grid(a->grid);
    const Occupancy occ = render_occupancy(gf.grid, gf.march);
    struct Cam {
      std::string name;
      Eigen::Matrix3d K;
      Eigen::Matrix4d c2w;
      int w, h;
    };
    std::vector<Cam> cams;
    if (!a->capture.empty()) {
      capture::ReadOptions ro;
      ro.require_files = false;
      const capture::Capture cap = capture::read_capture(a->capture, ro);
      std::vector<int> frames;
      if (a->frames.empty())
        for (size_t i = 0; i < cap.frames.size(); ++i) frames.push_back(int(i));
      else
        frames = parse_int_list(a->frames, "--frames");
      for (int i : frames) {
        if (i < 0 || i >= int(cap.frames.size()))
          throw InputError("--frames: " + std::to_string(i) + " is not a frame of " + a->capture + " (" +
                           std::to_string(cap.frames.size()) + " frames)");
        const auto& f = cap.frames[i];
        if (f.intrinsics.distorted()) throw InputError(a->capture + ": frames[" + std::to_string(i) + "]: distorted camera; undistort first");
        char name[32];
        std::snprintf(name, sizeof name, "frame_%04d", i);
        cams.push_back({name, f.intrinsics.K(), f.c2w_gl, f.intrinsics.width, f.intrinsics.height});
      }
    }
    if (!a->camera.empty()) {
      Cam cam;
      cam.name = fs::path(a->camera).stem().string();
      read_camera_file(a->camera, &cam.K, &cam.c2w, &cam.w, &cam.h);
      cams.push_back(cam);
    }
    if (a->orbit > 0) {
      int w = 0, h = 0;
      char x = 0;
      std::stringstream ss(a->size);
      if (!(ss >> w >> x >> h) || x != 'x' || w < 1 || h < 1) throw InputError("--size: expected WxH, got '" + a->size + "'");
      const Eigen::AlignedBox3d box = gf.grid.box();
      const Eigen::Vector3d centre = box.center();
      const double fov = 40.0 * M_PI / 180, radius = 0.5 * box.sizes().norm() / std::tan(0.5 * fov) * 1.1;
      for (int i = 0; i < a->orbit; ++i) {
        const double az = 2 * M_PI * i / a->orbit, el = M_PI / 6;
        const Eigen::Vector3d eye = centre + radius * Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
        const Eigen::Vector3d back = (eye - centre).normalized();  // camera +z (OpenGL) points away from the target
        const Eigen::Vector3d right = Eigen::Vector3d::UnitZ().cross(back).normalized();
        const Eigen::Vector3d up = back.cross(right);
        Cam cam;
        char name[32];
        std::snprintf(name, sizeof name, "orbit_%03d", i);
        cam.name = name;
        cam.c2w.setIdentity();
        cam.c2w.block<3, 1>(0, 0) = right;
        cam.c2w.block<3, 1>(0, 1) = up;
        cam.c2w.block<3, 1>(0, 2) = back;
        cam.c2w.block<3, 1>(0, 3) = eye;
        const double f = 0.5 * h / std::tan(0.5 * fov);
        cam.K << f, 0, 0.5 * w, 0, f, 0.5 * h, 0, 0, 1;
        cam.w = w;
        cam.h = h;
        cams.push_back(cam);
      }
    }
    if (cams.empty()) throw InputError("render: give --capture, --camera or --orbit");
    StagingDir staging(a->out);
    for (const Cam& cam : cams)
      write_rendered(staging.path(), cam.name,
                     render_view(gf.grid, occ, gf.march, cam.K, cam.c2w, cam.w, cam.h, a->threads), gf.metres_per_unit);
    staging.commit();
    std::printf("wrote %s: %zu views (colour, _opacity, _depth in 0.1 mm)\n", a->out.c_str(), cams.size());
  });
}

void add_eval(CLI::App& group) {
  struct Args {
    std::string grid, capture, out, renders;
    int holdout = 8, threads = 2;
  };
  auto a = std::make_shared<Args>();
  auto* c = group.add_subcommand("eval", "PSNR and SSIM of a grid on the held-out frames of a capture");
  c->add_option("grid", a->grid, "Grid folder")->required();
  c->add_option("capture", a->capture, "Capture folder or transforms.json")->required();
  c->add_option("--holdout-every", a->holdout, "Held-out frames: i % N == 0 (as in fit)")->capture_default_str();
  c->add_option("--threads", a->threads, "Threads")->capture_default_str();
  c->add_option("-o,--out", a->out, "Write the metrics as JSON here");
  c->add_option("--renders", a->renders, "Write the renders into this folder");
  c->callback([a] {
    if (a->holdout < 1) throw InputError("--holdout-every: must be at least 1 for evaluation");
    const GridFile gf = read_grid(a->grid);
    const capture::Capture cap = capture::read_capture(a->capture);
    LoadOptions lo;
    lo.holdout_every = a->holdout;
    lo.load_train = false;
    lo.min_train_views = 0;
    lo.background = gf.march.background;
    const Dataset data = load_dataset(cap, lo);
    if (data.test.empty()) throw InputError(a->capture + ": no held-out frames");
    const Occupancy occ = render_occupancy(gf.grid, gf.march);
    std::unique_ptr<StagingDir> staging;
    if (!a->renders.empty()) staging = std::make_unique<StagingDir>(a->renders);
    const fs::path rd = staging ? staging->path() : fs::path();
    const EvalResult e = evaluate_views(gf.grid, occ, gf.march, data.test, a->threads, staging ? &rd : nullptr,
                                        gf.metres_per_unit);
    if (!a->out.empty()) write_json_atomic(a->out, metrics_json(e));
    if (staging) staging->commit();
    for (const auto& v : e.views)
      std::printf("frame %4d  PSNR %6.2f dB  SSIM %.4f\n", v.frame, v.psnr, v.ssim);
    std::printf("mean over %zu held-out views: PSNR %.2f dB, SSIM %.4f", e.views.size(), e.psnr, e.ssim);
    if (std::isfinite(e.psnr_object)) std::printf(", object-only PSNR %.2f dB", e.psnr_object);
    if (std::isfinite(e.depth_error_median))
      std::printf(", median depth error %.3g mm (median depth: %.3g mm)", e.depth_error_median * gf.metres_per_unit * 1e3,
                  e.median_depth_error_median * gf.metres_per_unit * 1e3);
    std::printf("\n");
  });
}

void add_memory(CLI::App& group) {
  struct Args {
    int views = 64;
    std::string size = "200x200", solver = "lbfgs";
    std::string resolutions = "32,64,128,256,384,512";
  };
  auto a = std::make_shared<Args>();
  auto* c = group.add_subcommand("memory", "Estimated peak memory of a fit per resolution (cubic bounds, upper bound)");
  c->add_option("--views", a->views, "Views in the capture")->capture_default_str();
  c->add_option("--size", a->size, "Image size WxH")->capture_default_str();
  c->add_option("--solver", a->solver, "lbfgs or lm")->capture_default_str();
  c->add_option("--resolutions", a->resolutions, "Comma list")->capture_default_str();
  c->callback([a] {
    int w = 0, h = 0;
    char x = 0;
    std::stringstream ss(a->size);
    if (!(ss >> w >> x >> h) || x != 'x') throw InputError("--size: expected WxH");
    FitOptions o;
    o.solver = parse_solver(a->solver);
    const int64_t avail = available_memory_bytes();
    std::printf("resolution  points      estimated peak   (available %s)\n", format_bytes(avail).c_str());
    for (int r : parse_int_list(a->resolutions, "--resolutions")) {
      const MemoryEstimate m = estimate_memory(Eigen::Vector3i::Constant(r + 1), int64_t(a->views) * w * h, o);
      std::printf("%10d  %10lld  %14s%s\n", r, static_cast<long long>(m.points), format_bytes(m.total_bytes).c_str(),
                  m.total_bytes > avail ? "  (refused here)" : "");
    }
  });
}

}  // namespace

void add_commands(CLI::App& app) {
  auto* group = app.add_subcommand("reconstruct", "Radiance-field reconstruction: fit, render, eval, memory");
  group->require_subcommand(1);
  add_fit(*group);
  add_render(*group);
  add_eval(*group);
  add_memory(*group);
}

}  // namespace pong::reconstruct
