#include "surface/extract.h"

#include <chrono>
#include <cstdio>

#include "capture/transforms.h"
#include "datasets/core/error.h"
#include "datasets/core/files.h"
#include "datasets/mesh_check.h"
#include "datasets/mesh_io.h"
#include "datasets/mesher.h"
#include "datasets/object.h"
#include "reconstruct/grid_io.h"
#include "surface/density_surface.h"
#include "surface/mesh_sdf_surface.h"

namespace pong::surface {

namespace {

bool is_grid(const fs::path& p) {
  return (fs::is_directory(p) && fs::exists(p / "grid.json")) || (p.filename() == "grid.json" && fs::exists(p));
}
bool is_surface(const fs::path& p) {
  return (fs::is_directory(p) && fs::exists(p / "surface.json")) || (p.filename() == "surface.json" && fs::exists(p));
}
fs::path grid_dir(const fs::path& p) { return fs::is_directory(p) ? p : p.parent_path(); }

struct Built {
  std::unique_ptr<ImplicitSurface> surface;
  Json summary;
  const ScalarGrid* density = nullptr;  // for density grids: the smoothed samples
  double level = 0;
  const TriangleMesh* object_mesh = nullptr;
  datasets::Object object;
};

Built build(const std::string& input, const ExtractOptions& options) {
  Built b;
  ExtractOptions o = options;
  const fs::path path(input);
  b.summary["format"] = "pong.surface";
  b.summary["version"] = 1;
  b.summary["sign_convention"] = "s < 0 inside, s > 0 outside; outward normal grad s / |grad s|; kappa > 0 convex";
  if (is_grid(path)) {
    const reconstruct::GridFile gf = reconstruct::read_grid(path);
    const std::string npy = (grid_dir(path) / "grid.npy").string();
    ScalarGrid samples = o.field == DensityField::kRaw ? raw_density_samples(gf.grid, gf.metres_per_unit, npy.c_str())
                                                       : density_samples(gf.grid, gf.metres_per_unit, npy.c_str());
    const bool explicit_capture = !o.capture.empty();
    const fs::path cp = explicit_capture ? o.capture : grid_dir(path).parent_path() / "capture";
    std::string support_source = o.support_z_m ? "given" : "none";
    if (!o.support_z_m && o.support_from_capture) {
      o.support_z_m = capture_support_z(cp);
      if (o.support_z_m) support_source = "capture " + (cp / "synthetic.json").string();
    }
    // The capture serves the silhouette level and the unseen fill, which runs only with a support plane
    // (choose_density_surface): read it only for those.
    std::optional<capture::Capture> cap;
    std::string capture_note;
    if ((!o.level || (o.unseen_fill.enabled && o.support_z_m)) && o.use_capture &&
        (explicit_capture || fs::exists(cp / "transforms.json"))) {
      try {
        cap = capture::read_capture(cp);
      } catch (const Error& e) {
        if (explicit_capture) throw;
        capture_note = std::string("capture not used: ") + e.what();
      }
    }
    DensityChoice dc =
        choose_density_surface(std::move(samples), gf.grid.density_scale, o, cap ? &*cap : nullptr, !o.capture.empty());
    if (!dc.note.empty()) capture_note = dc.note;
    auto ds = std::move(dc.surface);
    const LevelChoice& choice = dc.level;
    const double smoothing = ds->smoothing_m();
    b.summary["source"] = {{"kind", "density_grid"}, {"path", fs::absolute(grid_dir(path)).string()},
                           {"dims", {gf.grid.dims.x(), gf.grid.dims.y(), gf.grid.dims.z()}},
                           {"voxel_m", gf.grid.voxel * gf.metres_per_unit}, {"metres_per_unit", gf.metres_per_unit}};
    b.summary["level"] = choice.to_json();
    if (!capture_note.empty()) b.summary["level"]["note"] = capture_note;
    b.summary["smoothing_m"] = smoothing;
    b.summary["field"] = density_field_name(dc.field);
    b.summary["field_level"] = dc.field_level;
    b.summary["void_radius_voxels"] = dc.voids.radius_voxels;
    b.summary["void_filled_points"] = dc.voids.filled_points;
    b.summary["cavity_fill"] = dc.cavities.to_json();
    if (dc.unseen) {
      b.summary["unseen_fill"] = dc.unseen->to_json();
      b.summary["unseen_fill"]["cameras"] = views_to_json(dc.unseen_views);
    }
    b.summary["support_plane"] = {{"source", support_source}};
    if (dc.support)
      b.summary["support_plane"].update({{"z_m", dc.support->z_m}, {"changed_points", dc.support->changed_points},
                                         {"field_gradient", dc.support->gradient}});
    if (dc.support_fill)
      b.summary["support_plane"].update({{"fill_voxels", o.support_fill_voxels},
                                         {"fill_height_m", dc.support_fill->contact_height_m},
                                         {"filled_columns", dc.support_fill->filled_columns},
                                         {"filled_points", dc.support_fill->filled_points}});
    b.summary["gradient_scale"] = ds->gradient_scale();
    b.summary["function"] = dc.field == DensityField::kRaw
                                ? "s(x) = (softplus^-1(level / density_scale) - raw_smoothed(x)) / gradient_scale, tricubic natural B-spline"
                                : "s(x) = (level - rho_smoothed(x)) / gradient_scale, tricubic natural B-spline";
    b.level = dc.field_level;
    b.surface = std::move(ds);
    b.density = &static_cast<DensitySurface*>(b.surface.get())->smoothed_density();
  } else {
    datasets::BuiltinOptions bo;
    b.object = datasets::resolve_object(input, bo);
    MeshSdfOptions mo;
    mo.spacing_m = o.object_spacing_m;
    auto ms = std::make_unique<MeshSdfSurface>(b.object.mesh, mo);
    b.summary["source"] = {{"kind", "object"}, {"name", b.object.name}, {"spec", input},
                           {"triangles", b.object.mesh.num_faces()}};
    b.summary["level"] = {{"value", 0.0}, {"method", "ground_truth"}, {"reason", "signed distance of the object's mesh: level 0"}};
    b.summary["smoothing_m"] = 0.0;
    b.summary["sdf_spacing_m"] = ms->samples().spacing;
    b.summary["function"] = "s(x) = signed distance of the mesh sampled on a grid (narrow band), tricubic natural B-spline";
    b.surface = std::move(ms);
    b.object_mesh = &b.object.mesh;
  }
  b.summary["description"] = b.surface->description();
  return b;
}

}  // namespace

DensityChoice choose_density_surface(ScalarGrid samples, double density_scale, const ExtractOptions& o,
                                     const capture::Capture* capture, bool capture_required) {
  // Checked before any work (the smoothing and level choice below take most of the time).
  if (!(o.support_fill_voxels >= 0) || !std::isfinite(o.support_fill_voxels))
    throw InputError("support_fill_voxels: must be finite and >= 0");
  DensityChoice r;
  r.field = o.field;
  const double smoothing = resolve_smoothing(o.smoothing_m, samples);
  ScalarGrid smoothed = gaussian_smoothed(samples, smoothing);
  // Levels are chosen on the density; for the raw field that is the activation of the smoothed raw
  // samples (the same level sets: softplus is monotone).
  std::optional<ScalarGrid> density_of_raw;
  if (o.field == DensityField::kRaw) density_of_raw = activated(smoothed, density_scale);
  const ScalarGrid& for_level = density_of_raw ? *density_of_raw : smoothed;
  LevelOptions lo;
  lo.user_level = o.level;
  if (!o.level && o.use_capture) lo.capture = capture;
  try {
    r.level = select_level(for_level, lo);
  } catch (const InputError& e) {
    // Silhouettes that cannot be used fall back to the gradient criterion, unless asked for.
    if (!lo.capture || capture_required) throw;
    r.note = std::string("silhouettes not used: ") + e.what();
    lo.capture = nullptr;
    r.level = select_level(for_level, lo);
  }
  r.field_level = o.field == DensityField::kRaw ? raw_level(r.level.level, density_scale) : r.level.level;
  if (o.support_z_m && o.support_fill_voxels > 0) {
    // Filled in the unsmoothed samples and smoothed again, so the fill's sides are as smooth as the rest.
    r.support_fill = fill_to_support_plane(samples, smoothed, r.field_level, *o.support_z_m,
                                           o.support_fill_voxels * samples.spacing);
    if (r.support_fill->filled_points > 0) smoothed = gaussian_smoothed(samples, smoothing);
  }
  // Only with a support plane: the space under the object is unseen down to the grid's bottom, and
  // the cut below the plane (at the end) is what removes that part of the fill (unseen_space.h).
  if (o.unseen_fill.enabled && o.support_z_m) {
    // The cameras recorded by an earlier extraction (load_surface), else the capture's.
    r.unseen_views = !o.unseen_views.empty() ? o.unseen_views : capture ? capture_views(*capture) : std::vector<ViewCamera>{};
    r.unseen = fill_unseen_space(smoothed, r.field_level, r.unseen_views, o.unseen_fill);
  }
  r.voids.radius_voxels = -1;
  if (o.void_radius_voxels >= 0) r.voids = fill_enclosed_voids(smoothed, r.field_level, o.void_radius_voxels);
  // The support plane closes the cavities' outside from below (enclosed_voids.h); then the cut.
  r.cavities = fill_cavities_guided(smoothed, r.field_level, smoothing, o.cavity_fill, o.support_z_m);
  if (o.support_z_m) r.support = cut_below_support_plane(smoothed, r.field_level, *o.support_z_m);
  r.surface = std::make_unique<DensitySurface>(std::move(smoothed), r.field_level, smoothing, true);
  return r;
}

std::unique_ptr<ImplicitSurface> load_surface(const std::string& spec, const ExtractOptions& options, Json* summary) {
  const fs::path p(spec);
  ExtractOptions o = options;
  std::string source = spec;
  if (is_surface(p)) {
    const fs::path file = fs::is_directory(p) ? p / "surface.json" : p;
    const JsonReader r = JsonReader::from_file(file);
    const JsonReader src = r.at("source");
    const std::string kind = src.at("kind").string();
    if (kind == "density_grid") {
      source = src.at("path").string();
      o.level = r.at("level").at("value").number();
      o.smoothing_m = r.at("smoothing_m").number();
      // Surfaces written before the field was recorded are of the activated density.
      o.field = DensityField::kActivated;
      if (auto f = r.find("field")) o.field = parse_density_field(f->string());
      o.void_radius_voxels = -1;
      if (auto v = r.find("void_radius_voxels")) o.void_radius_voxels = int(v->integer());
      // The cavity filling as recorded (surfaces written before it had none).
      o.cavity_fill = CavityFillOptions{};
      o.cavity_fill.enabled = false;
      if (auto cf = r.find("cavity_fill")) {
        o.cavity_fill.enabled = cf->at("enabled").boolean();
        o.cavity_fill.guide_sigma_voxels = cf->at("guide_sigma_voxels").number();
        o.cavity_fill.guide_opening_voxels = int(cf->at("guide_opening_voxels").integer());
        o.cavity_fill.margin_voxels = int(cf->at("margin_voxels").integer());
        o.cavity_fill.table_margin_voxels = int(cf->at("table_margin_voxels").integer());
      }
      // The unseen-space fill as recorded, with its cameras (surfaces written before it had none).
      o.unseen_fill.enabled = false;
      o.unseen_views.clear();
      o.use_capture = false;  // the level is given; the cameras, if any, are the recorded ones
      if (auto uf = r.find("unseen_fill")) {
        o.unseen_fill.enabled = uf->at("enabled").boolean();
        o.unseen_fill.depth_stride = int(uf->at("depth_stride").integer());
        o.unseen_fill.max_depth_samples = int(uf->number_or("max_depth_samples", o.unseen_fill.max_depth_samples));
        o.unseen_fill.margin_voxels = uf->at("margin_voxels").number();
        o.unseen_views = views_from_json(uf->at("cameras"));
      }
      // The support cut as recorded (surfaces written before it had none).
      o.support_from_capture = false;
      o.support_z_m.reset();
      if (auto sp = r.find("support_plane"))
        if (auto z = sp->find("z_m")) {
          o.support_z_m = z->number();
          o.support_fill_voxels = 0;  // surfaces written before the fill had none
          if (auto f = sp->find("fill_voxels")) o.support_fill_voxels = f->number();
        }
    } else if (kind == "object") {
      source = src.at("spec").string();
      if (auto s = r.find("sdf_spacing_m")) o.object_spacing_m = s->number();
    } else {
      r.at("source").at("kind").fail("unknown kind '" + kind + "'");
    }
  }
  Built b = build(source, o);
  if (summary) *summary = b.summary;
  return std::move(b.surface);
}

ExtractResult extract_surface(const std::string& input, const fs::path& out_dir, const ExtractOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  o.sigma.validate();
  if (o.target_faces < 0) throw InputError("--faces must be >= 0");
  o.mesh_smoothing.validate();
  o.cavity_fill.validate();
  Built b = build(input, o);
  MeshOptions mo;
  mo.target_faces = o.target_faces;
  mo.smoothing = o.mesh_smoothing;
  MeshStats st;
  TriangleMesh mesh;
  if (b.density) {
    mesh = extract_mesh(*b.density, b.level, true, mo, b.surface.get(), &st);
  } else {
    mesh = o.target_faces > 0 ? datasets::decimate_mesh(*b.object_mesh, o.target_faces) : *b.object_mesh;
    mesh.colors.resize(0, 3);
    mesh.vertex_scalars.clear();
    datasets::require_watertight(mesh, "object mesh after simplification");
    st.faces = mesh.num_faces();
    st.vertices = mesh.num_vertices();
    st.watertight = true;
  }
  TriangleMesh curv = mesh;
  add_curvature_scalars(curv, *b.surface, o.sigma);
  b.summary["mesh"] = {{"file", "mesh.ply"}, {"curvature_file", "curvature.ply"},
                       {"faces", st.faces}, {"vertices", st.vertices}, {"watertight", st.watertight},
                       {"contour_faces", st.contour_faces}, {"components", st.components},
                       {"removed_faces", st.removed_faces}, {"target_faces", o.target_faces},
                       {"volume_m3", datasets::mesh_volume(mesh)}, {"area_m2", datasets::mesh_area(mesh)},
                       {"seconds", {{"contour", st.seconds_contour}, {"clean", st.seconds_clean},
                                    {"decimate", st.seconds_decimate}, {"check", st.seconds_check}}}};
  Json smoothing = b.density ? o.mesh_smoothing.to_json() : Json{{"method", "none"}, {"reason", "object mesh: the truth"}};
  if (b.density && o.mesh_smoothing.method != MeshSmoothing::kNone) {
    smoothing["seconds"] = st.smoothing.seconds;
    smoothing["max_displacement_m"] = st.smoothing.max_displacement_m;
    smoothing["mean_displacement_m"] = st.smoothing.mean_displacement_m;
    if (st.smoothing.radius_m > 0) smoothing["radius_used_m"] = st.smoothing.radius_m;
  }
  b.summary["mesh"]["smoothing"] = smoothing;
  b.summary["sigma"] = {{"model", sigma_model_name(o.sigma.model)}, {"k_curv_m", o.sigma.k_curv_m},
                        {"sigma0", o.sigma.sigma0}, {"epsilon", o.sigma.epsilon}, {"sigma_min", o.sigma.sigma_min}};
  b.summary["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  StagingDir stage(out_dir);
  datasets::write_ply(mesh, stage.path() / "mesh.ply");
  datasets::write_ply(curv, stage.path() / "curvature.ply");
  write_json_atomic(stage.path() / "surface.json", b.summary);
  stage.commit();
  ExtractResult res;
  res.summary = b.summary;
  res.surface = std::move(b.surface);
  return res;
}

}  // namespace pong::surface
