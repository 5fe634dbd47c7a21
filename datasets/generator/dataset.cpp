#include "datasets/generator/dataset.h"

#include <chrono>
#include <cstdio>
#include <set>

#include "datasets/core/error.h"
#include "datasets/core/files.h"
#include "datasets/core/random.h"
#include "datasets/object.h"

namespace pong::datasets {
namespace {

uint64_t hash_string(const std::string& s) {
  uint64_t h = 0xcbf29ce484222325ULL;  // FNV-1a, then mixed
  for (unsigned char c : s) h = (h ^ c) * 0x100000001b3ULL;
  return mix64(h);
}

bool valid_name(const std::string& s) {
  if (s.empty() || s == "." || s == "..") return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.')) return false;
  return true;
}

ManifestCapture read_capture_entry(const JsonReader& r) {
  ManifestCapture c;
  c.name = r.at("name").string();
  if (!valid_name(c.name)) r.at("name").fail("use letters, digits, '_', '-' or '.'");
  c.settings = r.raw();
  c.options = capture::synthetic_options_from_json(r, {}, {"name"});
  return c;
}

}  // namespace

uint64_t item_seed(uint64_t manifest_seed, const std::string& object, const std::string& capture) {
  return mix64(manifest_seed ^ hash_string(object) ^ mix64(hash_string(capture) + 1));
}

Manifest read_manifest(const fs::path& file) {
  const auto r = JsonReader::from_file(file);
  if (r.string_or("format", "") != "pong-dataset") r.fail("format: expected \"pong-dataset\"");
  Manifest m;
  m.file = file;
  m.name = r.at("name").string();
  m.seed = r.has("seed") ? static_cast<uint64_t>(r.at("seed").integer()) : 0;
  std::set<std::string> names;
  for (const auto& item : r.at("objects").items()) {
    ManifestObject o;
    if (item.raw().is_string()) {
      o.name = o.source = item.string();
    } else {
      o.name = item.at("name").string();
      o.source = item.string_or("source", o.name);
      if (item.has("resolution")) o.resolution = static_cast<int>(item.at("resolution").integer());
    }
    if (!valid_name(o.name)) item.fail("object name '" + o.name + "': use letters, digits, '_', '-' or '.'");
    if (!names.insert(o.name).second) item.fail("duplicate object name '" + o.name + "'");
    // A source that is not a builtin is a folder relative to the manifest.
    const auto builtins = builtin_object_names();
    if (std::find(builtins.begin(), builtins.end(), o.source) == builtins.end() && fs::path(o.source).is_relative())
      o.source = (file.parent_path() / o.source).string();
    m.objects.push_back(o);
  }
  if (m.objects.empty()) r.at("objects").fail("no objects");
  names.clear();
  for (const auto& item : r.at("captures").items()) {
    m.captures.push_back(read_capture_entry(item));
    if (!names.insert(m.captures.back().name).second) item.fail("duplicate capture name");
  }
  if (m.captures.empty()) r.at("captures").fail("no captures");
  return m;
}

std::vector<ItemRecord> generate_dataset(const Manifest& manifest, const fs::path& out, const GenerateOptions& options) {
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw IoError(out.string() + ": cannot create the dataset folder: " + ec.message());
  for (const auto& name : options.only) {
    bool found = false;
    for (const auto& o : manifest.objects) found |= o.name == name;
    if (!found) throw InputError(manifest.file.string() + ": objects: no object named '" + name + "'");
  }
  std::vector<ItemRecord> records;
  for (const auto& obj : manifest.objects) {
    if (!options.only.empty() && std::find(options.only.begin(), options.only.end(), obj.name) == options.only.end())
      continue;
    // One object build serves all its captures; a failure fails every capture of the object.
    std::optional<Object> object;
    std::string object_error;
    const fs::path object_dir = out / "objects" / obj.name;
    auto get_object = [&]() -> const Object* {
      if (object) return &*object;
      if (!object_error.empty()) return nullptr;
      try {
        if (!options.force && fs::exists(object_dir / "object.json")) {
          object = load_object(object_dir);
        } else {
          if (!options.quiet) std::fprintf(stderr, "[dataset] building object %s\n", obj.name.c_str());
          BuiltinOptions bo;
          bo.resolution = obj.resolution;
          object = resolve_object(obj.source, bo);
          object->name = obj.name;
          save_object(*object, object_dir);
        }
      } catch (const Error& e) {
        object_error = e.what();
        return nullptr;
      }
      return &*object;
    };
    for (const auto& cap : manifest.captures) {
      ItemRecord rec;
      rec.object = obj.name;
      rec.capture = cap.name;
      rec.seed = item_seed(manifest.seed, obj.name, cap.name);
      const fs::path dir = out / "captures" / obj.name / cap.name;
      const auto t0 = std::chrono::steady_clock::now();
      // Done before with the same seed and settings?
      if (!options.force && fs::exists(dir / "synthetic.json")) {
        try {
          const auto meta = JsonReader::from_file(dir / "dataset_item.json");
          if (static_cast<uint64_t>(meta.at("seed").integer()) == rec.seed && meta.at("settings").raw() == cap.settings) {
            rec.status = "skipped";
            records.push_back(rec);
            continue;
          }
        } catch (const Error&) {
          // No or unreadable record: regenerate.
        }
      }
      try {
        const Object* o = get_object();
        if (!o) throw InputError("object '" + obj.name + "': " + object_error);
        auto opts = cap.options;
        opts.seed = rec.seed;
        opts.quiet = options.quiet;
        if (!options.quiet)
          std::fprintf(stderr, "[dataset] rendering %s / %s (%d views)\n", obj.name.c_str(), cap.name.c_str(),
                       opts.plan.views);
        capture::render_synthetic_capture(*o, opts, dir);
        write_json_atomic(dir / "dataset_item.json",
                          {{"object", obj.name}, {"capture", cap.name}, {"seed", rec.seed}, {"settings", cap.settings}});
        rec.status = "done";
      } catch (const Error& e) {
        rec.status = "failed";
        rec.reason = e.what();
        if (!options.quiet) std::fprintf(stderr, "[dataset] %s / %s failed: %s\n", obj.name.c_str(), cap.name.c_str(), e.what());
      }
      rec.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      records.push_back(rec);
    }
  }
  Json items = Json::array();
  for (const auto& r : records)
    items.push_back({{"object", r.object}, {"capture", r.capture}, {"status", r.status}, {"reason", r.reason},
                     {"seed", r.seed}, {"seconds", r.seconds}});
  Json objects = Json::array();
  for (const auto& o : manifest.objects) objects.push_back({{"name", o.name}, {"source", o.source}, {"resolution", o.resolution}});
  Json captures = Json::array();
  for (const auto& c : manifest.captures) captures.push_back(c.settings);
  write_json_atomic(out / "dataset.json", {{"format", "pong-dataset-index"},
                                           {"version", 1},
                                           {"name", manifest.name},
                                           {"seed", manifest.seed},
                                           {"manifest", manifest.file.string()},
                                           {"objects", objects},
                                           {"captures", captures},
                                           {"items", items}});
  return records;
}

}  // namespace pong::datasets
