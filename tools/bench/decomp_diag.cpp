// pong_decomp_diag: one run of our convex decomposition on a builtin object, with its stage times, the
// process CPU time, the metrics and every piece's own outside distance, box, leaf count and the
// concavity it was judged on (JSON on stdout). A dev
// tool for finding which piece misses a target and what a setting costs; the benchmark
// (pong_bench_surface BM_Decompose) gives the table rows.
//
//   pong_decomp_diag OBJECT FACES [--pieces 16] [--directions 256] [--exact-points 1024] [--cut-parts 0] [--concavity 0.005]
//                    [--voxels 48] [--outside-limit 0.02] [--proxy-faces 0] [--cache DIR]
//
// OBJECT may also be a mesh file (a name with a dot: .ply, .obj, .off), decomposed as read (FACES unused).
// FACES: the builtin object decimated to about that many triangles (resolution 64 below 50,000, the
// full-resolution generator above, as the benchmark builds them). --cache DIR keeps the generated mesh
// as DIR/OBJECT_FACES.ply (a 100k-triangle object takes minutes to generate).
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <string>
#include <algorithm>

#include "datasets/core/error.h"
#include "datasets/core/json_io.h"
#include "datasets/mesh_io.h"
#include "datasets/object.h"
#include "surface/concavity_decomposition.h"
#include "surface/convex_decomposition.h"

using namespace pong;
using namespace pong::surface;
namespace fs = std::filesystem;

namespace {

const char* kUsage =
    "usage: pong_decomp_diag OBJECT FACES [--pieces N] [--directions K] [--exact-points E] [--cut-parts P] [--concavity C]\n"
    "                        [--voxels V] [--outside-limit L] [--proxy-faces F] [--cache DIR]\n"
    "OBJECT: a builtin object, or a mesh file (.ply / .obj / .off; FACES is then unused)\n";

TriangleMesh object_mesh(const std::string& name, int faces, const std::string& cache) {
  if (name.find('.') != std::string::npos) return datasets::read_mesh(name);  // a mesh file (FACES unused)
  const fs::path file = cache.empty() ? fs::path() : fs::path(cache) / (name + "_" + std::to_string(faces) + ".ply");
  if (!cache.empty() && fs::exists(file)) return datasets::read_mesh(file);
  datasets::BuiltinOptions bo;
  bo.resolution = faces >= 50000 ? 0 : 64;
  bo.target_faces = faces;
  TriangleMesh mesh = datasets::make_builtin_object(name, bo).mesh;
  if (!cache.empty()) {
    fs::create_directories(cache);
    datasets::write_ply(mesh, file);
  }
  return mesh;
}

Json box_mm(const TriangleMesh& m) {
  const Eigen::Vector3d lo = 1e3 * m.bbox_min(), hi = 1e3 * m.bbox_max();
  return {{lo.x(), lo.y(), lo.z()}, {hi.x(), hi.y(), hi.z()}};
}

int run(int argc, char** argv) {
  if (argc < 3 || std::string(argv[1]) == "--help") {
    std::cout << kUsage;
    return argc < 3 ? 2 : 0;
  }
  const std::string name = argv[1];
  const int faces = std::stoi(argv[2]);
  ConcavityOptions o;
  std::string cache;
  for (int i = 3; i < argc; i += 2) {
    const std::string key = argv[i];
    if (i + 1 >= argc) throw InputError("pong_decomp_diag: " + key + " needs a value");
    const std::string value = argv[i + 1];
    if (key == "--pieces") o.max_pieces = std::stoi(value);
    else if (key == "--directions") o.merge_directions = std::stoi(value);
    else if (key == "--exact-points") o.merge_exact_points = std::stoi(value);
    else if (key == "--cut-parts") o.max_cut_parts = std::stoi(value);
    else if (key == "--concavity") o.concavity = std::stod(value);
    else if (key == "--voxels") o.voxels = std::stoi(value);
    else if (key == "--outside-limit") o.outside_limit = std::stod(value);
    else if (key == "--proxy-faces") o.proxy_faces = std::stoll(value);
    else if (key == "--cache") cache = value;
    else throw InputError("pong_decomp_diag: unknown option " + key);
  }
  const TriangleMesh mesh = object_mesh(name, faces, cache);
  double wall = 0;
  ConcavityStats st;
  const std::clock_t c0 = std::clock();
  const std::vector<ConvexPiece> pieces = decompose_concavity(mesh, o, &wall, &st);
  const double cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;  // the process's CPU time, all threads
  std::cerr << "decomposed " << name << ": " << pieces.size() << " pieces, wall " << wall << " s, process CPU " << cpu << " s, "
            << st.to_json().dump() << "\n";  // before the metrics, which take longer on a fine mesh
  const DecompositionMetrics m = decomposition_metrics(mesh, pieces);
  Json out = {{"object", name},          {"triangles", mesh.num_faces()}, {"wall_s", wall},   {"process_cpu_s", cpu},
              {"stats", st.to_json()},   {"metrics", m.to_json()},        {"mesh_box_mm", box_mm(mesh)}};
  const datasets::GroundTruthSurface gt(mesh);
  Json list = Json::array();
  for (size_t i = 0; i < pieces.size(); ++i) {
    const ConvexPiece& p = pieces[i];
    list.push_back({{"vertices", p.mesh.num_vertices()},
                    {"leaves", st.piece_leaves[i]},
                    {"judged_concavity_pct_of_diagonal", 100 * st.piece_concavity_m[i] / m.diagonal_m},
                    {"volume_m3", p.volume_m3},
                    {"outside_pct_of_diagonal", surface::outside_pct(gt, m.diagonal_m, {p})},
                    {"box_mm", box_mm(p.mesh)}});
  }
  out["pieces"] = list;
  std::cout << out.dump(1) << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "pong_decomp_diag: " << e.what() << "\n";
    return 1;
  }
}
