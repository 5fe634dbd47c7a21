// The builtin procedural objects as signed-distance models (before meshing). make_builtin_object
// (object.h) meshes these; the models are exposed for tests and for analytic comparisons.
#pragma once

#include <string>
#include <vector>

#include "datasets/core/json_io.h"
#include "datasets/sdf.h"
#include "datasets/texture.h"

namespace pong::datasets {

struct BuiltinModel {
  std::string name;
  std::string description;
  Sdf sdf;                        // metres; any placement (make_builtin_object recentres the mesh)
  std::vector<PartStyle> parts;   // indexed by the SDF's part ids
  TextureParams texture;
  double density_kg_m3 = 1000.0;  // effective density (mass / enclosed volume); see builtin.cpp
  std::string density_note;       // why that density
  int default_resolution = 200;   // grid cells along the longest side of tight_bounds(sdf) (mesher.h)
  Json parameters;                // the model's dimensions, for provenance
};

// Throws InputError listing the builtin names for an unknown name.
BuiltinModel builtin_model(const std::string& name);

}  // namespace pong::datasets
