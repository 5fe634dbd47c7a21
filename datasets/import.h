// Importing external meshes into dataset objects, with scale and units made explicit.
//
//   ImportOptions o; o.units = "mm";           // or o.scale = 0.001, or o.target_size_m = 0.12
//   Object bear = import_mesh("bear.off", o);
//
// Steps: read (mesh_io.h) -> scale to metres -> rotate the up axis to +z -> check watertightness
// (refuse, naming the file and what is wrong) -> optionally reorient -> recentre into the object frame
// -> keep the file's colours or bake the procedural texture -> mass from volume x density.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "datasets/object.h"

namespace pong::datasets {

struct ImportOptions {
  // Exactly one way to give the scale (InputError if more than one or none):
  std::string units;                    // "m", "cm", "mm", "in": file units
  std::optional<double> scale;          // metres per file unit
  std::optional<double> target_size_m;  // the longest bounding-box side after scaling
  // The file's up axis: "+z" (default), "+y" (glTF, most OBJ exporters), "-y", "-z", "+x", "-x".
  // Rotated to +z by a proper rotation (no mirroring).
  std::string up = "+z";
  std::string name;                     // default: the file's stem
  std::string description;
  // Reorient an inward or inconsistently oriented (but closed, manifold) mesh instead of refusing it.
  bool orient = false;
  // Mass: mass_kg if given, else volume x density_kg_m3 (default 1000 kg/m^3, water / solid plastic).
  std::optional<double> mass_kg;
  double density_kg_m3 = 1000.0;
  // Keep the file's vertex colours when it has them (else, or if false, bake the procedural texture).
  bool keep_colors = true;
  uint32_t texture_seed = 1;
};

// Throws IoError (missing/unreadable file), InputError "<file>: <what is wrong>" for malformed files,
// meshes that are not watertight ("not watertight: 5 open boundary edges"), non-manifold,
// inconsistently oriented or inward meshes (unless orient), zero volume, bad options.
Object import_mesh(const fs::path& file, const ImportOptions& options);

// Metres per unit for "m", "cm", "mm", "in"; throws InputError for anything else.
double units_to_metres(const std::string& units);

}  // namespace pong::datasets
