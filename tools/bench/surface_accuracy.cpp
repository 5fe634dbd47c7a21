// pong_bench_surface_accuracy: where the surface stage's error against ground truth comes from
// (issue 5: Chamfer <= 0.5% of the diagonal, median normal error <= 3 deg). For each
// OBJECT=RUN_DIR (RUN_DIR holding capture/ and fit/ from `pong capture render` + `pong reconstruct
// fit`) it meshes two density grids through the same path as `pong surface extract`
// (extract.h choose_density_surface + marching_cubes.h extract_mesh):
//   fit            the reconstruct stage's grid;
//   truth_density  the floor: the ground-truth object turned into a density on the fit's grid
//                  points (same origin, spacing, dims): rho = D clamp(1/2 - sdf / h, 0, 1), the box
//                  filter of a plane over one voxel h, D = the fit's 99.5th-percentile density.
//                  Errors left here belong to the extraction (smoothing, level, faceting), not the fit.
// and prints one JSON document: per variant the mesh_compare.h figures plus a breakdown of the
// test samples (the ones compare_meshes draws):
//   signed distance to the truth (m; < 0 inside): mean (bias: the level) and spread (std, p05, p95:
//   bumps); normal error with the mesh's face normals and with the implicit surface's gradient
//   normal at the same point; both split by visibility of the closest truth point (how many
//   capture views see it, from the capture's depth maps: cup interiors see few) and by the truth's
//   curvature there (max |kappa| of the truth SDF, mesh_sdf_surface.h).
// Reference samples are split by visibility too (completeness: what the cameras never saw).
//   pong_bench_surface_accuracy [--samples N] [--smoothing M] [--variants fit,fit_raw,truth_density,truth_raw] teacup=X/teacup ...
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <tbb/parallel_for.h>

#include "capture/image.h"
#include "capture/transforms.h"
#include "datasets/core/error.h"
#include "datasets/mesh_io.h"
#include "datasets/object.h"
#include "reconstruct/grid_io.h"
#include "surface/density_surface.h"
#include "surface/extract.h"
#include "surface/marching_cubes.h"
#include "surface/mesh_compare.h"
#include "surface/mesh_sdf_surface.h"

using namespace pong;
using namespace pong::surface;
using Eigen::Vector3d;
namespace fs = std::filesystem;

