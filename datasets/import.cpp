#include "datasets/import.h"

#include <Eigen/Geometry>
#include <cmath>

#include "datasets/core/error.h"
#include "datasets/mesh_check.h"
#include "datasets/mesh_io.h"
#include "datasets/texture.h"

namespace pong::datasets {
namespace {

// Rotation taking the file's up axis to +z (a proper rotation: det = +1, no mirroring).
Eigen::Matrix3d up_to_z(const std::string& up, const std::string& file) {
  Eigen::Matrix3d r;
  if (up == "+z" || up == "z") r.setIdentity();
  else if (up == "-z") r = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  else if (up == "+y" || up == "y") r = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  else if (up == "-y") r = Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  else if (up == "+x" || up == "x") r = Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  else if (up == "-x") r = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  else throw InputError(file + ": up axis '" + up + "' not understood (use +z, +y, -y, -z, +x or -x)");
  return r;
}

}  // namespace

double units_to_metres(const std::string& units) {
  if (units == "m") return 1.0;
  if (units == "cm") return 0.01;
  if (units == "mm") return 0.001;
  if (units == "in") return 0.0254;
  throw InputError("units '" + units + "' not understood (use m, cm, mm or in)");
}

Object import_mesh(const fs::path& file, const ImportOptions& o) {
  const std::string f = file.string();
  const int ways = int(!o.units.empty()) + int(o.scale.has_value()) + int(o.target_size_m.has_value());
  if (ways == 0)
    throw InputError(f + ": the mesh's scale must be given explicitly: units (m, cm, mm, in), a scale (metres per "
                     "file unit) or a target size (longest side, metres)");
  if (ways > 1) throw InputError(f + ": give only one of units, scale and target size");
  const Eigen::Matrix3d rot = up_to_z(o.up, f);  // validate options before reading the file

  TriangleMesh mesh = read_mesh(file);
  mesh.vertex_scalars.clear();
  const Eigen::Vector3d size0 = mesh.bbox_max() - mesh.bbox_min();
  double scale = 1.0;
  std::string how;
  if (!o.units.empty()) {
    try {
      scale = units_to_metres(o.units);
    } catch (const InputError& e) {
      throw InputError(f + ": " + e.what());
    }
    how = "units " + o.units;
  } else if (o.scale) {
    scale = *o.scale;
    if (!(scale > 0) || !std::isfinite(scale)) throw InputError(f + ": scale must be a positive number");
    how = "scale";
  } else {
    if (!(*o.target_size_m > 0) || !std::isfinite(*o.target_size_m))
      throw InputError(f + ": target size must be a positive number of metres");
    if (!(size0.maxCoeff() > 0)) throw InputError(f + ": the mesh has zero extent");
    scale = *o.target_size_m / size0.maxCoeff();
    how = "target_size_m";
  }
  mesh.vertices = (mesh.vertices * (scale * rot.transpose())).eval();

  MeshReport r = check_mesh(mesh);
  int64_t flipped = 0;
  if (!r.ok() && o.orient && r.boundary_edges == 0 && r.non_manifold_edges == 0 && r.non_manifold_vertices == 0 &&
      r.bad_indices == 0 && r.degenerate_faces == 0) {
    flipped = orient_outward(mesh);
    r = check_mesh(mesh);
  }
  if (!r.ok()) throw InputError(f + ": " + r.problem());

  const Eigen::Vector3d shift = recentre_to_object_frame(mesh);
  const Eigen::Vector3d size = mesh.bbox_max() - mesh.bbox_min();
  Object obj;
  obj.name = o.name.empty() ? file.stem().string() : o.name;
  obj.description = o.description.empty() ? "imported from " + file.filename().string() : o.description;
  const bool had_colors = mesh.has_colors() && o.keep_colors;
  TextureParams tp;
  tp.seed = o.texture_seed;
  if (!had_colors) bake_texture(mesh, {}, {}, tp);
  obj.mesh = std::move(mesh);
  if (o.mass_kg) {
    if (!(*o.mass_kg > 0)) throw InputError(f + ": mass must be positive");
    obj.mass_kg = *o.mass_kg;
    obj.density_kg_m3 = obj.mass_kg / r.volume_m3;
  } else {
    if (!(o.density_kg_m3 > 0)) throw InputError(f + ": density must be positive");
    obj.density_kg_m3 = o.density_kg_m3;
    obj.mass_kg = o.density_kg_m3 * r.volume_m3;
  }
  obj.provenance = {{"source", "imported"},
                    {"file", fs::absolute(file).lexically_normal().string()},
                    {"scale_given_by", how},
                    {"metres_per_file_unit", scale},
                    {"file_size_units", {size0.x(), size0.y(), size0.z()}},
                    {"size_m", {size.x(), size.y(), size.z()}},
                    {"up_axis", o.up},
                    {"translation_m", {shift.x(), shift.y(), shift.z()}},
                    {"faces_flipped", flipped},
                    {"colors", had_colors ? "from file" : "procedural texture"}};
  if (!o.units.empty()) obj.provenance["units"] = o.units;
  if (!had_colors) obj.provenance["texture"] = texture_provenance({PartStyle{}}, tp);
  if (o.mass_kg) obj.provenance["mass_given"] = true;
  return obj;
}

}  // namespace pong::datasets
