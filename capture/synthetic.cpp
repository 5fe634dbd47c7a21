#include "capture/synthetic.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

#include "capture/image.h"
#include "capture/transforms.h"
#include "datasets/core/error.h"
#include "datasets/core/files.h"
#include "datasets/core/progress.h"
#include "datasets/core/random.h"

namespace pong::capture {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Depth in metres -> 16-bit counts of `unit` metres (0 = no data; clamped below 65535).
ImageU16 depth_to_u16(const ImageF& depth, double unit) {
  ImageU16 out(depth.width, depth.height, 1);
  for (size_t i = 0; i < depth.data.size(); ++i) {
    const double counts = std::round(depth.data[i] / unit);
    out.data[i] = depth.data[i] > 0 ? static_cast<uint16_t>(std::clamp(counts, 1.0, 65535.0)) : 0;
  }
  return out;
}

ImageU8 normals_to_rgb(const ImageF& normal) {
  ImageU8 out(normal.width, normal.height, 3);
  for (size_t i = 0; i < normal.data.size(); ++i)
    out.data[i] = static_cast<uint8_t>(std::lround(std::clamp((normal.data[i] + 1.0f) * 0.5f, 0.0f, 1.0f) * 255));
  return out;
}

Eigen::Matrix4d perturb_pose(const Eigen::Matrix4d& c2w, double rot_sigma_rad, double trans_sigma_m, Rng& rng) {
  const Eigen::Vector3d w(rng.normal() * rot_sigma_rad, rng.normal() * rot_sigma_rad, rng.normal() * rot_sigma_rad);
  const Eigen::Vector3d t(rng.normal() * trans_sigma_m, rng.normal() * trans_sigma_m, rng.normal() * trans_sigma_m);
  Eigen::Matrix4d out = c2w;
  if (w.norm() > 0) out.block<3, 3>(0, 0) = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix() * c2w.block<3, 3>(0, 0);
  out.block<3, 1>(0, 3) += t;
  return out;
}

Json options_json(const SyntheticOptions& o, const Plan& plan) {
  const auto& r = o.render;
  Json j = {{"views", o.plan.views},
          {"elevations_deg", o.plan.elevations_deg},
          {"radius_m", plan.options.radius_m},
          {"target", to_json_vector(plan.options.target)},
          {"image_size", {o.plan.width, o.plan.height}},
          {"vertical_fov_deg", o.plan.vertical_fov_deg},
          {"samples_per_pixel", r.samples_per_pixel},
          {"shadows", r.shadows},
          {"table", r.table},
          {"image_noise_sigma", r.image_noise_sigma},
          {"pose_noise_rot_deg", o.pose_noise_rot_deg},
          {"pose_noise_trans_m", o.pose_noise_trans_m},
          {"seed", o.seed}};
  const DepthNoise& d = o.depth_noise;
  if (d.enabled)  // only then: captures without depth noise keep their synthetic.json unchanged
    j["depth_noise"] = {{"sigma_ref_m", d.sigma_ref_m}, {"ref_depth_m", d.ref_depth_m}, {"edge_px", d.edge_px},
                        {"jump_m", d.jump_m},           {"dropout", d.dropout}};
  return j;
}

}  // namespace

void DepthNoise::check() const {
  auto fail = [](const std::string& m) { throw InputError("synthetic: depth_noise: " + m); };
  if (!(sigma_ref_m >= 0) || !std::isfinite(sigma_ref_m)) fail("sigma_m must be finite and >= 0");
  if (!(ref_depth_m > 0) || !std::isfinite(ref_depth_m)) fail("ref_m must be positive");
  if (edge_px < 0 || edge_px > 16) fail("edge_px must be 0..16, got " + std::to_string(edge_px));
  if (!(jump_m > 0) || !std::isfinite(jump_m)) fail("jump_m must be positive");
  if (!(dropout >= 0 && dropout < 1)) fail("dropout must be in [0, 1)");
}

ImageF noisy_depth(const ImageF& exact, const DepthNoise& n, uint64_t seed, int view) {
  const int W = exact.width, H = exact.height;
  ImageF out = exact;
  const uint64_t base = mix64(seed ^ 0x4445505448ULL) + uint64_t(view) * 0x9e3779b97f4a7c15ULL;  // "DEPTH"
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const size_t i = size_t(y) * W + x;
      const float z = exact.data[i];
      if (!(z > 0)) continue;
      bool edge = false;
      for (int dy = -n.edge_px; dy <= n.edge_px && !edge; ++dy)
        for (int dx = -n.edge_px; dx <= n.edge_px && !edge; ++dx) {
          const int u = x + dx, v = y + dy;
          if (u < 0 || v < 0 || u >= W || v >= H) continue;
          const float zn = exact.data[size_t(v) * W + u];
          edge = !(zn > 0) || std::abs(zn - z) > n.jump_m;
        }
      const uint64_t key = mix64(base + i);
      if (edge || uniform_from_key(key ^ 0x44524f50ULL) < n.dropout) {  // "DROP"
        out.data[i] = 0;
        continue;
      }
      const double r = z / n.ref_depth_m;
      // Kept positive (a valid pixel stays valid); the clamp never binds at realistic sigmas.
      out.data[i] = float(std::max(1e-4, z + n.sigma_ref_m * r * r * normal_from_key(key)));
    }
  return out;
}

