// throwaway diagnostics (not committed)
#include <cstdio>
#include <cstdlib>
#include <string>
#include <ctime>
#include "datasets/object.h"
#include "datasets/mesh_io.h"
#include <filesystem>
#include "surface/concavity_decomposition.h"
#include "surface/convex_decomposition.h"
using namespace pong;
using namespace pong::surface;
int main(int argc, char** argv) {
  std::string name = argv[1];
  int faces = std::atoi(argv[2]);
  ConcavityOptions o;
  o.max_pieces = argc > 3 ? std::atoi(argv[3]) : 16;
  if (argc > 4) o.max_cut_parts = std::atoi(argv[4]);
  if (argc > 5) o.concavity = std::atof(argv[5]);
  if (argc > 6) o.voxels = std::atoi(argv[6]);
  datasets::BuiltinOptions bo;
  bo.resolution = faces >= 50000 ? 0 : 64;
  bo.target_faces = faces;
  const std::string cache = "/tmp/decomp6_" + name + "_" + std::to_string(faces) + ".ply";
  TriangleMesh mesh;
  if (std::filesystem::exists(cache)) mesh = datasets::read_mesh(cache);
  else { mesh = datasets::make_builtin_object(name, bo).mesh; datasets::write_ply(mesh, cache); }
  double secs = 0;
  ConcavityStats st;
  std::clock_t c0 = std::clock();
  auto pieces = decompose_concavity(mesh, o, &secs, &st);
  double cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
  std::printf("decomposed: wall %.2f s, process cpu %.2f s, %zu pieces %s\n", secs, cpu, pieces.size(), st.to_json().dump().c_str());
  std::fflush(stdout);
  auto m = decomposition_metrics(mesh, pieces);
  std::printf("%s faces=%lld pieces=%d excess=%.2f%% missing=%.2f%% uncov=%.3g outside=%.2f wall=%.2f cpu=%.2f meshvol=%.4g\n", name.c_str(),
              (long long)mesh.num_faces(), m.pieces, 100 * m.excess_volume, 100 * m.missing_volume, m.uncovered_pct, m.outside_pct, secs, cpu, m.mesh_volume_m3);
  { Eigen::Vector3d lo = mesh.bbox_min(), hi = mesh.bbox_max(); std::printf("  mesh box [%.1f %.1f %.1f]-[%.1f %.1f %.1f] mm diag %.1f mm\n", 1e3*lo.x(),1e3*lo.y(),1e3*lo.z(),1e3*hi.x(),1e3*hi.y(),1e3*hi.z(), 1e3*(hi-lo).norm()); }
  std::printf("  %s\n", st.to_json().dump().c_str());
  for (size_t i = 0; i < pieces.size() && faces < 50000; ++i) {
    auto mi = decomposition_metrics(mesh, {pieces[i]});
    Eigen::Vector3d lo = pieces[i].mesh.bbox_min(), hi = pieces[i].mesh.bbox_max();
    std::printf("  piece %zu verts %lld vol %.3g outside %.2f box [%.1f %.1f %.1f]-[%.1f %.1f %.1f] mm\n", i, (long long)pieces[i].mesh.num_vertices(), pieces[i].volume_m3, mi.outside_pct, 1e3*lo.x(),1e3*lo.y(),1e3*lo.z(),1e3*hi.x(),1e3*hi.y(),1e3*hi.z());
  }
}
