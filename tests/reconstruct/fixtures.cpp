#include "tests/reconstruct/fixtures.h"

#include <unistd.h>

#include <atomic>
#include <map>
#include <mutex>

#include "capture/synthetic.h"
#include "datasets/object.h"

namespace pong::reconstruct::testing {

fs::path temp_dir(const std::string& name) {
  static std::atomic<int> counter{0};
  const fs::path p = fs::temp_directory_path() /
                     ("pong_reconstruct_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + "_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

fs::path tiny_capture(const std::string& object, int views, int size, bool depth) {
  static std::mutex mu;
  static std::map<std::string, fs::path> cache;
  std::lock_guard lock(mu);
  const std::string key = object + "_" + std::to_string(views) + "_" + std::to_string(size) + (depth ? "_depth" : "");
  if (auto it = cache.find(key); it != cache.end()) return it->second;
  datasets::BuiltinOptions bo;
  bo.resolution = 48;
  const datasets::Object obj = datasets::make_builtin_object(object, bo);
  capture::SyntheticOptions o;
  o.plan.views = views;
  o.plan.width = o.plan.height = size;
  o.render.table = false;
  o.render.samples_per_pixel = 4;
  o.write_depth = depth;
  o.write_normals = false;
  o.quiet = true;
  const fs::path dir = temp_dir("capture_" + key) / "capture";
  capture::render_synthetic_capture(obj, o, dir);
  cache[key] = dir;
  return dir;
}

FitOptions fast_options(int cells) {
  FitOptions o;
  o.resolution = cells;
  o.levels = 2;
  o.rays = {4096, 8192};
  o.solves = {2, 2};
  o.iterations = {25, 25};
  o.quiet = true;
  o.threads = 2;
  return o;
}

}  // namespace pong::reconstruct::testing
