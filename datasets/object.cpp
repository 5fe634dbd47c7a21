#include "datasets/object.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "datasets/builtin.h"
#include "datasets/core/error.h"
#include "datasets/core/files.h"
#include "datasets/mesh_check.h"
#include "datasets/mesh_io.h"
#include "datasets/mesher.h"
#include "datasets/texture.h"

namespace pong::datasets {
namespace {

std::string builtin_list() {
  std::string list;
  for (const auto& n : builtin_object_names()) list += (list.empty() ? "" : ", ") + n;
  return list;
}

void round_to_file_precision(TriangleMesh& m) {
  m.vertices = m.vertices.cast<float>().cast<double>();
  if (m.has_colors()) m.colors = ((m.colors.array().max(0.f).min(1.f) * 255.f).round() / 255.f).matrix();
}

Json vec_json(const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); }

}  // namespace

Eigen::Vector3d recentre_to_object_frame(TriangleMesh& mesh) {
  if (mesh.num_vertices() == 0) return Eigen::Vector3d::Zero();
  const Eigen::Vector3d lo = mesh.bbox_min(), hi = mesh.bbox_max();
  const Eigen::Vector3d t(-0.5 * (lo.x() + hi.x()), -0.5 * (lo.y() + hi.y()), -lo.z());
  mesh.vertices.rowwise() += t.transpose();
  return t;
}

Object make_builtin_object(const std::string& name, const BuiltinOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const BuiltinModel model = builtin_model(name);
  const int resolution = options.resolution > 0 ? options.resolution : model.default_resolution;
  if (options.resolution < 0 || resolution < 16 || resolution > 1500)
    throw InputError(name + ": resolution " + std::to_string(options.resolution) + " out of range (16 to 1500, or 0 for the default)");
  if (options.target_faces < 0)
    throw InputError(name + ": target face count must be positive (or 0 for no decimation)");
  const Eigen::AlignedBox3d b = tight_bounds(model.sdf);
  const double longest = (b.max() - b.min()).maxCoeff();
  double voxel = longest / resolution;
  MeshingStats stats;
  TriangleMesh mesh = mesh_sdf(model.sdf, voxel, &stats);
  int used_resolution = resolution;
  const int64_t meshed_faces = mesh.num_faces();
  if (options.target_faces > 0 && options.target_faces < mesh.num_faces()) {
    // Decimating a mesh a few times larger than the target is faster and keeps the surface closer
    // to manifold than decimating the full-resolution mesh; triangle count grows as resolution^2.
    // Quadric decimation can still create non-manifold edges: then retry from another grid.
    std::string last_problem;
    bool done = false;
    for (int attempt = 0; attempt < 4 && !done; ++attempt) {
      const double wanted = std::sqrt(3.0 * options.target_faces / double(meshed_faces)) * (1.0 + 0.15 * attempt);
      const int r = std::clamp(static_cast<int>(std::lround(resolution * wanted)), 16, resolution);
      TriangleMesh source = mesh;
      if (r < resolution) {
        voxel = longest / r;
        source = mesh_sdf(model.sdf, voxel, &stats);
      }
      TriangleMesh decimated = decimate_mesh(source, options.target_faces);
      const MeshReport rep = check_mesh(decimated);
      if (rep.ok()) {
        mesh = std::move(decimated);
        used_resolution = r;
        done = true;
      } else {
        last_problem = rep.problem();
      }
    }
    if (!done)
      throw NumericalError(name + ": decimation to " + std::to_string(options.target_faces) +
                           " faces broke the mesh (" + last_problem + "); use a larger --faces or a lower --resolution");
  }
  // Part ids at the vertices (model frame), then move into the object frame.
  std::vector<int> parts(mesh.num_vertices());
  tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, mesh.num_vertices()), [&](const auto& r) {
    for (Eigen::Index i = r.begin(); i != r.end(); ++i) parts[i] = model.sdf(mesh.vertices.row(i).transpose()).part;
  });
  const Eigen::Vector3d shift = recentre_to_object_frame(mesh);
  round_to_file_precision(mesh);
  const MeshReport report = check_mesh(mesh);
  if (!report.ok()) throw NumericalError(name + ": generated mesh failed the watertightness check: " + report.problem());
  bake_texture(mesh, parts, model.parts, model.texture, -shift);
  round_to_file_precision(mesh);

  Object o;
  o.name = name;
  o.description = model.description;
  o.mesh = std::move(mesh);
  o.density_kg_m3 = model.density_kg_m3;
  o.mass_kg = report.volume_m3 * model.density_kg_m3;
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  o.provenance = {{"source", "procedural"},
                  {"generator", "pong builtin: CSG signed distance, TBB grid sampling, VTK flying edges"},
                  {"model", name},
                  {"parameters", model.parameters},
                  {"resolution", used_resolution},
                  {"voxel_size_m", voxel},
                  {"grid_samples", {stats.dims.x(), stats.dims.y(), stats.dims.z()}},
                  {"meshed_triangles_at_requested_resolution", meshed_faces},
                  {"requested_resolution", resolution},
                  {"decimated_to_faces", options.target_faces},
                  {"model_to_object_translation_m", vec_json(shift)},
                  {"density_note", model.density_note},
                  {"texture", texture_provenance(model.parts, model.texture)},
                  {"build_seconds", seconds}};
  return o;
}

