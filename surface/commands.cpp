// `pong surface ...`: thin layer over extract.h, concavity_decomposition.h, convex_decomposition.h and implicit_surface.h.
// Errors derived from pong::Error reach tools/pong_main.cpp (one line, exit code per kind).
#include "surface/commands.h"

#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "datasets/core/error.h"
#include "datasets/core/files.h"
#include "datasets/core/text.h"
#include "datasets/mesh_check.h"
#include "datasets/mesh_io.h"
#include "datasets/object.h"
#include "surface/concavity_decomposition.h"
#include "surface/convex_decomposition.h"
#include "surface/curvature_sigma.h"
#include "surface/mesh_compare.h"
#include "surface/extract.h"
#include "surface/view_visibility.h"

namespace pong::surface {
namespace {

struct SigmaArgs {
  std::string model = "shifted_log";
  SigmaOptions o;
  void add(CLI::App* c) {
    c->add_option("--sigma-model", model, "eq. 12 variant: shifted_log (sigma^2 = log(1 + K|kappa|) + sigma0^2) or paper_log")
        ->capture_default_str();
    c->add_option("--k-curv", o.k_curv_m, "K_curv (m)")->capture_default_str();
    c->add_option("--sigma0", o.sigma0, "prior sigma at zero curvature (shifted_log)")->capture_default_str();
    c->add_option("--epsilon", o.epsilon, "the paper's epsilon (paper_log)")->capture_default_str();
  }
  SigmaOptions get() {
    SigmaOptions s = o;
    s.model = parse_sigma_model(model);
    s.validate();
    return s;
  }
};

double parse_level(const std::string& text) {
  if (text == "auto") return NAN;
  try {
    size_t used = 0;
    const double v = std::stod(text, &used);
    if (used != text.size() || !std::isfinite(v)) throw std::invalid_argument(text);
    return v;
  } catch (const std::exception&) {
    throw InputError("--level: '" + text + "' is neither 'auto' nor a number");
  }
}

void add_extract(CLI::App& group) {
  struct Args {
    std::string input, out, level = "auto", capture, field = density_field_name(ExtractOptions{}.field);
    double smoothing = -1, spacing = 0;
    int64_t faces = 0;
    int void_radius = ExtractOptions{}.void_radius_voxels;
    CavityFillOptions cavity = ExtractOptions{}.cavity_fill;
    std::string cavity_fill = ExtractOptions{}.cavity_fill.enabled ? "on" : "off";
    bool no_capture = false;
    SigmaArgs sigma;
    MeshSmoothingOptions smooth = ExtractOptions{}.mesh_smoothing;
    std::string smooth_method = mesh_smoothing_name(ExtractOptions{}.mesh_smoothing.method);
    std::string support = ExtractOptions{}.support_from_capture ? "capture" : "none";
    double support_fill = ExtractOptions{}.support_fill_voxels;
    std::string unseen_fill = ExtractOptions{}.unseen_fill.enabled ? "on" : "off";
    UnseenFillOptions unseen = ExtractOptions{}.unseen_fill;
  };
  auto a = std::make_shared<Args>();
  auto* c = group.add_subcommand(
      "extract",
      "Implicit surface, level, mesh and curvature of a density grid folder or an object (builtin name or folder); "
      "writes <out>/surface.json, mesh.ply, curvature.ply");
  c->add_option("input", a->input, "grid folder (grid.json) or object")->required();
  c->add_option("--out", a->out, "output folder (e.g. runs/x/surface)")->required();
  c->add_option("--level", a->level, "density level, or auto (silhouettes when a capture with masks is found, else "
                                     "the largest mean density gradient)")->capture_default_str();
  c->add_option("--smoothing", a->smoothing, "Gaussian smoothing of the density (m); -1 = 1.5 voxels")->capture_default_str();
  c->add_option("--field", a->field, "grids: level set of the raw (pre-activation) density, the field the reconstruct "
                                     "renderer interpolates, or of the activated density at the grid points")
      ->check(CLI::IsMember({"raw", "activated"}))->capture_default_str();
  c->add_option("--void-radius", a->void_radius, "grids: fill the density's enclosed voids (the unobserved inside of a "
                                               "fit) with a ball of this many voxels; -1 = no filling")
      ->check(CLI::Range(-1, 64))->capture_default_str();
  c->add_option("--cavity-fill", a->cavity_fill, "grids: fill cavities the fit's level set encloses once the support "
                                                  "plane closes it from below (inner sheets behind the unseen bottom; "
                                                  "enclosed_voids.h); --cavity-guide / --cavity-opening also close holes "
                                                  "a few voxels wide")
      ->check(CLI::IsMember({"on", "off"}))->capture_default_str();
  c->add_option("--cavity-guide", a->cavity.guide_sigma_voxels,
                "grids: cavity filling: total Gaussian std (voxels) of the copy that decides the inside; at or below "
                "the density's own smoothing (default 0): the density itself")
      ->capture_default_str();
  c->add_option("--cavity-opening", a->cavity.guide_opening_voxels,
                "grids: cavity filling: open the smoother copy's empty space by a cube of side 2R + 1 first "
                "(closes holes narrower than that); 0 = no opening")
      ->capture_default_str();
  c->add_option("--cavity-margin", a->cavity.margin_voxels,
                "grids: cavity filling keeps empty points within this many voxels of the smoother copy's outside "
                "(real edges, grooves, the holes' mouths)")
      ->capture_default_str();
  c->add_option("--cavity-table-margin", a->cavity.table_margin_voxels,
                "grids: cavity filling: voxels above the support plane that do not connect to the outside")
      ->capture_default_str();
  c->add_option("--faces", a->faces, "simplify the mesh to about N triangles (0 = no simplification)")->capture_default_str();
  c->add_option("--capture", a->capture, "capture for silhouette level selection (default: <grid>/../capture)");
  c->add_flag("--no-capture", a->no_capture, "never use silhouettes");
  c->add_option("--sdf-spacing", a->spacing, "objects: SDF grid spacing (m; 0 = diagonal / 160)");
  c->add_option("--smooth", a->smooth_method, "grids: denoising of the mesh (mesh_smoothing.h): none, windowed_sinc "
                                              "(VTK, Taubin), cgal_shape, cgal_angle_area, bilateral_normal (Zheng 2011)")
      ->capture_default_str();
  c->add_option("--smooth-iterations", a->smooth.iterations, "sinc polynomial degree / CGAL iterations / bilateral vertex updates")
      ->capture_default_str();
  c->add_option("--smooth-passband", a->smooth.passband, "windowed_sinc pass band in (0, 2); lower = smoother")->capture_default_str();
  c->add_option("--smooth-feature-edges", a->smooth.feature_edges, "windowed_sinc: smooth sharp edges only along themselves")
      ->capture_default_str();
  c->add_option("--smooth-feature-angle", a->smooth.feature_angle_deg, "windowed_sinc: dihedral angle of a sharp edge (deg)")
      ->capture_default_str();
  c->add_option("--smooth-time-step", a->smooth.time_step, "cgal_shape: flow time per iteration")->capture_default_str();
  c->add_option("--smooth-normal-iterations", a->smooth.normal_iterations, "bilateral_normal: normal filtering passes")
      ->capture_default_str();
  c->add_option("--smooth-radius", a->smooth.radius_m, "bilateral_normal: neighbourhood radius (m); 0 = 2 mean edge lengths")
      ->capture_default_str();
  c->add_option("--smooth-sigma-r", a->smooth.sigma_r, "bilateral_normal: normal-difference width (smaller keeps sharper edges)")
      ->capture_default_str();
  c->add_option("--support-plane", a->support, "grids: cut the solid below the table plane (support_plane.h): capture "
                                              "(the table a synthetic capture records, if any), none, or a height z (m)")
      ->capture_default_str();
  c->add_option("--support-fill", a->support_fill,
                "grids, with a support plane: fill the unseen gap under the solid down to the table in the columns "
                "where the solid starts within this many voxels above it (support_plane.h); 0 = off")
      ->capture_default_str();
  c->add_option("--unseen-fill", a->unseen_fill,
                "grids, with a capture: fill the empty points no view can have seen, behind the first surface "
                "in every view whose image holds them (unseen_space.h)")
      ->check(CLI::IsMember({"on", "off"}))->capture_default_str();
  auto* stride = c->add_option("--unseen-depth-stride", a->unseen.depth_stride, "unseen fill: first-hit depth at every N-th pixel")
                     ->check(CLI::PositiveNumber)->capture_default_str();
  a->sigma.add(c);
  c->callback([a, stride] {
    if (stride->count() > 0 && a->unseen_fill == "off")
      throw InputError("--unseen-depth-stride: has no effect with --unseen-fill off (drop one of them)");
    ExtractOptions o;
    o.unseen_fill = a->unseen;
    o.unseen_fill.enabled = a->unseen_fill == "on";
    o.support_from_capture = a->support == "capture";
    if (a->support != "capture" && a->support != "none") {
      size_t used = 0;
      double z = NAN;
      try {
        z = std::stod(a->support, &used);
      } catch (const std::exception&) {
      }
      if (used != a->support.size() || !std::isfinite(z))
        throw InputError("--support-plane: expected capture, none or a height in m, got '" + a->support + "'");
      o.support_z_m = z;
    }
    if (!(a->support_fill >= 0) || !std::isfinite(a->support_fill))
      throw InputError("--support-fill: expected a number of voxels >= 0");
    o.support_fill_voxels = a->support_fill;
    o.mesh_smoothing = a->smooth;
    o.mesh_smoothing.method = parse_mesh_smoothing(a->smooth_method);
    const double l = parse_level(a->level);
    if (!std::isnan(l)) o.level = l;
    o.smoothing_m = a->smoothing;
    o.field = parse_density_field(a->field);
    o.void_radius_voxels = a->void_radius;
    o.cavity_fill = a->cavity;
    o.cavity_fill.enabled = a->cavity_fill == "on";
    try {
      o.cavity_fill.validate();
    } catch (const InputError& e) {
      throw InputError(std::string("--cavity-guide / --cavity-opening / --cavity-margin / --cavity-table-margin: ") + e.what());
    }
    o.target_faces = a->faces;
    o.capture = a->capture;
    o.use_capture = !a->no_capture;
    o.object_spacing_m = a->spacing;
    o.sigma = a->sigma.get();
    const ExtractResult r = extract_surface(a->input, a->out, o);
    const Json& s = r.summary;
    std::printf("surface: %s\n", s["description"].get<std::string>().c_str());
    std::printf("level: %.6g (%s) - %s\n", s["level"]["value"].get<double>(), s["level"]["method"].get<std::string>().c_str(),
                s["level"]["reason"].get<std::string>().c_str());
    std::printf("mesh: %lld triangles, %lld vertices, watertight %s, %.2f s in all -> %s\n",
                static_cast<long long>(s["mesh"]["faces"].get<int64_t>()), static_cast<long long>(s["mesh"]["vertices"].get<int64_t>()),
                s["mesh"]["watertight"].get<bool>() ? "yes" : "no", s["seconds"].get<double>(), a->out.c_str());
  });
}

// --retry-voxels: a comma list of voxel counts, or "none".
std::vector<int> parse_retry_voxels(const std::string& text) {
  if (text == "none") return {};
  std::vector<int> v = parse_int_list(text, "--retry-voxels");
  for (int x : v)
    if (x < 8) throw InputError("--retry-voxels: must be at least 8 (got " + std::to_string(x) + ")");
  return v;
}

void add_decompose(CLI::App& group) {
  struct Args {
    std::string mesh, out, method = "ours";
    int pieces = 16, hull_vertices = 64, voxels = ConcavityOptions{}.voxels;
    int64_t proxy_faces = ConcavityOptions{}.proxy_faces;
    double concavity = 0.2;
    std::string retry_voxels = join_ints(ConcavityOptions{}.retry_voxels);
  };
  auto a = std::make_shared<Args>();
  auto* c = group.add_subcommand("decompose",
                                 "Approximate convex decomposition of a closed mesh (ours: concavity-driven cuts, or "
                                 "the HACD baseline); writes <out>/hull_XX.obj and .stl and decomposition.json with "
                                 "excess volume, coverage, time");
  c->add_option("mesh", a->mesh, "closed mesh file (PLY, OBJ, STL, ...) or a surface folder (its mesh.ply)")->required();
  c->add_option("--out", a->out, "output folder (e.g. runs/x/surface/hulls)")->required();
  c->add_option("--method", a->method, "ours (concavity_decomposition.h) or hacd (Mamou's HACD, libbullet-extras)")
      ->check(CLI::IsMember({"ours", "hacd"}))->capture_default_str();
  c->add_option("--pieces", a->pieces, "at most N convex pieces")->capture_default_str();
  c->add_option("--voxels", a->voxels, "ours: voxels along the longest side")->capture_default_str();
  c->add_option("--proxy-faces", a->proxy_faces,
                "ours: a mesh with more triangles has its hulls judged on an edge-collapsed copy of about this many "
                "(faster; the pieces still cover the mesh itself); 0 = judge on the mesh")
      ->capture_default_str();
  c->add_option("--retry-voxels", a->retry_voxels,
                "ours: while a piece lies more than 2% of the diagonal outside the mesh, decompose again at these "
                "voxel counts in turn (comma list; keeps the lowest outside); none = no retry")
      ->capture_default_str();
  c->add_option("--hull-vertices", a->hull_vertices, "hacd: at most this many vertices per piece")->capture_default_str();
  c->add_option("--concavity", a->concavity, "hacd: concavity threshold (fraction of the diagonal)")->capture_default_str();
  c->callback([a] {
    if (a->pieces < 1) throw InputError("--pieces: must be at least 1 (got " + std::to_string(a->pieces) + ")");
    if (a->proxy_faces < 0) throw InputError("--proxy-faces: must be >= 0 (got " + std::to_string(a->proxy_faces) + ")");
    const std::vector<int> retry_voxels = parse_retry_voxels(a->retry_voxels);
    fs::path mp = a->mesh;
    if (fs::is_directory(mp)) mp /= "mesh.ply";
    require_file(mp, "mesh");
    const TriangleMesh mesh = datasets::read_mesh(mp);
    datasets::require_watertight(mesh, mp.string());
    double secs = 0;
    std::vector<ConvexPiece> pieces;
    Json options;
    if (a->method == "hacd") {
      DecompositionOptions o;
      o.max_pieces = a->pieces;
      o.max_hull_vertices = a->hull_vertices;
      o.hacd_concavity = a->concavity;
      pieces = decompose_hacd(mesh, o, &secs);
      options = {{"max_pieces", o.max_pieces}, {"max_hull_vertices", o.max_hull_vertices}, {"concavity", o.hacd_concavity}};
    } else {
      ConcavityOptions o;
      o.max_pieces = a->pieces;
      o.voxels = a->voxels;
      o.proxy_faces = a->proxy_faces;
      o.retry_voxels = retry_voxels;
      ConcavityStats st;
      pieces = decompose_concavity(mesh, o, &secs, &st);
      options = {{"max_pieces", o.max_pieces},         {"voxels", o.voxels},
                 {"concavity", o.concavity},           {"merge_concavity", o.merge_concavity},
                 {"volume_weight", o.volume_weight},   {"candidates_per_axis", o.candidates_per_axis},
                 {"proxy_faces", o.proxy_faces},       {"retry_voxels", o.retry_voxels},
                 {"stats", st.to_json()}};
    }
    DecompositionMetrics m = decomposition_metrics(mesh, pieces);
    m.seconds = secs;
    Json j = m.to_json();
    j["method"] = a->method;
    j["input"] = fs::absolute(mp).string();
    j["input_triangles"] = mesh.num_faces();
    j["options"] = options;
    Json files = Json::array();
    StagingDir stage(a->out);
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
    std::printf("%s: %zu pieces in %.2f s: excess volume %.2f%%, missing %.2f%%, mesh surface uncovered up to %.3f%% of "
                "the diagonal, piece surface outside up to %.3f%% -> %s\n",
                a->method.c_str(), pieces.size(), secs, 100 * m.excess_volume, 100 * m.missing_volume, m.uncovered_pct,
                m.outside_pct, a->out.c_str());
  });
}

void add_query(CLI::App& group) {
  struct Args {
    std::string surface, level = "auto";
    std::vector<double> x;
    SigmaArgs sigma;
  };
  auto a = std::make_shared<Args>();
  auto* c = group.add_subcommand("query", "Value, gradient, Hessian, normal, curvatures and eq. 12 sigmas at a point (JSON)");
  c->add_option("surface", a->surface, "surface folder, grid folder or object")->required();
  c->add_option("xyz", a->x, "point (m, object frame)")->required()->expected(3);
  c->add_option("--level", a->level, "for a grid folder: density level or auto")->capture_default_str();
  a->sigma.add(c);
  c->callback([a] {
    ExtractOptions o;
    const double l = parse_level(a->level);
    if (!std::isnan(l)) o.level = l;
    const SigmaOptions so = a->sigma.get();
    Json summary;
    const auto s = load_surface(a->surface, o, &summary);
    const Eigen::Vector3d x(a->x[0], a->x[1], a->x[2]);
    const SurfacePoint p = s->point(x);
    const ContactUncertainty u = contact_uncertainty(p.curvature, so);
    Json j;
    j["x"] = to_json_vector(x);
    j["value"] = p.value;
    j["gradient"] = to_json_vector(p.gradient);
    j["hessian"] = to_json(p.hessian);
    j["normal"] = to_json_vector(p.normal());
    j["kappa1"] = p.curvature.kappa1;
    j["kappa2"] = p.curvature.kappa2;
    j["dir1"] = to_json_vector(p.curvature.dir1);
    j["dir2"] = to_json_vector(p.curvature.dir2);
    j["t1"] = to_json_vector(p.curvature.t1);
    j["t2"] = to_json_vector(p.curvature.t2);
    j["umbilic"] = p.curvature.umbilic;
    j["sigma1"] = u.sigma1;
    j["sigma2"] = u.sigma2;
    j["sigma_model"] = sigma_model_name(so.model);
    j["level"] = summary["level"]["value"];
    j["surface"] = summary["description"];
    std::printf("%s\n", j.dump(2).c_str());
  });
}

void add_compare(CLI::App& group) {
  struct Args {
    std::string mesh, reference, out, capture;
    MeshCompareOptions o;
    VisibilityOptions v;
  };
  auto a = std::make_shared<Args>();
  auto* c = group.add_subcommand("compare",
                                 "Accuracy of a mesh against ground truth: Chamfer distance (also as % of the "
                                 "reference's bounding-box diagonal), Hausdorff, normal error, F-scores (mesh_compare.h)");
  c->add_option("mesh", a->mesh, "the mesh to score (PLY, OBJ, STL, ...) or a surface folder (its mesh.ply)")->required();
  c->add_option("--reference", a->reference, "ground truth: a builtin object name, an object folder or a mesh file")
      ->required();
  c->add_option("--samples", a->o.samples, "points sampled on each mesh")->capture_default_str();
  c->add_option("--f-thresholds", a->o.f_thresholds_m, "F-score distance thresholds (m)")->capture_default_str();
  c->add_option("--seed", a->o.seed, "sampling seed")->capture_default_str();
  c->add_option("--out", a->out, "write the figures here (JSON); printed either way");
  c->add_option("--capture", a->capture,
                "also split the figures into the reference surface this capture's views see and the rest "
                "(\"seen\" / \"unseen\"; view_visibility.h); the reference must be in the capture's frame, in metres");
  auto* seen_views = c->add_option("--seen-views", a->v.min_views, "with --capture: views a reference point needs to count as seen")
                         ->capture_default_str();
  auto* seen_tol = c->add_option("--seen-tolerance", a->v.tolerance_m, "with --capture: depth tolerance (m) on top of 2 pixel footprints")
                       ->capture_default_str();
  c->callback([a, seen_views, seen_tol] {
    if (a->capture.empty() && (seen_views->count() > 0 || seen_tol->count() > 0))
      throw InputError(std::string(seen_views->count() > 0 ? "--seen-views" : "--seen-tolerance") +
                       ": needs --capture (the views that see the reference)");
    a->v.validate();
    fs::path mp = a->mesh;
    if (fs::is_directory(mp)) mp /= "mesh.ply";
    require_file(mp, "mesh");
    const TriangleMesh mesh = datasets::read_mesh(mp);
    const fs::path rp = a->reference;
    const bool ref_is_file = fs::is_regular_file(rp);
    const TriangleMesh reference = ref_is_file ? datasets::read_mesh(rp) : datasets::resolve_object(a->reference).mesh;
    std::optional<ViewVisibility> visibility;
    MeshCompareOptions o = a->o;  // local: its predicate refers to the local visibility
    if (!a->capture.empty()) {
      visibility.emplace(capture_visibility(reference, a->capture, a->v));
      o.seen = visibility->seen_test();
    }
    MeshComparison m;
    try {
      m = compare_meshes(mesh, reference, o);
    } catch (const InputError& e) {
      throw InputError(std::string("surface compare: ") + e.what());
    }
    Json j = m.to_json();
    j["mesh"] = fs::absolute(mp).string();
    j["reference"] = ref_is_file ? fs::absolute(rp).string() : a->reference;
    if (visibility)
      j["visibility"] = {{"capture", fs::absolute(a->capture).string()}, {"views", visibility->views()},
                         {"min_views", a->v.min_views}, {"tolerance_m", a->v.tolerance_m},
                         {"slack_pixels", a->v.slack_pixels}, {"table_z_m", visibility->options().table_z_m}};
    if (!a->out.empty()) write_json_atomic(a->out, j);
    std::printf("%s\n", j.dump(2).c_str());
  });
}

}  // namespace

void add_commands(CLI::App& app) {
  auto* group = app.add_subcommand("surface", "Implicit surface, curvature, mesh and convex decomposition: extract, decompose, query, compare");
  group->require_subcommand(1);
  add_extract(*group);
  add_decompose(*group);
  add_query(*group);
  add_compare(*group);
}

}  // namespace pong::surface
