// `pong capture ...`: plan, render (synthetic), plus check / info / undistort (io_commands.cpp).
// Each command parses options, calls the library and says what it wrote.
#include "capture/commands.h"

#include <cstdio>
#include <memory>
#include <sstream>

#include "capture/plan.h"
#include "capture/synthetic.h"
#include "datasets/core/error.h"
#include "datasets/core/text.h"
#include "datasets/object.h"

namespace pong::capture {
namespace {

// Options shared by `plan` and `render`, parsed into PlanOptions after CLI11 has run.
struct PlanArgs {
  int views = PlanOptions{}.views;
  double radius = 0;  // 0: default (plan) or automatic (render)
  std::string elevations = "10,30,50,70";
  std::string size = "256x256";
  double fov = PlanOptions{}.vertical_fov_deg;
  std::string target;
  bool sphere = false, top_view = false;
  double azimuth = 0;

  void add(CLI::App* c, bool radius_auto) {
    c->add_option("--views", views, "Number of viewpoints")->capture_default_str();
    c->add_option("--radius", radius,
                  radius_auto ? "Camera distance (m); default: fit the object to the image"
                              : "Camera distance from the target (m); default 0.30");
    c->add_option("--elevations", elevations, "Ring elevations in degrees, comma-separated")->capture_default_str();
    c->add_option("--size", size, "Image size WxH in pixels")->capture_default_str();
    c->add_option("--fov", fov, "Vertical field of view (degrees)")->capture_default_str();
    c->add_option("--target", target, radius_auto ? "Look-at point x,y,z (m); default: the object's centre"
                                                  : "Look-at point x,y,z (m); default 0,0,0.04");
    c->add_flag("--sphere", sphere, "Allow rings below the target (full sphere, no table)");
    c->add_flag("--top-view", top_view, "Add one view straight down");
    c->add_option("--azimuth", azimuth, "Azimuth of the first view (degrees)")->capture_default_str();
  }

