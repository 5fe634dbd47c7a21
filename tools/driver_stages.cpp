#include "tools/driver_stages.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>

#include "capture/plan.h"
#include "capture/synthetic.h"
#include "capture/transforms.h"
#include "datasets/core/error.h"
#include "datasets/core/files.h"
#include "datasets/mesh_check.h"
#include "datasets/mesh_io.h"
#include "datasets/mesher.h"
#include "datasets/object.h"
#include "reconstruct/fit.h"
#include "reconstruct/grid_io.h"
#include "reconstruct/memory.h"
#include "reconstruct/render.h"
#include "surface/mesh_compare.h"
#include "surface/view_visibility.h"
#include "surface/convex_decomposition.h"
#if __has_include("surface/concavity_decomposition.h")
#include "surface/concavity_decomposition.h"
#define PONG_DRIVER_HAS_CONCAVITY 1
#endif
#include "surface/extract.h"

// The grasp and execute stages join the table when their entry points are in the tree (the lead's
// grasp/synthesis_stage.h and execute/execute_stage.h) and their libraries are in the build
// (tools/CMakeLists.txt links them and defines PONG_DRIVER_LINKS_<STAGE>).
#if defined(PONG_DRIVER_LINKS_GRASP) && __has_include("grasp/synthesis_stage.h")
#include "grasp/synthesis_stage.h"
#define PONG_DRIVER_HAS_GRASP 1
#endif
#if defined(PONG_DRIVER_LINKS_EXECUTE) && __has_include("execute/execute_stage.h")
#include "execute/execute_stage.h"
#define PONG_DRIVER_HAS_EXECUTE 1
#endif