Object resolve_object(const std::string& spec, const BuiltinOptions& options) {
  for (const auto& n : builtin_object_names())
    if (n == spec) return make_builtin_object(spec, options);
  const fs::path dir(spec);
  std::error_code ec;
  if (fs::is_directory(dir, ec)) {
    if (!fs::exists(dir / "object.json"))
      throw InputError(spec + ": folder has no object.json, so it is not an object folder (builtin objects: " +
                       builtin_list() + ")");
    return load_object(dir);
  }
  if (fs::exists(dir, ec))
    throw InputError(spec + ": is a file, not an object folder; import a mesh file with `pong objects import` "
                     "(builtin objects: " + builtin_list() + ")");
  throw InputError("'" + spec + "' is neither a builtin object nor an object folder (builtin objects: " +
                   builtin_list() + ")");
}

Json object_json(const Object& o) {
  const MeshReport r = check_mesh(o.mesh);
  Json stats = {{"vertices", r.vertices},
                {"triangles", r.faces},
                {"volume_m3", r.volume_m3},
                {"area_m2", r.area_m2},
                {"watertight", r.ok()},
                {"outward", r.outward},
                {"components", r.components},
                {"has_colors", o.mesh.has_colors()}};
  if (o.mesh.num_vertices() > 0) {
    stats["bbox_min_m"] = vec_json(o.mesh.bbox_min());
    stats["bbox_max_m"] = vec_json(o.mesh.bbox_max());
    stats["size_m"] = vec_json(o.mesh.bbox_max() - o.mesh.bbox_min());
  }
  return Json{{"format", "pong-object"},
              {"version", 1},
              {"name", o.name},
              {"description", o.description},
              {"units", "m"},
              {"frame", "z up, resting on z = 0, x/y centred on the bounding box"},
              {"mesh", "mesh.ply"},
              {"mass_kg", o.mass_kg},
              {"density_kg_m3", o.density_kg_m3},
              {"stats", stats},
              {"provenance", o.provenance.is_null() ? Json::object() : o.provenance}};
}

void save_object(const Object& object, const fs::path& dir) {
  require_watertight(object.mesh, "object '" + object.name + "'");
  if (!(object.mass_kg > 0) || !std::isfinite(object.mass_kg))
    throw InputError("object '" + object.name + "': mass must be positive");
  StagingDir staging(dir);
  write_ply(object.mesh, staging.path() / "mesh.ply");
  write_json_atomic(staging.path() / "object.json", object_json(object));
  staging.commit();
}

Object load_object(const fs::path& dir) {
  const fs::path json_path = dir / "object.json";
  require_file(json_path, "object description");
  const JsonReader j = JsonReader::from_file(json_path);
  Object o;
  o.name = j.at("name").string();
  o.description = j.string_or("description", "");
  const std::string units = j.string_or("units", "m");
  if (units != "m") j.at("units").fail("must be \"m\" (object folders are in metres; import other units with `pong objects import`)");
  const fs::path mesh_path = dir / j.at("mesh").string();
  ReadMeshOptions ro;
  ro.join_identical_vertices = false;  // keep the file's vertices exactly
  o.mesh = read_mesh(mesh_path, ro);
  o.mesh.vertex_scalars.clear();
  const MeshReport r = check_mesh(o.mesh);
  if (!r.ok()) throw InputError(mesh_path.string() + ": " + r.problem());
  if (auto m = j.find("mass_kg")) {
    o.mass_kg = m->number();
    if (!(o.mass_kg > 0)) m->fail("must be positive");
    o.density_kg_m3 = j.number_or("density_kg_m3", o.mass_kg / r.volume_m3);
  } else if (auto d = j.find("density_kg_m3")) {
    o.density_kg_m3 = d->number();
    if (!(o.density_kg_m3 > 0)) d->fail("must be positive");
    o.mass_kg = o.density_kg_m3 * r.volume_m3;
  } else {
    j.fail("needs mass_kg or density_kg_m3");
  }
  if (auto p = j.find("provenance")) o.provenance = p->raw();
  if (!o.mesh.has_colors()) {
    TextureParams tp;
    bake_texture(o.mesh, {}, {}, tp);
    round_to_file_precision(o.mesh);
    o.provenance["texture_baked_on_load"] = texture_provenance({PartStyle{}}, tp);
  }
  return o;
}

}  // namespace pong::datasets