void SyntheticOptions::check() const {
  plan.check();
  render.check();
  if (!(fill > 0.05 && fill <= 1.0)) throw InputError("synthetic: fill: must be in (0.05, 1]");
  if (!(pose_noise_rot_deg >= 0) || !(pose_noise_trans_m >= 0))
    throw InputError("synthetic: pose noise must be >= 0");
  depth_noise.check();
  if (depth_noise.enabled && !write_depth) throw InputError("synthetic: depth_noise: needs depth maps (depth is off; set depth_noise false too)");
}

SyntheticOptions synthetic_options_from_json(const JsonReader& r, const SyntheticOptions& defaults,
                                             const std::vector<std::string>& allowed) {
  static const std::vector<std::string> known = {"views", "size", "elevations_deg", "fov_deg", "fill", "spp",
                                                 "table", "shadows", "image_noise", "pose_noise_rot_deg",
                                                 "pose_noise_trans_m", "top_view", "depth", "normals",
                                                 "depth_noise", "depth_noise_sigma_m", "depth_noise_ref_m",
                                                 "depth_noise_edge_px", "depth_noise_jump_m", "depth_noise_dropout"};
  for (const auto& k : r.keys())
    if (std::find(known.begin(), known.end(), k) == known.end() &&
        std::find(allowed.begin(), allowed.end(), k) == allowed.end())
      r.fail("unknown field '" + k + "'");
  SyntheticOptions o = defaults;
  if (r.has("views")) o.plan.views = static_cast<int>(r.at("views").integer());
  if (r.has("size")) {
    const auto s = r.at("size").vector(2);
    o.plan.width = static_cast<int>(s[0]);
    o.plan.height = static_cast<int>(s[1]);
  }
  if (r.has("elevations_deg")) {
    const auto e = r.at("elevations_deg").vector();
    o.plan.elevations_deg.assign(e.data(), e.data() + e.size());
  }
  o.plan.vertical_fov_deg = r.number_or("fov_deg", o.plan.vertical_fov_deg);
  if (r.has("top_view")) o.plan.top_view = r.at("top_view").boolean();
  o.fill = r.number_or("fill", o.fill);
  if (r.has("spp")) o.render.samples_per_pixel = static_cast<int>(r.at("spp").integer());
  if (r.has("table")) o.render.table = r.at("table").boolean();
  if (r.has("shadows")) o.render.shadows = r.at("shadows").boolean();
  if (r.has("depth")) o.write_depth = r.at("depth").boolean();
  if (r.has("normals")) o.write_normals = r.at("normals").boolean();
  o.render.image_noise_sigma = r.number_or("image_noise", o.render.image_noise_sigma);
  o.pose_noise_rot_deg = r.number_or("pose_noise_rot_deg", o.pose_noise_rot_deg);
  o.pose_noise_trans_m = r.number_or("pose_noise_trans_m", o.pose_noise_trans_m);
  if (r.has("depth_noise")) o.depth_noise.enabled = r.at("depth_noise").boolean();
  o.depth_noise.sigma_ref_m = r.number_or("depth_noise_sigma_m", o.depth_noise.sigma_ref_m);
  o.depth_noise.ref_depth_m = r.number_or("depth_noise_ref_m", o.depth_noise.ref_depth_m);
  if (r.has("depth_noise_edge_px")) o.depth_noise.edge_px = static_cast<int>(r.at("depth_noise_edge_px").integer());
  o.depth_noise.jump_m = r.number_or("depth_noise_jump_m", o.depth_noise.jump_m);
  o.depth_noise.dropout = r.number_or("depth_noise_dropout", o.depth_noise.dropout);
  try {
    o.check();
  } catch (const InputError& e) {
    r.fail(e.what());
  }
  return o;
}