namespace pong::tools {

JsonReader StageContext::section(const std::string& name) const {
  return JsonReader(*config, config_name, "").at(name);
}

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void refuse_unknown(const JsonReader& r, const std::vector<std::string>& known) {
  for (const auto& k : r.keys())
    if (std::find(known.begin(), known.end(), k) == known.end()) r.fail("unknown field '" + k + "'");
}

std::vector<int> int_list(const JsonReader& r) {
  std::vector<int> out;
  for (const auto& v : r.items()) {
    const int64_t x = v.integer();
    if (x < 1) v.fail("must be at least 1");
    out.push_back(int(x));
  }
  if (out.empty()) r.fail("must not be empty");
  return out;
}

Json nullable(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

uint64_t run_seed(const StageContext& c) { return c.config->value("seed", uint64_t(0)); }
int run_threads(const StageContext& c) { return c.config->value("threads", 2); }

// ---------------------------------------------------------------------------------------- capture

void check_capture(const StageContext& c) {
  if (c.external_capture) return;  // the capture section is not used
  const JsonReader s = c.section("capture");
  capture::SyntheticOptions defaults;
  (void)capture::synthetic_options_from_json(s, defaults).check();
}

StageResult run_capture(const StageContext& c) {
  StageResult r;
  r.stage = "capture";
  if (c.external_capture) {
    // A real (or earlier) capture: validated and recorded where it is; it is not copied.
    const capture::Capture cap = capture::read_capture(c.capture_dir);
    r.figures = {{"frames", cap.frames.size()}, {"source", fs::absolute(c.capture_dir).string()}, {"layout", cap.layout},
                 {"masks", std::any_of(cap.frames.begin(), cap.frames.end(), [](const auto& f) { return f.mask_path.has_value(); })}};
    r.outputs.push_back(c.capture_dir.string());
    return r;
  }
  const JsonReader cfg(*c.config, c.config_name, "");
  datasets::BuiltinOptions bo;
  const datasets::Object object = datasets::resolve_object(cfg.at("object").string(), bo);
  capture::SyntheticOptions so = capture::synthetic_options_from_json(cfg.at("capture"), capture::SyntheticOptions{});
  so.seed = run_seed(c);
  so.quiet = c.quiet;
  const fs::path out = c.run_dir / "capture";
  const auto s = capture::render_synthetic_capture(object, so, out);
  r.figures = {{"object", object.name},
               {"triangles", object.mesh.num_faces()},
               {"views", s.views},
               {"image_size", {so.plan.width, so.plan.height}},
               {"render_seconds", s.render_seconds},
               {"write_seconds", s.write_seconds}};
  r.outputs = {(out / "transforms.json").string(), (out / "images").string(), (out / "masks").string(),
               (out / "depth").string(), (out / "normals").string()};
  return r;
}

// ------------------------------------------------------------------------------------ reconstruct

struct ReconstructSettings {
  reconstruct::FitOptions fit;
  bool auto_depth = false;  // depth_weight "auto": resolved against the loaded data (reconstruct::auto_depth_weight)
  bool auto_spread = false;  // depth_spread "auto": resolved from the depth weight (reconstruct::auto_depth_spread)
  reconstruct::LoadOptions load;
  int orbit_views = 0, orbit_w = 0, orbit_h = 0;
};

Json reconstruct_defaults_json() {
  // The driver's defaults differ from `pong reconstruct fit`'s (128^3) in resolution only: 96^3 keeps
  // the main command inside its time budget (README "Running the pipeline" has the measured trade-off).
  reconstruct::FitOptions f;
  return {{"resolution", 96},
          {"levels", f.levels},
          {"solver", reconstruct::solver_name(f.solver)},
          {"rays", f.rays},
          {"solves", f.solves},
          {"iterations", f.iterations},
          {"time_budget_s", f.time_budget_s},
          {"holdout_every", 8},
          {"masks", true},
          {"background", {1.0, 1.0, 1.0}},
          {"rgb_weight", f.loss.rgb},
          {"mask_weight", f.loss.mask},
          {"distortion", f.loss.distortion},
          // "auto": reconstruct::kAutoDepthWeight when the capture's training views have depth maps (a
          // synthetic capture's are a simulated stereo camera's, capture.depth_noise), else 0.
          {"depth_weight", "auto"},
          // "auto": reconstruct::kAutoDepthSpread when the depth weight is > 0, else 0.
          {"depth_spread", "auto"},
          {"tv_density", f.tv_density},
          {"tv_color", f.tv_color},
          {"laplacian_density", f.laplacian_density},
          {"memory_limit_gb", 0.0},
          {"orbit_views", 4},
          {"orbit_size", {160, 160}}};
}

// A weight given as "auto" (true; *value untouched, resolved later against the data) or a number.
bool auto_or_number(const JsonReader& v, double* value) {
  if (!v.raw().is_string()) {
    *value = v.number();
    return false;
  }
  if (v.string() != "auto") v.fail("expected \"auto\" or a number, got '" + v.string() + "'");
  return true;
}

ReconstructSettings reconstruct_settings(const StageContext& c) {
  const JsonReader s = c.section("reconstruct");
  refuse_unknown(s, {"resolution", "levels", "solver", "rays", "solves", "iterations", "time_budget_s", "holdout_every",
                     "masks", "background", "rgb_weight", "mask_weight", "distortion", "depth_weight", "depth_spread",
                     "tv_density", "tv_color", "laplacian_density", "memory_limit_gb", "orbit_views", "orbit_size"});
  ReconstructSettings r;
  reconstruct::FitOptions& f = r.fit;
  f.resolution = int(s.at("resolution").integer());
  f.levels = int(s.at("levels").integer());
  f.solver = reconstruct::parse_solver(s.at("solver").string());
  f.rays = int_list(s.at("rays"));
  f.solves = int_list(s.at("solves"));
  f.iterations = int_list(s.at("iterations"));
  f.time_budget_s = s.at("time_budget_s").number();
  f.loss.rgb = s.at("rgb_weight").number();
  f.loss.mask = s.at("mask_weight").number();
  f.loss.distortion = s.at("distortion").number();
  r.auto_depth = auto_or_number(s.at("depth_weight"), &f.loss.depth);
  r.auto_spread = auto_or_number(s.at("depth_spread"), &f.loss.depth_spread);
  f.tv_density = s.at("tv_density").number();
  f.tv_color = s.at("tv_color").number();
  f.laplacian_density = s.at("laplacian_density").number();
  f.memory_limit_bytes = s.at("memory_limit_gb").number() * double(int64_t(1) << 30);
  f.threads = run_threads(c);
  f.seed = run_seed(c);
  f.quiet = c.quiet;
  try {
    f.check();
  } catch (const InputError& e) {
    s.fail(e.what());
  }
  r.load.holdout_every = int(s.at("holdout_every").integer());
  if (r.load.holdout_every < 1) s.at("holdout_every").fail("must be at least 1 (the driver evaluates held-out views)");
  r.load.use_masks = s.at("masks").boolean();
  r.load.train_depth = reconstruct::wants_depth_maps(f, r.auto_depth);
  const Eigen::VectorXd bg = s.at("background").vector(3);
  r.load.background = bg;
  r.orbit_views = int(s.at("orbit_views").integer());
  if (r.orbit_views < 0 || r.orbit_views > 64) s.at("orbit_views").fail("must be in 0..64");
  const Eigen::VectorXd os = s.at("orbit_size").vector(2);
  r.orbit_w = int(os[0]);
  r.orbit_h = int(os[1]);
  if (r.orbit_w < 8 || r.orbit_h < 8 || r.orbit_w > 2048 || r.orbit_h > 2048) s.at("orbit_size").fail("must be in 8..2048");
  return r;
}

// Novel views on a ring at 30 degrees elevation around the grid's box (looking at its centre).
void render_orbit(const reconstruct::GridFile& gf, const reconstruct::Occupancy& occ, const ReconstructSettings& s,
                  int threads, const fs::path& dir) {
  const Eigen::AlignedBox3d box = gf.grid.box();
  const Eigen::Vector3d centre = box.center();
  const double fov = 40.0 * M_PI / 180, radius = 0.5 * box.sizes().norm() / std::tan(0.5 * fov) * 1.1;
  const double f = 0.5 * s.orbit_h / std::tan(0.5 * fov);
  Eigen::Matrix3d K;
  K << f, 0, 0.5 * s.orbit_w, 0, f, 0.5 * s.orbit_h, 0, 0, 1;
  for (int i = 0; i < s.orbit_views; ++i) {
    const double az = 2 * M_PI * i / s.orbit_views, el = M_PI / 6;
    const Eigen::Vector3d eye =
        centre + radius * Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    char name[32];
    std::snprintf(name, sizeof name, "orbit_%03d", i);
    reconstruct::write_rendered(dir, name,
                                reconstruct::render_view(gf.grid, occ, gf.march, K, capture::look_at(eye, centre),
                                                         s.orbit_w, s.orbit_h, threads),
                                gf.metres_per_unit);
  }
}

StageResult run_reconstruct(const StageContext& c) {
  using namespace reconstruct;
  ReconstructSettings s = reconstruct_settings(c);
  const capture::Capture cap = capture::read_capture(c.capture_dir);
  const Dataset data = load_dataset(cap, s.load);
  if (s.auto_depth) s.fit.loss.depth = auto_depth_weight(data, s.fit.solver);
  if (s.auto_spread) s.fit.loss.depth_spread = auto_depth_spread(s.fit.loss.depth);
  const FitResult r = fit(data, s.fit);
  GridFile gf;
  gf.grid = r.grid;
  gf.march = s.fit.march;
  gf.march.background = r.background;
  gf.metres_per_unit = data.metres_per_unit;
  const Eigen::AlignedBox3d& b = r.bounds.box;
  gf.fit = {{"capture", fs::absolute(c.capture_dir).string()},
            {"solver", solver_name(s.fit.solver)},
            {"resolution", s.fit.resolution},
            {"levels", s.fit.levels},
            {"seed", s.fit.seed},
            {"threads", s.fit.threads},
            {"bounds_source", r.bounds.source},
            {"bounds_min", {b.min().x(), b.min().y(), b.min().z()}},
            {"bounds_max", {b.max().x(), b.max().y(), b.max().z()}},
            {"depth_weight", s.fit.loss.depth},
            {"depth_spread", s.fit.loss.depth_spread},
            {"fit_seconds", r.seconds}};
  const fs::path out = c.run_dir / "reconstruct";
  StagingDir staging(out);
  write_grid(staging.path(), gf);
  const fs::path renders = staging.path() / "renders";
  fs::create_directories(renders);
  const EvalResult e = evaluate_views(r.grid, r.occupancy, gf.march, data.test, s.fit.threads, &renders,
                                      data.metres_per_unit);
  const auto t_orbit = std::chrono::steady_clock::now();
  render_orbit(gf, render_occupancy(gf.grid, gf.march), s, s.fit.threads, renders);
  const double orbit_seconds = seconds_since(t_orbit);
  Json views = Json::array(), solves = Json::array();
  for (const auto& v : e.views)
    views.push_back({{"frame", v.frame}, {"psnr_db", v.psnr}, {"ssim", v.ssim}, {"psnr_object_db", nullable(v.psnr_object)},
                     {"depth_error_median", nullable(v.depth_error_median)}});
  for (const auto& sr : r.solves)
    solves.push_back({{"level", sr.level}, {"cells", sr.cells}, {"solve", sr.solve}, {"iterations", sr.iterations},
                      {"evaluations", sr.evaluations}, {"loss", sr.loss}, {"train_psnr_db", sr.train_psnr},
                      {"seconds", sr.seconds}});
  // Same layout as `pong reconstruct fit`'s metrics.json, so either can feed the report and the evaluation.
  const Json metrics = {{"fit", gf.fit},
                        {"solves", solves},
                        {"train_views", data.train.size()},
                        {"heldout_views", data.test.size()},
                        {"holdout_every", s.load.holdout_every},
                        {"masks", data.has_masks},
                        {"active_points", r.active_points},
                        {"peak_rss_bytes", peak_rss_bytes()},
                        {"process_cpu_seconds", process_cpu_seconds()},
                        {"heldout",
                         {{"psnr_db", e.psnr}, {"ssim", e.ssim}, {"psnr_object_db", nullable(e.psnr_object)},
                          {"depth_error_median", nullable(e.depth_error_median)}, {"views", views}, {"seconds", e.seconds}}},
                        {"orbit_views", s.orbit_views}};
  write_json_atomic(staging.path() / "metrics.json", metrics);
  staging.commit();
  StageResult res;
  res.stage = "reconstruct";
  res.figures = {{"resolution", s.fit.resolution},
                 {"grid_points", {r.grid.dims.x(), r.grid.dims.y(), r.grid.dims.z()}},
                 {"active_points", r.active_points},
                 {"train_views", data.train.size()},
                 {"heldout_views", data.test.size()},
                 {"depth_weight", s.fit.loss.depth},
                 {"depth_spread", s.fit.loss.depth_spread},
                 {"train_depth_views", data.train_depth_views},
                 {"fit_seconds", r.seconds},
                 {"heldout_psnr_db", e.psnr},
                 {"heldout_ssim", e.ssim},
                 {"eval_seconds", e.seconds},
                 {"orbit_seconds", orbit_seconds},
                 {"peak_rss_bytes", peak_rss_bytes()}};
  // Ground-truth-only figures (synthetic captures: masks and depth maps) appear only when defined.
  if (std::isfinite(e.psnr_object)) res.figures["heldout_psnr_object_db"] = e.psnr_object;
  if (std::isfinite(e.depth_error_median))
    res.figures["depth_error_median_mm"] = e.depth_error_median * data.metres_per_unit * 1e3;
  res.outputs = {(out / "grid.npy").string(), (out / "grid.json").string(), (out / "metrics.json").string(),
                 (out / "renders").string()};
  return res;
}

// ---------------------------------------------------------------------------------------- surface

// The decimated copy HACD decomposes by default (decompose_faces "auto"; the surface benchmark times
// HACD at 2000 faces, and it takes minutes at 15k).
constexpr int64_t kHacdDecomposeFaces = 3000;

struct SurfaceSettings {
  surface::ExtractOptions extract;
  bool decompose = true;
  surface::DecompositionOptions pieces;
  int64_t decompose_faces = 0;
  surface::MetricsOptions metrics;
  std::string method = "hacd";  // "ours" (concavity_decomposition.h) or "hacd", as `pong surface decompose --method`
  int voxels = 48;
  std::vector<int> retry_voxels;     // "ours": ConcavityOptions::retry_voxels
  int ground_truth_samples = 50000;  // mesh vs the dataset object (mesh_compare.h); 0: not compared
};

Json surface_defaults_json() {
  surface::ExtractOptions e;
  surface::DecompositionOptions d;
#ifdef PONG_DRIVER_HAS_CONCAVITY
  const std::string method = "ours";  // the decompose command's default
  const int voxels = surface::ConcavityOptions{}.voxels;
  const std::vector<int> retry_voxels = surface::ConcavityOptions{}.retry_voxels;
#else
  const std::string method = "hacd";
  const int voxels = 48;
  const std::vector<int> retry_voxels;
#endif
  return {{"level", "auto"},
          {"method", method},
          {"voxels", voxels},
          // "ours": decomposed again at these voxel counts while a piece lies more than 2% of D outside.
          {"retry_voxels", retry_voxels},
          {"field", surface::density_field_name(e.field)},
          {"void_radius", e.void_radius_voxels},
          // Cavity filling guided by a smoother copy (enclosed_voids.h; `pong surface extract --cavity-guide`).
          {"cavity_fill", e.cavity_fill.to_json()},
          {"smoothing_m", e.smoothing_m},
          // Denoising of the marching-cubes mesh (mesh_smoothing.h; `pong surface extract --smooth ...`).
          {"mesh_smoothing", e.mesh_smoothing.to_json()},
          // Cut below the table plane (support_plane.h): "capture" (a synthetic capture's table), "none", or z in m.
          {"support_plane", e.support_from_capture ? "capture" : "none"},
          // Fill the unseen gap under the solid down to that plane where it starts within this many voxels
          // above it (support_plane.h fill_to_support_plane; `pong surface extract --support-fill`; 0: off).
          {"support_fill_voxels", e.support_fill_voxels},
          // Fill the empty points no view of the capture can have seen (unseen_space.h; `pong surface
          // extract --unseen-fill`); needs the capture's cameras, so a capture without masks (whose
          // capture the stage does not read) is not filled.
          {"unseen_fill", e.unseen_fill.enabled},
          {"faces", e.target_faces},
          {"sigma_model", surface::sigma_model_name(e.sigma.model)},
          {"k_curv_m", e.sigma.k_curv_m},
          {"sigma0", e.sigma.sigma0},
          {"decompose", true},
          {"pieces", d.max_pieces},
          {"hull_vertices", d.max_hull_vertices},
          {"concavity", d.hacd_concavity},
          // The mesh the decomposition sees: "auto" = mesh.ply itself for "ours" (it judges a fine mesh on
          // its own edge-collapsed copy, ConcavityOptions::proxy_faces, and its pieces cover the mesh they
          // are made from, so mesh.ply is covered exactly), a decimated copy of kHacdDecomposeFaces for
          // "hacd" (its cost grows quickly with the face count); a number: a copy of that many (0: the mesh).
          {"decompose_faces", "auto"},
          {"metrics_samples", surface::MetricsOptions{}.volume_samples},
          // A synthetic capture's object is known: the mesh's Chamfer / normal error / F-scores against it.
          {"ground_truth_samples", SurfaceSettings{}.ground_truth_samples}};
}

SurfaceSettings surface_settings(const StageContext& c) {
  const JsonReader s = c.section("surface");
  refuse_unknown(s, {"level", "field", "void_radius", "cavity_fill", "method", "voxels", "retry_voxels", "smoothing_m", "mesh_smoothing", "support_plane", "support_fill_voxels", "unseen_fill", "faces", "sigma_model", "k_curv_m", "sigma0", "decompose", "pieces",
                     "hull_vertices", "concavity", "decompose_faces", "metrics_samples", "ground_truth_samples"});
  SurfaceSettings r;
  const JsonReader level = s.at("level");
  if (level.raw().is_string()) {
    if (level.string() != "auto") level.fail("expected \"auto\" or a number, got '" + level.string() + "'");
  } else {
    r.extract.level = level.number();
  }
  try {
    r.extract.field = surface::parse_density_field(s.at("field").string());
  } catch (const InputError& e) {
    s.at("field").fail(e.what());
  }
  r.extract.void_radius_voxels = int(s.at("void_radius").integer());  // < 0: no void filling
  r.extract.cavity_fill = surface::cavity_fill_from_json(s.at("cavity_fill"), surface::ExtractOptions{}.cavity_fill);
  r.extract.smoothing_m = s.at("smoothing_m").number();
  r.extract.mesh_smoothing = surface::mesh_smoothing_from_json(s.at("mesh_smoothing"), surface::ExtractOptions{}.mesh_smoothing);
  {
    const JsonReader sp = s.at("support_plane");
    r.extract.support_from_capture = false;
    if (sp.raw().is_string()) {
      if (sp.string() == "capture") r.extract.support_from_capture = true;
      else if (sp.string() != "none") sp.fail("expected \"capture\", \"none\" or a height in m, got '" + sp.string() + "'");
    } else {
      r.extract.support_z_m = sp.number();
    }
  }
  r.extract.support_fill_voxels = s.at("support_fill_voxels").number();
  if (!(r.extract.support_fill_voxels >= 0)) s.at("support_fill_voxels").fail("must be >= 0");
  r.extract.unseen_fill.enabled = s.at("unseen_fill").boolean();
  r.extract.target_faces = s.at("faces").integer();
  if (r.extract.target_faces < 0) s.at("faces").fail("must be >= 0");
  r.extract.sigma.model = surface::parse_sigma_model(s.at("sigma_model").string());
  r.extract.sigma.k_curv_m = s.at("k_curv_m").number();
  r.extract.sigma.sigma0 = s.at("sigma0").number();
  try {
    r.extract.sigma.validate();
  } catch (const InputError& e) {
    s.fail(e.what());
  }
  r.decompose = s.at("decompose").boolean();
  r.method = s.at("method").string();
#ifdef PONG_DRIVER_HAS_CONCAVITY
  if (r.method != "ours" && r.method != "hacd") s.at("method").fail("expected \"ours\" or \"hacd\", got '" + r.method + "'");
#else
  if (r.method != "hacd") s.at("method").fail("expected \"hacd\" (the only method in this build), got '" + r.method + "'");
#endif
  r.voxels = int(s.at("voxels").integer());
  if (r.voxels < 8) s.at("voxels").fail("must be at least 8");
  for (const JsonReader& v : s.at("retry_voxels").items()) {
    const int64_t x = v.integer();
    if (x < 8 || x > 4096) v.fail("must be in 8..4096");
    r.retry_voxels.push_back(int(x));
  }
  r.pieces.max_pieces = int(s.at("pieces").integer());
  if (r.pieces.max_pieces < 1) s.at("pieces").fail("must be at least 1");
  r.pieces.max_hull_vertices = int(s.at("hull_vertices").integer());
  if (r.pieces.max_hull_vertices < 4) s.at("hull_vertices").fail("must be at least 4");
  r.pieces.hacd_concavity = s.at("concavity").number();
  const JsonReader df = s.at("decompose_faces");
  if (df.raw().is_string()) {
    if (df.string() != "auto") df.fail("expected \"auto\" or a number of faces, got '" + df.string() + "'");
    r.decompose_faces = r.method == "hacd" ? kHacdDecomposeFaces : 0;
  } else {
    r.decompose_faces = df.integer();
    if (r.decompose_faces < 0) df.fail("must be >= 0 (0: the full mesh)");
  }
  r.metrics.volume_samples = int(s.at("metrics_samples").integer());
  if (r.metrics.volume_samples < 8) s.at("metrics_samples").fail("must be at least 8");
  r.ground_truth_samples = int(s.at("ground_truth_samples").integer());
  if (r.ground_truth_samples < 0) s.at("ground_truth_samples").fail("must be >= 0 (0: no comparison)");
  return r;
}

// The mesh HACD sees: decimated to about `faces` triangles when that keeps it watertight (quadric
// decimation can break manifoldness on thin parts; then twice the faces is tried, up to the full mesh).
TriangleMesh decomposition_input(const TriangleMesh& mesh, int64_t faces, std::string* note) {
  for (int64_t target = faces; target > 0 && target < mesh.num_faces(); target *= 2) {
    TriangleMesh d = datasets::decimate_mesh(mesh, target);
    const datasets::MeshReport rep = datasets::check_mesh(d);
    if (rep.ok()) {
      *note = "decimated to " + std::to_string(d.num_faces()) + " faces";
      return d;
    }
  }
  *note = "full mesh";
  return mesh;
}

Json decompose_into(const TriangleMesh& mesh, const SurfaceSettings& s, const fs::path& out, double* seconds) {
  std::string note;
  const TriangleMesh input = decomposition_input(mesh, s.decompose_faces, &note);
  const auto t0 = std::chrono::steady_clock::now();
  double hacd_seconds = 0;
  std::vector<surface::ConvexPiece> pieces;
  Json options = {{"max_pieces", s.pieces.max_pieces}};
#ifdef PONG_DRIVER_HAS_CONCAVITY
  if (s.method == "ours") {
    surface::ConcavityOptions co;
    co.max_pieces = s.pieces.max_pieces;
    co.voxels = s.voxels;
    co.retry_voxels = s.retry_voxels;
    surface::ConcavityStats st;
    pieces = surface::decompose_concavity(input, co, &hacd_seconds, &st);
    options["voxels"] = co.voxels;
    options["retry_voxels"] = co.retry_voxels;
    options["voxels_used"] = st.voxels_used;
    options["attempts"] = st.attempts_json();
  }
#endif
  if (s.method == "hacd") {
    pieces = surface::decompose_hacd(input, s.pieces, &hacd_seconds);
    options["max_hull_vertices"] = s.pieces.max_hull_vertices;
    options["concavity"] = s.pieces.hacd_concavity;
  }
  // Metrics against the mesh decomposed (coverage there is exact for "ours": uncovered ~1e-14 %), and
  // how far the full-resolution mesh.ply, the surface the pieces stand for, lies outside the union (a
  // decimated copy's error, 0.06-0.16% of D in session 12's default runs; the same figure when nothing
  // was decimated, the default for "ours").
  surface::DecompositionMetrics m = surface::decomposition_metrics(input, pieces, s.metrics);
  m.seconds = hacd_seconds;
  Json j = m.to_json();
  j["full_mesh_uncovered_pct_of_diagonal"] =
      input.num_faces() == mesh.num_faces() ? m.uncovered_pct : surface::uncovered_pct(mesh, pieces, s.metrics.max_surface_samples);
  j["method"] = s.method;
  j["input"] = fs::absolute(out.parent_path() / "mesh.ply").string();
  j["input_triangles"] = mesh.num_faces();
  j["decomposition_input_triangles"] = input.num_faces();
  j["decomposition_input"] = note;
  j["metrics_against"] = input.num_faces() == mesh.num_faces() ? "mesh.ply (full resolution)"
                                                               : "the decimated copy decomposed (full_mesh_uncovered_pct_of_diagonal: mesh.ply)";
  j["options"] = options;
  Json files = Json::array();
  StagingDir stage(out);
  for (size_t i = 0; i < pieces.size(); ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "hull_%02zu", i);
    datasets::write_obj(pieces[i].mesh, stage.path() / (std::string(name) + ".obj"));
    datasets::write_stl(pieces[i].mesh, stage.path() / (std::string(name) + ".stl"));
    files.push_back({{"obj", std::string(name) + ".obj"}, {"stl", std::string(name) + ".stl"},
                     {"vertices", pieces[i].mesh.num_vertices()}, {"volume_m3", pieces[i].volume_m3}});
  }
  j["hulls"] = files;
  write_json_atomic(stage.path() / "decomposition.json", j);
  stage.commit();
  *seconds = seconds_since(t0);
  return j;
}

StageResult run_surface(const StageContext& c) {
  SurfaceSettings s = surface_settings(c);
  if (c.external_capture) {
    // Silhouettes need masks; a real capture without them gets the gradient criterion instead.
    const capture::Capture cap = capture::read_capture(c.capture_dir);
    const bool masks = std::any_of(cap.frames.begin(), cap.frames.end(), [](const auto& f) { return f.mask_path.has_value(); });
    if (masks) s.extract.capture = c.capture_dir;
    else s.extract.use_capture = false;
  }
  const fs::path out = c.run_dir / "surface";
  const auto t0 = std::chrono::steady_clock::now();
  const surface::ExtractResult e = surface::extract_surface((c.run_dir / "reconstruct").string(), out, s.extract);
  const double extract_seconds = seconds_since(t0);
  const Json& sj = e.summary;
  StageResult r;
  r.stage = "surface";
  r.figures = {{"level", sj["level"]["value"]},
               {"level_method", sj["level"]["method"]},
               {"smoothing_m", sj["smoothing_m"]},
               {"mesh_smoothing", sj["mesh"]["smoothing"]["method"]},
               {"triangles", sj["mesh"]["faces"]},
               {"vertices", sj["mesh"]["vertices"]},
               {"watertight", sj["mesh"]["watertight"]},
               {"volume_m3", sj["mesh"]["volume_m3"]},
               {"area_m2", sj["mesh"]["area_m2"]},
               {"extract_seconds", extract_seconds}};
  if (sj["level"].contains("silhouette_iou")) r.figures["silhouette_iou"] = sj["level"]["silhouette_iou"];
  if (sj.contains("unseen_fill")) r.figures["unseen_filled_points"] = sj["unseen_fill"]["filled_points"];
  r.outputs = {(out / "surface.json").string(), (out / "mesh.ply").string(), (out / "curvature.ply").string()};
  const TriangleMesh mesh = datasets::read_mesh(out / "mesh.ply");
  if (!c.external_capture && s.ground_truth_samples > 0 && c.config->contains("object") && (*c.config)["object"].is_string()) {
    // The capture was rendered from this object in its own frame: the mesh compares with it directly.
    surface::MeshCompareOptions o;
    o.samples = s.ground_truth_samples;
    o.seed = run_seed(c);
    const TriangleMesh truth = datasets::resolve_object((*c.config)["object"].get<std::string>()).mesh;
    // Split into the truth the capture's views see and the rest (the fit's guess; view_visibility.h).
    // The split is a diagnosis: a capture it cannot use (moved away after the reconstruct stage, no
    // pinhole frame) loses the split, not the stage.
    std::optional<surface::ViewVisibility> visibility;
    try {
      visibility.emplace(surface::capture_visibility(truth, c.capture_dir.string()));
      o.seen = visibility->seen_test();
    } catch (const Error& e) {
      r.figures["seen_split"] = std::string("not computed: ") + e.what();
    }
    const surface::MeshComparison q = surface::compare_meshes(mesh, truth, o);
    write_json_atomic(out / "ground_truth.json", q.to_json());
    r.figures["chamfer_pct_diagonal"] = q.chamfer_pct_diagonal;
    r.figures["chamfer_mm"] = 1e3 * q.chamfer_m;
    r.figures["accuracy_median_mm"] = 1e3 * q.accuracy_median_m;
    r.figures["normal_error_median_deg"] = q.normal_error_median_deg;
    if (q.seen) {
      r.figures["seen_area_fraction"] = q.seen->reference_area_fraction;
      r.figures["seen_chamfer_pct_diagonal"] = q.seen->chamfer_pct_diagonal;
      r.figures["seen_normal_error_median_deg"] = q.seen->normal_error_median_deg;
      r.figures["unseen_normal_error_median_deg"] = q.unseen->normal_error_median_deg;
    }
    for (const surface::FScore& f : q.f_scores)
      r.figures["f_score_" + std::to_string(static_cast<int>(std::lround(1e3 * f.threshold_m))) + "mm"] = f.f;
    r.outputs.push_back((out / "ground_truth.json").string());
  }
  if (s.decompose) {
    double secs = 0;
    const Json d = decompose_into(mesh, s, out / "hulls", &secs);
    r.figures["pieces"] = d["hulls"].size();
    for (const char* k : {"excess_volume_pct", "missing_volume_pct", "uncovered_pct_of_diagonal", "full_mesh_uncovered_pct_of_diagonal",
                          "outside_pct_of_diagonal"})
      if (d.contains(k)) r.figures[k] = d[k];
    r.figures["decomposition_method"] = d["method"];
    r.figures["decomposition_input_triangles"] = d["decomposition_input_triangles"];
    r.figures["decompose_seconds"] = secs;
    r.outputs.push_back((out / "hulls").string());
  }
  return r;
}

// ----------------------------------------------------------------------------- grasp and execute

#ifdef PONG_DRIVER_HAS_GRASP
StageResult run_grasp(const StageContext& c) {
  StageResult r;
  r.stage = "grasp";
  r.figures = grasp::run_grasp_stage(c.run_dir / "surface", c.run_dir / "grasp", c.config->at("grasp"));
  r.outputs = {(c.run_dir / "grasp" / "grasps.json").string()};
  return r;
}
#endif
#ifdef PONG_DRIVER_HAS_EXECUTE
StageResult run_execute(const StageContext& c) {
  StageResult r;
  r.stage = "execute";
  r.figures = execute::run_execute_stage(c.run_dir, c.config->at("execute"));
  r.outputs = {(c.run_dir / "execute").string()};
  return r;
}
#endif

void check_object_section(const StageContext& c, const std::string& name) {
  const JsonReader s = c.section(name);
  if (!s.raw().is_object()) s.fail("expected an object");
}

}  // namespace

