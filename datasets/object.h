// Dataset objects: a named, watertight, outward-oriented triangle mesh in metres with an albedo
// (per-vertex colours), a mass and a queryable ground-truth surface.
//
// Object frame: z up; the object rests on the table plane z = 0 (its lowest point has z = 0); x and y
// are centred on the middle of its bounding box. Synthetic captures use this frame as the world frame.
//
// On disk an object is a folder:  <dir>/object.json  (name, units, scale, mass, provenance, stats)
//                                 <dir>/mesh.ply     (binary PLY, float vertices, uchar colours)
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "datasets/core/json_io.h"
#include "datasets/core/mesh.h"

namespace pong::datasets {

struct Object {
  std::string name;
  std::string description;
  TriangleMesh mesh;       // metres, object frame (see above), watertight, outward faces, colours set
  double mass_kg = 0.0;    // from volume x density unless given
  double density_kg_m3 = 0.0;
  Json provenance;         // where it came from: "procedural" + parameters, or source file + scale
};

// Ground-truth surface of an object's mesh for evaluation: exact distance to the triangle mesh.
// Sign convention (the whole project's): negative inside, positive outside.
class GroundTruthSurface {
 public:
  explicit GroundTruthSurface(const TriangleMesh& mesh);
  ~GroundTruthSurface();
  GroundTruthSurface(GroundTruthSurface&&) noexcept;
  GroundTruthSurface& operator=(GroundTruthSurface&&) noexcept;

  double signed_distance(const Eigen::Vector3d& p) const;
  // Closest point on the surface, and the outward unit normal there (angle-weighted pseudo-normal
  // at edges and vertices).
  Eigen::Vector3d closest_point(const Eigen::Vector3d& p, Eigen::Vector3d* outward_normal = nullptr) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pong::datasets