  PlanOptions resolve() const {
    PlanOptions o;
    o.views = views;
    if (radius > 0) o.radius_m = radius;
    o.elevations_deg = parse_number_list(elevations, "--elevations");
    int w = 0, h = 0;
    char x = 0;
    std::stringstream ss(size);
    if (!(ss >> w >> x >> h) || x != 'x' || !ss.eof()) throw InputError("--size: expected WxH, got '" + size + "'");
    o.width = w;
    o.height = h;
    o.vertical_fov_deg = fov;
    if (!target.empty()) {
      const auto t = parse_number_list(target, "--target");
      if (t.size() != 3) throw InputError("--target: expected x,y,z");
      o.target = Eigen::Vector3d(t[0], t[1], t[2]);
    }
    o.hemisphere = !sphere;
    o.top_view = top_view;
    o.azimuth_offset_deg = azimuth;
    return o;
  }
};

void add_plan_command(CLI::App& group) {
  auto args = std::make_shared<PlanArgs>();
  auto out = std::make_shared<std::string>("plan.json");
  auto* c = group.add_subcommand("plan", "Plan wrist-camera viewpoints (rings on a hemisphere) and write a pose list");
  args->add(c, false);
  c->add_option("-o,--out", *out, "Output pose list (JSON)")->capture_default_str();
  c->callback([args, out] {
    const Plan plan = make_plan(args->resolve());
    write_plan(plan, *out);
    std::printf("wrote %s: %zu views at %.3f m around (%.3f, %.3f, %.3f), %dx%d px, fx %.1f px\n", out->c_str(),
                plan.views.size(), plan.options.radius_m, plan.options.target.x(), plan.options.target.y(),
                plan.options.target.z(), plan.intrinsics.width, plan.intrinsics.height, plan.intrinsics.fx);
  });
}

void add_render_command(CLI::App& group) {
  struct Args {
    PlanArgs plan;
    std::string object = "teacup", out, plan_file;
    int spp = 4, resolution = 0;
    bool no_shadows = false, no_table = false, no_depth = false, no_normals = false, quiet = false;
    double image_noise = 0, pose_rot = 0, pose_trans = 0, fill = SyntheticOptions{}.fill;
    bool depth_noise = false, exact_depth = false;
    DepthNoise dn;
    uint64_t seed = 0;
  };
  auto a = std::make_shared<Args>();
  auto* c = group.add_subcommand("render", "Render a synthetic capture of a dataset object (Embree ray tracer)");
  c->add_option("object", a->object, "Builtin object name or object folder (see `pong objects list`)")
      ->capture_default_str();
  c->add_option("-o,--out", a->out, "Output capture folder (replaced as a whole on success)")->required();
  c->add_option("--plan", a->plan_file, "Use the viewpoints of a plan file (from `pong capture plan`)");
  a->plan.add(c, true);
  c->add_option("--fill", a->fill, "With automatic radius: fraction of the image the object spans")
      ->capture_default_str();
  c->add_option("--spp", a->spp, "Colour samples per pixel (1 or 4)")->capture_default_str();
  c->add_flag("--no-shadows", a->no_shadows, "Disable key-light shadows");
  c->add_flag("--no-table", a->no_table, "No table plane (object floating in front of the background)");
  c->add_flag("--no-depth", a->no_depth, "Do not write depth maps");
  c->add_flag("--no-normals", a->no_normals, "Do not write normal maps");
  c->add_option("--image-noise", a->image_noise, "Gaussian image noise sigma (8-bit counts)")->capture_default_str();
  c->add_option("--pose-noise-rot", a->pose_rot, "Pose noise: rotation sigma per axis (degrees)")->capture_default_str();
  c->add_option("--pose-noise-trans", a->pose_trans, "Pose noise: translation sigma per axis (m)")->capture_default_str();
  // The sensor model is the default: a wrist camera's depth is a stereo camera's, and the fit's depth
  // supervision (`pong reconstruct fit --depth-weight auto`) must not train on the renderer's exact depth.
  auto* exact = c->add_flag("--exact-depth", a->exact_depth,
                            "depth_file_path is the renderer's exact depth (no sensor model; the default before session 13)");
  c->add_flag("--depth-noise", a->depth_noise,
              "Simulate a stereo depth camera (the default): depth_file_path -> sensor_depth/ (noisy, invalid at "
              "edges), the exact maps kept as pong_true_depth_file_path")
      ->excludes(exact);
  c->add_option("--depth-noise-sigma", a->dn.sigma_ref_m, "Depth noise sigma at --depth-noise-ref (m; grows with depth^2)")
      ->capture_default_str();
  c->add_option("--depth-noise-ref", a->dn.ref_depth_m, "Depth at which the sigma applies (m)")->capture_default_str();
  c->add_option("--depth-edge-px", a->dn.edge_px, "Invalid pixels within this many pixels of a depth discontinuity")
      ->capture_default_str();
  c->add_option("--depth-jump", a->dn.jump_m, "A depth step larger than this is a discontinuity (m)")->capture_default_str();
  c->add_option("--depth-dropout", a->dn.dropout, "Fraction of valid depth pixels randomly invalid")->capture_default_str();
  c->add_option("--seed", a->seed, "Seed for image, pose and depth noise")->capture_default_str();
  c->add_option("--resolution", a->resolution, "Builtin objects: grid cells along the longest side (0 = default)");
  c->add_flag("-q,--quiet", a->quiet, "No progress output");
  c->callback([a] {
    datasets::BuiltinOptions bo;
    bo.resolution = a->resolution;
    const datasets::Object object = datasets::resolve_object(a->object, bo);
    SyntheticOptions o;
    if (!a->plan_file.empty()) {
      // A plan file fixes the viewpoints exactly: no automatic target or radius.
      const Plan p = read_plan(a->plan_file);
      o.plan = p.options;
      o.auto_target = o.auto_radius = false;
    } else {
      o.plan = a->plan.resolve();
      o.auto_target = a->plan.target.empty();
      o.auto_radius = !(a->plan.radius > 0);
    }
    o.fill = a->fill;
    o.render.samples_per_pixel = a->spp;
    o.render.shadows = !a->no_shadows;
    o.render.table = !a->no_table;
    o.render.image_noise_sigma = a->image_noise;
    o.pose_noise_rot_deg = a->pose_rot;
    o.pose_noise_trans_m = a->pose_trans;
    o.write_depth = !a->no_depth;
    o.write_normals = !a->no_normals;
    o.depth_noise = a->dn;
    if (a->depth_noise && a->no_depth) throw InputError("--depth-noise: needs depth maps (not with --no-depth)");
    o.depth_noise.enabled = !a->exact_depth && !a->no_depth;
    o.seed = a->seed;
    o.quiet = a->quiet;
    const SyntheticSummary s = render_synthetic_capture(object, o, a->out);
    std::printf("wrote %s: %d views of '%s' (%lld triangles), render %.2f s, write %.2f s\n", s.folder.c_str(), s.views,
                object.name.c_str(), static_cast<long long>(object.mesh.num_faces()), s.render_seconds,
                s.write_seconds);
  });
}

}  // namespace

void add_commands(CLI::App& app) {
  auto* group = app.add_subcommand("capture", "Wrist-camera captures: plan, render, check, info, undistort");
  group->require_subcommand(1);
  add_plan_command(*group);
  add_render_command(*group);
  add_io_commands(*group);
}

}  // namespace pong::capture
