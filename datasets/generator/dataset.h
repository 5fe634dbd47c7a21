// Dataset generation: objects x captures, described by one manifest file, deterministic by seed.
//
// Manifest (JSON):
//   {"format": "pong-dataset", "version": 1, "name": "sim5", "seed": 0,
//    "objects": ["teacup", {"name": "bear", "source": "objects/bear", "resolution": 200}, ...],
//    "captures": [{"name": "ring64", "views": 64, "size": [200, 200], "elevations_deg": [10, 30, 50, 70],
//                  "fov_deg": 35, "fill": 0.75, "spp": 4, "table": true, "shadows": true,
//                  "image_noise": 0, "pose_noise_rot_deg": 0, "pose_noise_trans_m": 0}]}
// An object entry is a builtin name or {"name", "source" (builtin name or object folder, relative
// paths are relative to the manifest), "resolution" (builtins)}. Every capture field but "name" is
// optional (defaults as in capture/synthetic.h).
//
// Output folder:
//   <out>/dataset.json                 the resolved manifest + one record per item (status, seed, timings)
//   <out>/objects/<object>/            object folders (datasets/object.h)
//   <out>/captures/<object>/<capture>/ capture folders (capture/synthetic.h)
//
// The seed of item (object, capture) is a hash of (manifest seed, object name, capture name): it does
// not depend on the order of the manifest or on which items are generated. Items already generated
// with the same seed and settings are skipped (re-running resumes); an item that fails is recorded
// with its reason and the others carry on.
//
// Library layering: this generator composes pong_datasets and pong_capture, so it is its own library
// (pong_dataset_generator) above both; pong_datasets itself does not depend on capture.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "capture/synthetic.h"
#include "datasets/core/json_io.h"

namespace pong::datasets {

namespace fs = std::filesystem;

struct ManifestObject {
  std::string name;      // folder name in the dataset
  std::string source;    // builtin name or object folder (resolved)
  int resolution = 0;    // builtins: grid resolution (0 = default)
};

struct ManifestCapture {
  std::string name;
  capture::SyntheticOptions options;
  Json settings;         // the capture entry as given, for the record
};

struct Manifest {
  std::string name;
  uint64_t seed = 0;
  std::vector<ManifestObject> objects;
  std::vector<ManifestCapture> captures;
  fs::path file;
};

// Throws InputError naming the manifest file and field.
Manifest read_manifest(const fs::path& file);

// The seed of one (object, capture) item.
uint64_t item_seed(uint64_t manifest_seed, const std::string& object, const std::string& capture);

struct GenerateOptions {
  bool force = false;                 // regenerate items that are already done
  std::vector<std::string> only;      // restrict to these object names (empty = all)
  bool quiet = false;
};

struct ItemRecord {
  std::string object, capture;
  std::string status;                 // "done", "skipped" (already done), "failed"
  std::string reason;                 // why it failed
  uint64_t seed = 0;
  double seconds = 0;
};

// Generates the dataset into `out`; returns one record per item. Only errors about the manifest or
// the output folder itself are thrown; failures of single items are recorded.
std::vector<ItemRecord> generate_dataset(const Manifest& manifest, const fs::path& out, const GenerateOptions& options);

}  // namespace pong::datasets
