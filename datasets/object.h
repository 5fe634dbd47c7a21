// Dataset objects: a named, watertight, outward-oriented triangle mesh in metres with an albedo
// (per-vertex colours), a mass and a queryable ground-truth surface.
//
// Object frame: z up; the object rests on the table plane z = 0 (its lowest point has z = 0); x and y
// are centred on the middle of its bounding box. Synthetic captures use this frame as the world frame.
//
// On disk an object is a folder:  <dir>/object.json  (name, units, scale, mass, provenance, stats)
//                                 <dir>/mesh.ply     (binary PLY, float vertices, uchar colours)
//
// Where objects come from:
//   make_builtin_object("teacup", {})      procedural analogues of the PONG paper's objects (builtin.cpp)
//   import_mesh("bear.off", {...})         any mesh assimp reads, scaled explicitly (import.h)
//   load_object("objects/teacup")          a folder written by save_object
//   resolve_object(spec)                   a builtin name or an object folder (what commands take)
//
// Every Object returned by these functions has passed check_mesh (mesh_check.h): closed, manifold,
// consistently and outwardly oriented, positive volume. Builtin objects are exactly representable in
// their file format (vertices rounded to float, colours to 8 bits), so save + load round-trips exactly.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "datasets/core/json_io.h"
#include "datasets/core/mesh.h"

namespace pong::datasets {

namespace fs = std::filesystem;

struct Object {
  std::string name;
  std::string description;
  TriangleMesh mesh;       // metres, object frame (see above), watertight, outward faces, colours set
  double mass_kg = 0.0;    // from volume x density unless given
  double density_kg_m3 = 0.0;
  Json provenance;         // where it came from: "procedural" + parameters, or source file + scale
};

// ---- Builtin procedural objects -------------------------------------------------------------------

// Options for make_builtin_object. The defaults give meshes of roughly 100k-300k triangles.
struct BuiltinOptions {
  // Grid cells along the longest side of the object's bounding box for the signed-distance sampling
  // (the voxel size is that side / resolution). 0 = the object's default (see builtin_object_names).
  // Triangle count grows about as resolution^2. Minimum 16.
  int resolution = 0;
  // If > 0, decimate to about this many triangles (quadric decimation). The mesh is first rebuilt
  // on a coarser grid giving about 3x the target, then decimated; the result is re-checked for
  // watertightness, retried from other grids if decimation broke it, else rejected (NumericalError).
  int target_faces = 0;
};

// The builtin names, in a fixed order: the paper's five simulation objects (camera, teacup,
// rubiks_cube, tape_dispenser, teddy_bear), then the test shapes (sphere, box, rounded_box, cylinder).
std::vector<std::string> builtin_object_names();

// True for the simple test shapes (sphere, box, rounded_box, cylinder), whose exact geometry is
// documented in builtin.cpp and may fall outside the 5-15 cm range of the paper's objects.
bool is_test_shape(const std::string& name);

// One line per builtin saying what it is (for `pong objects list`, and docs).
std::string builtin_object_description(const std::string& name);

// Builds a builtin object: samples its signed-distance model on a grid (in parallel, deterministic:
// the same name and options always give the same mesh), meshes it with flying edges, checks it,
// recentres it into the object frame and bakes its procedural texture. Throws InputError for an
// unknown name (listing the builtin names) or a bad option.
Object make_builtin_object(const std::string& name, const BuiltinOptions& options = {});

// A builtin name, or a folder holding object.json + mesh.ply. Throws InputError naming `spec` and
// listing the builtin names when it is neither. `options` applies to builtins only.
Object resolve_object(const std::string& spec, const BuiltinOptions& options = {});

// ---- Object folders ---------------------------------------------------------------------------------

// Writes <dir>/object.json and <dir>/mesh.ply through a StagingDir: on failure an earlier <dir> is
// left as it was. Throws InputError if the object's mesh fails check_mesh.
void save_object(const Object& object, const fs::path& dir);

// Reads a folder written by save_object (or by hand: object.json needs "name" and "mesh", the file
// name of the mesh in the folder; "mass_kg" or "density_kg_m3"). The mesh is checked (InputError
// naming mesh.ply and what is wrong). Throws IoError for missing files.
Object load_object(const fs::path& dir);

// object.json content for an object (what save_object writes; also printed by `pong objects info`):
// name, description, units "m", mass_kg, density_kg_m3, mesh file, stats (vertices, triangles,
// bbox_min/max_m, size_m, volume_m3, area_m2, watertight, outward), provenance.
Json object_json(const Object& object);

// Volume enclosed by a closed mesh (m^3, via CGAL), and surface area (m^2).
double mesh_volume(const TriangleMesh& mesh);
double mesh_area(const TriangleMesh& mesh);

// Moves a mesh into the object frame: lowest point at z = 0, bounding box centred in x and y.
// Returns the translation that was added to every vertex.
Eigen::Vector3d recentre_to_object_frame(TriangleMesh& mesh);

// ---- Ground truth -----------------------------------------------------------------------------------

// Ground-truth surface of an object's mesh for evaluation: exact distance to the triangle mesh.
// Sign convention (the whole project's): negative inside, positive outside.
//
// Implementation: a CGAL AABB tree over the triangles finds the closest point and triangle; the
// closest feature of that triangle (its interior, an edge or a vertex) gives the sign through its
// angle-weighted pseudo-normal, which is correct for any closed, consistently oriented mesh
// (J. A. Baerentzen and H. Aanaes, "Signed distance computation using the angle weighted
// pseudonormal", IEEE TVCG 11(3), 2005). Queries are thread-safe (const).
class GroundTruthSurface {
 public:
  // The mesh must be closed and outward-oriented (every Object's mesh is). Throws InputError for an
  // empty mesh.
  explicit GroundTruthSurface(const TriangleMesh& mesh);
  ~GroundTruthSurface();
  GroundTruthSurface(GroundTruthSurface&&) noexcept;
  GroundTruthSurface& operator=(GroundTruthSurface&&) noexcept;

  double signed_distance(const Eigen::Vector3d& p) const;
  // Closest point on the surface, and the outward unit normal there (angle-weighted pseudo-normal
  // at edges and vertices).
  Eigen::Vector3d closest_point(const Eigen::Vector3d& p, Eigen::Vector3d* outward_normal = nullptr) const;

  // Everything one query finds: signed distance (m), closest point, outward unit pseudo-normal of the
  // closest feature, and the index of the closest triangle.
  struct Query {
    double signed_distance = 0.0;
    Eigen::Vector3d closest_point = Eigen::Vector3d::Zero();
    Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
    int face = -1;
  };
  Query query(const Eigen::Vector3d& p) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pong::datasets