Plan synthetic_plan(const datasets::Object& object, const SyntheticOptions& options) {
  options.check();
  if (object.mesh.num_faces() == 0) throw InputError("synthetic: object '" + object.name + "' has no triangles");
  PlanOptions p = options.plan;
  const Eigen::Vector3d lo = object.mesh.bbox_min(), hi = object.mesh.bbox_max();
  if (options.auto_target) p.target = 0.5 * (lo + hi);
  if (options.auto_radius || !(p.radius_m > 0)) {
    // The bounding sphere about the target must fit: use the farthest box corner.
    double r = 0;
    for (int i = 0; i < 8; ++i) {
      const Eigen::Vector3d c((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(), (i & 4) ? hi.z() : lo.z());
      r = std::max(r, (c - p.target).norm());
    }
    p.radius_m = fit_radius(r, p, options.fill);
  }
  return make_plan(p);
}

SyntheticSummary render_synthetic_capture(const datasets::Object& object, const SyntheticOptions& options,
                                          const fs::path& out_folder) {
  const Plan plan = synthetic_plan(object, options);
  RenderOptions ropt = options.render;
  ropt.seed = mix64(options.seed ^ 0x52454e444552ULL);  // "RENDER": image noise stream
  Renderer renderer(object.mesh, ropt);
  Rng pose_rng(mix64(options.seed ^ 0x504f5345ULL));  // "POSE": pose noise stream

  StagingDir staging(out_folder);
  const fs::path root = staging.path();
  Capture cap;
  cap.root = out_folder;
  cap.layout = "nerfstudio";
  cap.metres_per_unit = 1.0;
  cap.depth_unit_scale = 1e-4;
  const Eigen::Vector3d lo = object.mesh.bbox_min(), hi = object.mesh.bbox_max();
  const Eigen::Vector3d pad = 0.15 * (hi - lo) + Eigen::Vector3d::Constant(0.005);
  cap.workspace = Eigen::AlignedBox3d(lo - pad, hi + pad);
  const bool pose_noise = options.pose_noise_rot_deg > 0 || options.pose_noise_trans_m > 0;

  SyntheticSummary summary;
  summary.folder = out_folder;
  summary.workspace = *cap.workspace;
  Progress progress("capture", "render view", static_cast<long>(plan.views.size()), options.quiet);
  Json true_poses = Json::array();
  double render_s = 0, write_s = 0;
  for (size_t i = 0; i < plan.views.size(); ++i) {
    const PlannedView& v = plan.views[i];
    const auto t0 = std::chrono::steady_clock::now();
    const RenderedView view = renderer.render(plan.intrinsics, v.c2w_gl, static_cast<int>(i));
    const auto t1 = std::chrono::steady_clock::now();
    Frame f;
    f.file_path = "images/" + v.name + ".png";
    f.image_path = out_folder / f.file_path;
    f.intrinsics = plan.intrinsics;
    f.c2w_gl = pose_noise ? perturb_pose(v.c2w_gl, options.pose_noise_rot_deg * kDeg, options.pose_noise_trans_m,
                                         pose_rng)
                          : v.c2w_gl;
    write_image_atomic(root / f.file_path, view.rgb);
    if (options.write_masks) {
      f.mask_path = out_folder / "masks" / (v.name + ".png");
      write_image_atomic(root / "masks" / (v.name + ".png"), view.mask);
    }
    if (options.write_depth) {
      f.depth_path = out_folder / "depth" / (v.name + ".png");
      write_image_atomic(root / "depth" / (v.name + ".png"), depth_to_u16(view.depth, cap.depth_unit_scale));
      if (options.depth_noise.enabled) {
        // depth_file_path is what a real capture's depth camera gives: the noisy map; the exact one
        // stays for evaluation only.
        f.true_depth_path = f.depth_path;
        f.depth_path = out_folder / "sensor_depth" / (v.name + ".png");
        write_image_atomic(root / "sensor_depth" / (v.name + ".png"),
                           depth_to_u16(noisy_depth(view.depth, options.depth_noise, options.seed, int(i)),
                                        cap.depth_unit_scale));
      }
    }
    if (options.write_normals) {
      f.normal_path = out_folder / "normals" / (v.name + ".png");
      write_image_atomic(root / "normals" / (v.name + ".png"), normals_to_rgb(view.normal));
    }
    if (pose_noise) true_poses.push_back({{"file_path", f.file_path}, {"transform_matrix", to_json(v.c2w_gl)}});
    cap.frames.push_back(std::move(f));
    const auto t2 = std::chrono::steady_clock::now();
    render_s += std::chrono::duration<double>(t1 - t0).count();
    write_s += std::chrono::duration<double>(t2 - t1).count();
    progress.update(static_cast<long>(i + 1));
  }
  // The JSON refers to files by paths relative to the final folder; write it into the staging one.
  write_capture(cap, root / "transforms.json");
  write_plan(plan, root / "plan.json");
  Json meta = {{"format", "pong-synthetic-capture"},
               {"version", 1},
               {"object", {{"name", object.name}, {"provenance", object.provenance}, {"mass_kg", object.mass_kg}}},
               {"options", options_json(options, plan)},
               {"render_seconds", render_s},
               {"write_seconds", write_s}};
  if (pose_noise) meta["true_poses"] = std::move(true_poses);
  write_json_atomic(root / "synthetic.json", meta);
  staging.commit();
  summary.views = static_cast<int>(plan.views.size());
  summary.render_seconds = render_s;
  summary.write_seconds = write_s;
  return summary;
}

}  // namespace pong::capture