namespace {

double deg(double c) { return std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / std::numbers::pi; }

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  const size_t i = std::min(v.size() - 1, size_t(q * double(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + long(i), v.end());
  return v[i];
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? NAN : s / double(v.size());
}

double stddev(const std::vector<double>& v) {
  const double m = mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return v.size() < 2 ? NAN : std::sqrt(s / double(v.size() - 1));
}

// How many capture views see point p: it projects inside the image and the view's depth there
// matches its own depth within `tol` (the capture's depth maps are of the true object).
struct Visibility {
  struct View {
    Eigen::Matrix4d w2c;  // world -> OpenCV camera
    capture::Intrinsics k;
    capture::ImageU16 depth;
  };
  std::vector<View> views;
  double unit = 1e-4, tol = 2e-3;

  explicit Visibility(const capture::Capture& c) : unit(c.depth_unit_scale * c.metres_per_unit) {
    for (const auto& f : c.frames) {
      if (!f.depth_path) continue;
      views.push_back({f.c2w_cv().inverse(), f.intrinsics, capture::read_image_u16(*f.depth_path)});
    }
  }
  int count(const Vector3d& p) const {
    int n = 0;
    for (const View& v : views) {
      const Eigen::Vector4d q = v.w2c * p.homogeneous();
      if (q.z() <= 0) continue;
      const int u = int(std::floor(v.k.fx * q.x() / q.z() + v.k.cx)), w = int(std::floor(v.k.fy * q.y() / q.z() + v.k.cy));
      if (u < 0 || w < 0 || u >= v.depth.width || w >= v.depth.height) continue;
      const double d = v.depth.at(u, w) * unit;
      if (d > 0 && std::abs(d - q.z()) < tol) ++n;
    }
    return n;
  }
};

struct Bins {
  std::string name;
  std::vector<double> edges;  // bin b: [edges[b], edges[b+1])
  int of(double x) const {
    for (size_t b = 0; b + 1 < edges.size(); ++b)
      if (x < edges[b + 1]) return int(b);
    return int(edges.size()) - 2;
  }
};

// Per-bin summary of the test samples: share, normal errors (face / implicit), distances.
Json split(const Bins& bins, const std::vector<double>& key, const std::vector<double>& face_err,
           const std::vector<double>& implicit_err, const std::vector<double>& signed_d) {
  const int nb = int(bins.edges.size()) - 1;
  std::vector<std::vector<double>> fe(nb), ie(nb), sd(nb), ad(nb);
  for (size_t i = 0; i < key.size(); ++i) {
    const int b = bins.of(key[i]);
    fe[b].push_back(face_err[i]);
    ie[b].push_back(implicit_err[i]);
    sd[b].push_back(signed_d[i]);
    ad[b].push_back(std::abs(signed_d[i]));
  }
  Json out = Json::array();
  for (int b = 0; b < nb; ++b)
    out.push_back({{bins.name, {bins.edges[b], bins.edges[b + 1]}},
                   {"share", double(fe[b].size()) / double(key.size())},
                   {"normal_error_median_deg", quantile(fe[b], 0.5)},
                   {"implicit_normal_error_median_deg", quantile(ie[b], 0.5)},
                   {"signed_distance_mean_m", mean(sd[b])},
                   {"distance_mean_m", mean(ad[b])}});
  return out;
}

struct Truth {
  datasets::Object object;
  std::unique_ptr<datasets::GroundTruthSurface> exact;
  std::unique_ptr<MeshSdfSurface> smooth;  // for curvature
};

Json analyse(const TriangleMesh& mesh, const ImplicitSurface& implicit, const Truth& truth, const Visibility& vis,
             const MeshCompareOptions& co, const std::string& dump) {
  Json j = compare_meshes(mesh, truth.object.mesh, co).to_json();
  std::vector<int> faces;
  const std::vector<Vector3d> ts = sample_mesh_surface(mesh, co.samples, co.seed, &faces);
  const size_t n = ts.size();
  std::vector<double> sd(n), fe(n), ie(n), seen(n), kap(n);
  tbb::parallel_for(size_t(0), n, [&](size_t i) {
    const auto q = truth.exact->query(ts[i]);
    sd[i] = q.signed_distance;
    const Vector3d a = mesh.vertices.row(mesh.faces(faces[i], 0)), b = mesh.vertices.row(mesh.faces(faces[i], 1)),
                   c = mesh.vertices.row(mesh.faces(faces[i], 2));
    fe[i] = deg((b - a).cross(c - a).normalized().dot(q.normal));
    const Vector3d g = implicit.gradient(ts[i]);
    ie[i] = g.squaredNorm() > 0 ? deg(g.normalized().dot(q.normal)) : 180.0;
    seen[i] = vis.count(q.closest_point);
    try {
      const Curvature cv = truth.smooth->point(q.closest_point).curvature;
      kap[i] = std::max(std::abs(cv.kappa1), std::abs(cv.kappa2));
    } catch (const Error&) {
      kap[i] = 1e9;
    }
  });
  j["implicit_normal_error_median_deg"] = quantile(ie, 0.5);
  j["signed_distance"] = {{"mean_m", mean(sd)}, {"median_m", quantile(sd, 0.5)}, {"std_m", stddev(sd)},
                          {"p05_m", quantile(sd, 0.05)}, {"p95_m", quantile(sd, 0.95)}};
  j["by_visibility"] = split({"views", {0, 1, 4, 16, 1e9}}, seen, fe, ie, sd);
  j["by_truth_curvature"] = split({"max_abs_kappa_per_m", {0, 20, 60, 200, 1e12}}, kap, fe, ie, sd);
  // Completeness by visibility: reference samples' distance to the mesh.
  const std::vector<Vector3d> rs = sample_mesh_surface(truth.object.mesh, co.samples, co.seed ^ 0x5bd1e995ULL);
  const datasets::GroundTruthSurface test_surface(mesh);
  std::vector<double> rd(rs.size()), rv(rs.size());
  tbb::parallel_for(size_t(0), rs.size(), [&](size_t i) {
    rd[i] = (rs[i] - test_surface.closest_point(rs[i])).norm();
    rv[i] = vis.count(rs[i]);
  });
  const Bins vb{"views", {0, 1, 4, 16, 1e9}};
  Json comp = Json::array();
  for (size_t b = 0; b + 1 < vb.edges.size(); ++b) {
    std::vector<double> d;
    for (size_t i = 0; i < rs.size(); ++i)
      if (vb.of(rv[i]) == int(b)) d.push_back(rd[i]);
    const double within = double(std::count_if(d.begin(), d.end(), [](double x) { return x <= 1e-3; }));
    comp.push_back({{"views", {vb.edges[b], vb.edges[b + 1]}}, {"share", double(d.size()) / double(rs.size())},
                    {"distance_mean_m", mean(d)}, {"recall_1mm", d.empty() ? NAN : within / double(d.size())}});
  }
  j["reference_by_visibility"] = comp;
  if (!dump.empty()) {
    // Per test sample: position, signed distance to the truth, face normal error, views, truth kappa.
    FILE* f = std::fopen(dump.c_str(), "w");
    if (!f) throw IoError("cannot write " + dump);
    std::fprintf(f, "x,y,z,signed_distance,normal_error_deg,implicit_normal_error_deg,views,kappa\n");
    for (size_t i = 0; i < n; ++i)
      std::fprintf(f, "%.6g,%.6g,%.6g,%.6g,%.4g,%.4g,%g,%.4g\n", ts[i].x(), ts[i].y(), ts[i].z(), sd[i], fe[i], ie[i], seen[i], kap[i]);
    std::fclose(f);
  }
  return j;
}

ScalarGrid truth_density(const ScalarGrid& like, const datasets::GroundTruthSurface& exact, double peak) {
  ScalarGrid g = like;
  tbb::parallel_for(0, g.dims.x(), [&](int i) {
    for (int jj = 0; jj < g.dims.y(); ++jj)
      for (int k = 0; k < g.dims.z(); ++k)
        g.values[g.index(i, jj, k)] =
            peak * std::clamp(0.5 - exact.signed_distance(g.position(i, jj, k)) / g.spacing, 0.0, 1.0);
  });
  return g;
}

// An ideal post-activation fit's raw field: a linear ramp across the true surface (4 per voxel),
// clamped to the fit's empty-space and interior values.
ScalarGrid truth_raw(const ScalarGrid& like, const datasets::GroundTruthSurface& exact) {
  ScalarGrid g = like;
  tbb::parallel_for(0, g.dims.x(), [&](int i) {
    for (int jj = 0; jj < g.dims.y(); ++jj)
      for (int k = 0; k < g.dims.z(); ++k)
        g.values[g.index(i, jj, k)] = std::clamp(-4 * exact.signed_distance(g.position(i, jj, k)) / g.spacing, -12.0, 8.0);
  });
  return g;
}

Json run_variant(const std::string& variant, const ScalarGrid& samples, double density_scale, DensityField field,
                 const capture::Capture& cap, const Truth& truth, const Visibility& vis, ExtractOptions eo,
                 const MeshCompareOptions& co, const std::string& dump_dir) {
  eo.field = field;
  DensityChoice dc = choose_density_surface(samples, density_scale, eo, &cap);
  MeshStats st;
  const TriangleMesh mesh =
      extract_mesh(dc.surface->smoothed_density(), dc.field_level, true, MeshOptions{}, dc.surface.get(), &st);
  Json j = analyse(mesh, *dc.surface, truth, vis, co, dump_dir.empty() ? "" : dump_dir + "/" + variant + ".csv");
  if (!dump_dir.empty()) datasets::write_ply(mesh, fs::path(dump_dir) / (variant + ".ply"));
  j["variant"] = variant;
  j["level"] = dc.level.level;
  j["field"] = density_field_name(field);
  j["field_level"] = dc.field_level;
  j["void_radius_voxels"] = dc.voids.radius_voxels;
  j["void_filled_points"] = dc.voids.filled_points;
  j["level_method"] = level_method_name(dc.level.method);
  j["silhouette_iou"] = dc.level.silhouette_iou;
  j["smoothing_m"] = dc.surface->smoothing_m();
  j["faces"] = st.faces;
  j["watertight"] = st.watertight;
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  MeshCompareOptions co;
  co.samples = 50000;
  ExtractOptions eo;
  std::string dump;  // --dump DIR: per-sample CSV per variant
  std::vector<std::string> variants = {"fit", "fit_raw", "truth_density", "truth_raw"}, runs;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--samples" && i + 1 < argc) co.samples = std::stoi(argv[++i]);
    else if (a == "--dump" && i + 1 < argc) dump = argv[++i];
    else if (a == "--void-radius" && i + 1 < argc) eo.void_radius_voxels = std::stoi(argv[++i]);
    else if (a == "--smoothing" && i + 1 < argc) eo.smoothing_m = std::stod(argv[++i]);
    else if (a == "--variants" && i + 1 < argc) {
      variants.clear();
      std::stringstream ss(argv[++i]);
      for (std::string v; std::getline(ss, v, ',');) variants.push_back(v);
    } else if (a == "--help" || a == "-h") {
      std::printf("usage: %s [--samples N] [--smoothing M] [--variants fit,fit_raw,truth_density,truth_raw] OBJECT=RUN_DIR ...\n", argv[0]);
      return 0;
    } else runs.push_back(a);
  }
  try {
    if (runs.empty()) throw InputError("give at least one OBJECT=RUN_DIR (RUN_DIR with capture/ and fit/)");
    Json out = Json::array();
    for (const std::string& r : runs) {
      const size_t eq = r.find('=');
      if (eq == std::string::npos) throw InputError("'" + r + "': expected OBJECT=RUN_DIR");
      const std::string name = r.substr(0, eq);
      const fs::path dir = r.substr(eq + 1);
      Truth truth;
      truth.object = datasets::resolve_object(name, datasets::BuiltinOptions{});
      truth.exact = std::make_unique<datasets::GroundTruthSurface>(truth.object.mesh);
      truth.smooth = std::make_unique<MeshSdfSurface>(truth.object.mesh);
      const capture::Capture cap = capture::read_capture(dir / "capture");
      const Visibility vis(cap);
      const reconstruct::GridFile gf = reconstruct::read_grid(dir / "fit");
      const ScalarGrid samples = density_samples(gf.grid, gf.metres_per_unit);
      Json obj = {{"object", name}, {"dims", {gf.grid.dims.x(), gf.grid.dims.y(), gf.grid.dims.z()}},
                  {"voxel_m", samples.spacing}, {"views_with_depth", vis.views.size()}};
      const double scale = gf.grid.density_scale;
      for (const std::string& v : variants) {
        if (v == "fit") {
          obj["variants"].push_back(run_variant(v, samples, scale, DensityField::kActivated, cap, truth, vis, eo, co, dump));
        } else if (v == "fit_raw") {
          const ScalarGrid raw = raw_density_samples(gf.grid, gf.metres_per_unit);
          obj["variants"].push_back(run_variant(v, raw, scale, DensityField::kRaw, cap, truth, vis, eo, co, dump));
        } else if (v == "truth_density") {
          const double peak = std::max(1e-9, [&] {
            std::vector<double> s = samples.values;
            return quantile(std::move(s), 0.995);
          }());
          obj["variants"].push_back(run_variant(v, truth_density(samples, *truth.exact, peak), scale,
                                                DensityField::kActivated, cap, truth, vis, eo, co, dump));
        } else if (v == "truth_raw") {
          obj["variants"].push_back(
              run_variant(v, truth_raw(samples, *truth.exact), scale, DensityField::kRaw, cap, truth, vis, eo, co, dump));
        } else {
          throw InputError("--variants: unknown variant '" + v + "' (fit, fit_raw, truth_density, truth_raw)");
        }
        std::fprintf(stderr, "%s %s done\n", name.c_str(), v.c_str());
      }
      out.push_back(obj);
    }
    std::printf("%s\n", out.dump(1).c_str());
  } catch (const Error& e) {
    std::fprintf(stderr, "pong_bench_surface_accuracy: error: %s\n", e.what());
    return 2;
  }
  return 0;
}