Json reconstruct_defaults() { return reconstruct_defaults_json(); }
Json surface_defaults() { return surface_defaults_json(); }

const std::vector<StageDef>& stage_table() {
  static const std::vector<StageDef> table = [] {
    std::vector<StageDef> t;
    t.push_back({"capture", true, [](const StageContext& c) {
                   return c.external_capture ? std::vector<fs::path>{c.capture_dir} : std::vector<fs::path>{};
                 },
                 check_capture, run_capture});
    t.push_back({"reconstruct", true,
                 [](const StageContext& c) {
                   // An external capture may name its transforms.json directly.
                   const bool file = c.external_capture && fs::is_regular_file(c.capture_dir);
                   return std::vector<fs::path>{file ? c.capture_dir : c.capture_dir / "transforms.json"};
                 },
                 [](const StageContext& c) { (void)reconstruct_settings(c); }, run_reconstruct});
    t.push_back({"surface", true,
                 [](const StageContext& c) {
                   return std::vector<fs::path>{c.run_dir / "reconstruct" / "grid.json",
                                                c.run_dir / "reconstruct" / "grid.npy"};
                 },
                 [](const StageContext& c) { (void)surface_settings(c); }, run_surface});
    // grasp: reads surface/ (surface.json, mesh.ply, hulls/), writes grasp/grasps.json.
    StageDef grasp{"grasp", false,
                   [](const StageContext& c) {
                     return std::vector<fs::path>{c.run_dir / "surface" / "surface.json", c.run_dir / "surface" / "mesh.ply"};
                   },
                   [](const StageContext& c) { check_object_section(c, "grasp"); }, nullptr};
#ifdef PONG_DRIVER_HAS_GRASP
    grasp.check = [](const StageContext& c) { grasp::check_grasp_config(c.config->at("grasp"), c.config_name); };
    grasp.available = true;
    grasp.run = run_grasp;
#endif
    t.push_back(grasp);
    // execute: reads grasp/grasps.json (and surface/), writes execute/.
    StageDef execute{"execute", false,
                     [](const StageContext& c) { return std::vector<fs::path>{c.run_dir / "grasp" / "grasps.json"}; },
                     [](const StageContext& c) { check_object_section(c, "execute"); }, nullptr};
#ifdef PONG_DRIVER_HAS_EXECUTE
    execute.check = [](const StageContext& c) { execute::check_execute_config(c.config->at("execute"), c.config_name); };
    execute.available = true;
    execute.run = run_execute;
#endif
    t.push_back(execute);
    return t;
  }();
  return table;
}

}  // namespace pong::tools
