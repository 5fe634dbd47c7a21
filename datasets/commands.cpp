// `pong objects list | make | import | info`: thin wrappers over object.h and import.h. Errors derived
// from pong::Error reach tools/pong_main.cpp, which prints them as one line with their exit code.
#include "datasets/commands.h"

#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

#include "datasets/core/error.h"
#include "datasets/import.h"
#include "datasets/mesh_check.h"
#include "datasets/object.h"

namespace pong::datasets {
namespace {

std::string num(double v, const char* f = "%.4g") {
  char buf[48];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string size_cm(const Object& o) {
  const Eigen::Vector3d s = o.mesh.bbox_max() - o.mesh.bbox_min();
  return num(100 * s.x(), "%.1f") + " x " + num(100 * s.y(), "%.1f") + " x " + num(100 * s.z(), "%.1f") + " cm";
}

std::string summary(const Object& o) {
  return std::to_string(o.mesh.num_faces()) + " triangles, " + size_cm(o) + ", " + num(1000 * o.mass_kg, "%.0f") + " g";
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void add_list(CLI::App& group) {
  auto resolution = std::make_shared<int>(0);
  auto* cmd = group.add_subcommand(
      "list",
      "List the builtin objects with their size, triangle count and mass. Each object is built to measure it "
      "(a few seconds in all at the default resolution; use --resolution 64 for a quick look).");
  cmd->add_option("--resolution", *resolution, "Grid cells along the longest side (0 = each object's default)");
  cmd->callback([resolution] {
    std::printf("%-15s %-24s %10s %9s %7s  %s\n", "name", "size (x y z)", "triangles", "mass", "build", "description");
    for (const auto& name : builtin_object_names()) {
      const auto t0 = std::chrono::steady_clock::now();
      BuiltinOptions bo;
      bo.resolution = *resolution;
      const Object o = make_builtin_object(name, bo);
      std::printf("%-15s %-24s %10lld %7.0f g %6.1fs  %s\n", name.c_str(), size_cm(o).c_str(),
                  static_cast<long long>(o.mesh.num_faces()), 1000 * o.mass_kg, seconds_since(t0),
                  o.description.c_str());
      std::fflush(stdout);
    }
  });
}

void add_make(CLI::App& group) {
  struct Args {
    std::string name;
    std::string out;
    BuiltinOptions options;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = group.add_subcommand(
      "make",
      "Build builtin objects and write each as an object folder <out>/<name>/ (object.json + mesh.ply). An "
      "earlier folder of the same name is replaced only once the new one is complete.");
  cmd->add_option("name", a->name, "A builtin object name, or 'all'")->required();
  cmd->add_option("--out", a->out, "Parent folder for the object folders")->required();
  cmd->add_option("--resolution", a->options.resolution,
                  "Grid cells along the longest side (0 = the object's default, about 100k-300k triangles)");
  cmd->add_option("--faces", a->options.target_faces, "Decimate to about this many triangles (0 = no decimation)");
  cmd->callback([a] {
    std::vector<std::string> names;
    if (a->name == "all") names = builtin_object_names();
    else names = {a->name};
    // Validate every name before writing anything.
    for (const auto& n : names) (void)builtin_object_description(n);
    for (const auto& n : names) {
      const auto t0 = std::chrono::steady_clock::now();
      const Object o = make_builtin_object(n, a->options);
      const fs::path dir = fs::path(a->out) / n;
      save_object(o, dir);
      std::printf("wrote %s: %s (%.1f s)\n", dir.string().c_str(), summary(o).c_str(), seconds_since(t0));
      std::fflush(stdout);
    }
  });
}

void add_import(CLI::App& group) {
  struct Args {
    std::string file;
    std::string out;
    ImportOptions options;
    double scale = 0, target = 0, mass = 0;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = group.add_subcommand(
      "import",
      "Import a mesh file (OBJ, PLY, STL, glTF/GLB, OFF, anything assimp reads) as an object folder. The scale "
      "must be explicit (--units, --scale or --target-size). Meshes that are not watertight are refused with the "
      "reason (open boundary edges, non-manifold edges, inconsistent orientation, zero volume).");
  cmd->add_option("file", a->file, "Mesh file")->required();
  cmd->add_option("--out", a->out, "Object folder to write (object.json + mesh.ply)")->required();
  auto* units = cmd->add_option("--units", a->options.units, "File units: m, cm, mm or in");
  auto* scale = cmd->add_option("--scale", a->scale, "Metres per file unit");
  auto* target = cmd->add_option("--target-size", a->target, "Scale so the longest bounding-box side is this (m)");
  units->excludes(scale)->excludes(target);
  scale->excludes(target);
  cmd->add_option("--up", a->options.up, "The file's up axis: z (default), y (glTF, most OBJ), -y, -z, x, -x");
  cmd->add_option("--name", a->options.name, "Object name (default: the file's stem)");
  cmd->add_option("--description", a->options.description, "One-line description");
  cmd->add_flag("--orient", a->options.orient, "Reorient inward or inconsistently oriented (closed) meshes");
  auto* mass = cmd->add_option("--mass", a->mass, "Mass (kg); default: volume x density");
  cmd->add_option("--density", a->options.density_kg_m3, "Density (kg/m^3) for the mass")->capture_default_str();
  cmd->add_flag("--no-colors", [a](int64_t) { a->options.keep_colors = false; },
                "Ignore the file's vertex colours and bake the procedural texture");
  cmd->callback([a, scale, target, mass] {
    if (!a->options.up.empty() && a->options.up[0] != '+' && a->options.up[0] != '-') a->options.up = "+" + a->options.up;
    if (scale->count()) a->options.scale = a->scale;
    if (target->count()) a->options.target_size_m = a->target;
    if (mass->count()) a->options.mass_kg = a->mass;
    const Object o = import_mesh(a->file, a->options);
    save_object(o, a->out);
    std::printf("wrote %s: %s (scale %s m per file unit)\n", a->out.c_str(), summary(o).c_str(),
                num(o.provenance.value("metres_per_file_unit", 1.0), "%.6g").c_str());
  });
}

void add_info(CLI::App& group) {
  struct Args {
    std::string spec;
    BuiltinOptions options;
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = group.add_subcommand(
      "info", "Describe an object (a builtin name or an object folder): bounding box, triangles, volume, mass, "
              "watertightness and provenance.");
  cmd->add_option("object", a->spec, "Builtin name or object folder")->required();
  cmd->add_option("--resolution", a->options.resolution, "For builtins: grid cells along the longest side");
  cmd->add_flag("--json", a->json, "Print the object.json content instead");
  cmd->callback([a] {
    const Object o = resolve_object(a->spec, a->options);
    const Json j = object_json(o);
    if (a->json) {
      std::printf("%s\n", j.dump(2).c_str());
      return;
    }
    const MeshReport r = check_mesh(o.mesh);
    const Eigen::Vector3d lo = o.mesh.bbox_min(), hi = o.mesh.bbox_max();
    std::printf("name:        %s\n", o.name.c_str());
    std::printf("description: %s\n", o.description.c_str());
    std::printf("bbox (m):    [%.4f, %.4f, %.4f] to [%.4f, %.4f, %.4f]  (%s)\n", lo.x(), lo.y(), lo.z(), hi.x(),
                hi.y(), hi.z(), size_cm(o).c_str());
    std::printf("mesh:        %lld vertices, %lld triangles, %lld component(s)\n", static_cast<long long>(r.vertices),
                static_cast<long long>(r.faces), static_cast<long long>(r.components));
    std::printf("volume:      %.2f cm^3, area %.1f cm^2\n", r.volume_m3 * 1e6, r.area_m2 * 1e4);
    std::printf("mass:        %.1f g (density %.0f kg/m^3)\n", o.mass_kg * 1000, o.density_kg_m3);
    std::printf("watertight:  %s\n", r.ok() ? "yes (closed, manifold, outward)" : r.problem().c_str());
    std::printf("colours:     %s\n", o.mesh.has_colors() ? "per-vertex" : "none");
    std::printf("provenance:  %s\n", o.provenance.dump(2).c_str());
  });
}

}  // namespace

void add_commands(CLI::App& app) {
  auto* group = app.add_subcommand("objects", "Dataset objects: list, make builtins, import meshes, inspect");
  group->require_subcommand(1);
  add_list(*group);
  add_make(*group);
  add_import(*group);
  add_info(*group);
}

}  // namespace pong::datasets
