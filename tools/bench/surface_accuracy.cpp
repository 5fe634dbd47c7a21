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
//   capture views see it, view_visibility.h: cup interiors see few) and by the truth's
//   curvature there (max |kappa| of the truth SDF, mesh_sdf_surface.h).
// Reference samples are split by visibility too (completeness: what the cameras never saw).
// The tail: a histogram of the signed distance, and each region's share of the Chamfer mean (test
// samples -> truth and truth samples -> mesh; regions by the truth's normal at the closest point:
// "bottom" = facing down within 1 mm of the object's lowest point, the face on the table that no
// camera sees; "down", "up" (|n_z| > 0.7), "side"), split by sign (inside / outside the truth).
// --screen "SPEC;SPEC;...": each base variant is meshed once per SPEC = method[,key=value...]
// (mesh_smoothing.h: none, windowed_sinc, cgal_shape, cgal_angle_area, bilateral_normal; keys
// iterations, passband, feature_edges, feature_angle, time_step, normal_iterations, radius, sigma_r,
// sigma = the density smoothing in m, sigma_vox = the same in voxels, void = the void-filling radius,
// support=1 = the support-plane cut, cavity=1|0 = the guided cavity filling on / off, guide = its guide
// sigma in voxels, opening = its guide opening radius, margin = its margin, table_margin = its slab above the table; enclosed_voids.h; the
// table closes the cavities only with support=1), all in one run:
//   pong_bench_surface_accuracy [--samples N] [--smoothing M] [--variants fit,fit_raw,truth_density,truth_raw]
//                               [--screen SPECS] teacup=X/teacup ...
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <tuple>
#include <array>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <tbb/parallel_for.h>

#include "capture/transforms.h"
#include "datasets/core/error.h"
#include "datasets/mesh_io.h"
#include "datasets/mesher.h"
#include "datasets/object.h"
#include "reconstruct/grid_io.h"
#include "surface/density_surface.h"
#include "surface/extract.h"
#include "surface/marching_cubes.h"
#include "surface/mesh_compare.h"
#include "surface/mesh_smoothing.h"
#include "surface/mesh_sdf_surface.h"
#include "surface/view_visibility.h"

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

// Region of a truth point by its outward normal (see the top of the file).
const char* region_of(const Vector3d& n, double z, double zmin) {
  if (n.z() < -0.7) return z < zmin + 1e-3 ? "bottom" : "down";
  return n.z() > 0.7 ? "up" : "side";
}

// Signed-distance histogram of the test samples and each region's share of the Chamfer mean:
// contribution = sum of distances in the region / (2 n), so the contributions add up to the Chamfer.
// Test samples (accuracy): region of the closest truth point, sign of their signed distance to the
// truth. Truth samples (completeness): region of the sample, sign "inside" when the mesh is inside
// the truth there (the truth point lies outside the mesh: a sunk face, an unseen bottom cut short).
struct Sample {
  std::string region;
  bool inside = false;
  double distance = 0;  // unsigned, m
};

Json tail(const std::vector<double>& sd, const std::vector<Sample>& test, const std::vector<Sample>& ref) {
  const std::vector<double> edges_mm = {-1e9, -5, -2, -1, -0.5, 0.5, 1, 2, 5, 1e9};
  std::vector<double> hist(edges_mm.size() - 1, 0);
  for (double d : sd) {
    for (size_t b = 0; b + 1 < edges_mm.size(); ++b)
      if (d * 1e3 < edges_mm[b + 1]) {
        hist[b] += 1.0 / double(sd.size());
        break;
      }
  }
  Json h = Json::array();
  for (size_t b = 0; b + 1 < edges_mm.size(); ++b) h.push_back({{"mm", {edges_mm[b], edges_mm[b + 1]}}, {"share", hist[b]}});
  auto contributions = [](const std::vector<Sample>& v) {
    std::map<std::string, std::array<double, 3>> m;  // key -> share, contribution, share beyond 2 mm
    for (const Sample& x : v) {
      auto& e = m[x.region + (x.inside ? "/inside" : "/outside")];
      e[0] += 1.0 / double(v.size());
      e[1] += x.distance / (2.0 * double(v.size()));
      if (x.distance > 2e-3) e[2] += 1.0 / double(v.size());
    }
    Json j = Json::object();
    for (const auto& [k, e] : m) j[k] = {{"share", e[0]}, {"chamfer_contribution_m", e[1]}, {"share_beyond_2mm", e[2]}};
    return j;
  };
  return {{"signed_distance_histogram", h}, {"accuracy_by_region", contributions(test)},
          {"completeness_by_region", contributions(ref)}};
}

Json analyse(const TriangleMesh& mesh, const ImplicitSurface& implicit, const Truth& truth, const ViewVisibility& vis,
             MeshCompareOptions co, const std::string& dump) {
  co.seen = vis.seen_test();
  Json j = compare_meshes(mesh, truth.object.mesh, co).to_json();
  std::vector<int> faces;
  const std::vector<Vector3d> ts = sample_mesh_surface(mesh, co.samples, co.seed, &faces);
  const size_t n = ts.size();
  std::vector<double> sd(n), fe(n), ie(n), seen(n), kap(n);
  const double zmin = truth.object.mesh.bbox_min().z();
  std::vector<Sample> test_regions(n);
  tbb::parallel_for(size_t(0), n, [&](size_t i) {
    const auto q = truth.exact->query(ts[i]);
    sd[i] = q.signed_distance;
    test_regions[i] = {region_of(q.normal, q.closest_point.z(), zmin), q.signed_distance < 0, std::abs(q.signed_distance)};
    const Vector3d a = mesh.vertices.row(mesh.faces(faces[i], 0)), b = mesh.vertices.row(mesh.faces(faces[i], 1)),
                   c = mesh.vertices.row(mesh.faces(faces[i], 2));
    fe[i] = deg((b - a).cross(c - a).normalized().dot(q.normal));
    const Vector3d g = implicit.gradient(ts[i]);
    ie[i] = g.squaredNorm() > 0 ? deg(g.normalized().dot(q.normal)) : 180.0;
    seen[i] = vis.views_seeing(q.closest_point, q.normal);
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
  std::vector<int> ref_faces;
  const std::vector<Vector3d> rs = sample_mesh_surface(truth.object.mesh, co.samples, co.seed ^ 0x5bd1e995ULL, &ref_faces);
  const datasets::GroundTruthSurface test_surface(mesh);
  std::vector<double> rd(rs.size()), rv(rs.size());
  std::vector<Sample> ref_regions(rs.size());
  const TriangleMesh& tm = truth.object.mesh;
  tbb::parallel_for(size_t(0), rs.size(), [&](size_t i) {
    const auto q = test_surface.query(rs[i]);
    rd[i] = std::abs(q.signed_distance);
    const Vector3d a = tm.vertices.row(tm.faces(ref_faces[i], 0)), b = tm.vertices.row(tm.faces(ref_faces[i], 1)),
                   c = tm.vertices.row(tm.faces(ref_faces[i], 2));
    const Vector3d normal = (b - a).cross(c - a).normalized();
    rv[i] = vis.views_seeing(rs[i], normal);
    ref_regions[i] = {region_of(normal, rs[i].z(), zmin), q.signed_distance > 0, rd[i]};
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
  j["tail"] = tail(sd, test_regions, ref_regions);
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

// One screened setting: the density smoothing (m; < 0: the extraction's default) and the mesh smoothing.
struct ScreenSpec {
  std::string label = "none";
  double sigma_m = -1;
  bool support = false;  // cut below the capture's table plane (support_plane.h)
  double sigma_voxels = -1;  // density smoothing in voxels of the fit (overrides sigma)
  int void_radius = -2;      // enclosed-void filling radius (-2: the extraction's default)
  int cavity = -1;           // guided cavity filling on (1) / off (0); < 0: the extraction's default
  double cavity_guide = -1;  // its guide sigma in voxels (< 0: the extraction's default)
  int cavity_margin = -1;    // its margin in voxels (< 0: the extraction's default)
  int cavity_opening = -1;   // its guide opening radius in voxels (< 0: the extraction's default)
  int cavity_table = -1;     // its table margin in voxels (< 0: the extraction's default)
  MeshSmoothingOptions mesh;
};

ScreenSpec parse_spec(const std::string& text) {
  ScreenSpec sp;
  sp.label = text;
  std::stringstream ss(text);
  std::string item;
  bool first = true;
  while (std::getline(ss, item, ',')) {
    if (first) {
      sp.mesh.method = parse_mesh_smoothing(item);
      first = false;
      continue;
    }
    const size_t eq = item.find('=');
    if (eq == std::string::npos) throw InputError("--screen: '" + item + "' in '" + text + "': expected key=value");
    const std::string k = item.substr(0, eq);
    const double v = std::stod(item.substr(eq + 1));
    if (k == "iterations") sp.mesh.iterations = int(v);
    else if (k == "passband") sp.mesh.passband = v;
    else if (k == "feature_edges") sp.mesh.feature_edges = v != 0;
    else if (k == "feature_angle") sp.mesh.feature_angle_deg = v;
    else if (k == "time_step") sp.mesh.time_step = v;
    else if (k == "normal_iterations") sp.mesh.normal_iterations = int(v);
    else if (k == "radius") sp.mesh.radius_m = v;
    else if (k == "sigma_r") sp.mesh.sigma_r = v;
    else if (k == "sigma") sp.sigma_m = v;
    else if (k == "support") sp.support = v != 0;
    else if (k == "sigma_vox") sp.sigma_voxels = v;
    else if (k == "void") sp.void_radius = int(v);
    else if (k == "cavity") sp.cavity = int(v);
    else if (k == "guide") sp.cavity_guide = v;
    else if (k == "margin") sp.cavity_margin = int(v);
    else if (k == "opening") sp.cavity_opening = int(v);
    else if (k == "table_margin") sp.cavity_table = int(v);
    else throw InputError("--screen: unknown key '" + k + "' in '" + text + "'");
  }
  sp.mesh.validate();
  return sp;
}

Json run_variant(const std::string& variant, const DensityChoice& dc, const ScreenSpec& spec, const Truth& truth,
                 const ViewVisibility& vis, const MeshCompareOptions& co, const std::string& dump_dir) {
  MeshStats st;
  MeshOptions mo;
  mo.smoothing = spec.mesh;
  const TriangleMesh mesh = extract_mesh(dc.surface->smoothed_density(), dc.field_level, true, mo, dc.surface.get(), &st);
  const std::string tag = spec.label == "none" ? variant : variant + "_" + spec.label;
  Json j = analyse(mesh, *dc.surface, truth, vis, co, dump_dir.empty() ? "" : dump_dir + "/" + tag + ".csv");
  if (!dump_dir.empty()) datasets::write_ply(mesh, fs::path(dump_dir) / (tag + ".ply"));
  j["variant"] = variant;
  j["screen"] = spec.label;
  j["mesh_smoothing"] = spec.mesh.to_json();
  j["mesh_smoothing_seconds"] = st.smoothing.seconds;
  j["mesh_smoothing_max_displacement_m"] = st.smoothing.max_displacement_m;
  j["mesh_smoothing_mean_displacement_m"] = st.smoothing.mean_displacement_m;
  j["volume_m3"] = datasets::mesh_volume(mesh);
  j["truth_volume_m3"] = datasets::mesh_volume(truth.object.mesh);
  j["level"] = dc.level.level;
  j["field"] = density_field_name(dc.field);
  j["field_level"] = dc.field_level;
  j["void_radius_voxels"] = dc.voids.radius_voxels;
  j["void_filled_points"] = dc.voids.filled_points;
  j["cavity_fill"] = dc.cavities.to_json();
  if (dc.support) j["support_changed_points"] = dc.support->changed_points;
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
  std::vector<std::string> variants = {"fit", "fit_raw", "truth_density", "truth_raw"}, runs, screen_text;
  std::vector<ScreenSpec> screen = {ScreenSpec{}};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--samples" && i + 1 < argc) co.samples = std::stoi(argv[++i]);
    else if (a == "--dump" && i + 1 < argc) dump = argv[++i];
    else if (a == "--void-radius" && i + 1 < argc) eo.void_radius_voxels = std::stoi(argv[++i]);
    else if (a == "--smoothing" && i + 1 < argc) eo.smoothing_m = std::stod(argv[++i]);
    else if (a == "--screen" && i + 1 < argc) {
      screen.clear();
      std::stringstream ss(argv[++i]);
      for (std::string v; std::getline(ss, v, ';');)
        if (!v.empty()) screen_text.push_back(v);
    }
    else if (a == "--variants" && i + 1 < argc) {
      variants.clear();
      std::stringstream ss(argv[++i]);
      for (std::string v; std::getline(ss, v, ',');) variants.push_back(v);
    } else if (a == "--help" || a == "-h") {
      std::printf("usage: %s [--samples N] [--smoothing M] [--variants fit,fit_raw,truth_density,truth_raw] [--screen \"none;windowed_sinc,iterations=20,passband=0.01;...\"] OBJECT=RUN_DIR ...\n", argv[0]);
      return 0;
    } else runs.push_back(a);
  }
  try {
    for (const std::string& t : screen_text) screen.push_back(parse_spec(t));
    if (screen.empty()) screen.push_back(ScreenSpec{});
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
      const ViewVisibility vis(truth.object.mesh, capture_views(cap));
      const reconstruct::GridFile gf = reconstruct::read_grid(dir / "fit");
      const ScalarGrid samples = density_samples(gf.grid, gf.metres_per_unit);
      Json obj = {{"object", name}, {"dims", {gf.grid.dims.x(), gf.grid.dims.y(), gf.grid.dims.z()}},
                  {"voxel_m", samples.spacing}, {"views", vis.views()}};
      const double scale = gf.grid.density_scale;
      for (const std::string& v : variants) {
        // The variant's density samples and field.
        ScalarGrid vs;
        DensityField field = DensityField::kActivated;
        if (v == "fit") {
          vs = samples;
        } else if (v == "fit_raw") {
          vs = raw_density_samples(gf.grid, gf.metres_per_unit);
          field = DensityField::kRaw;
        } else if (v == "truth_density") {
          std::vector<double> sv = samples.values;
          vs = truth_density(samples, *truth.exact, std::max(1e-9, quantile(std::move(sv), 0.995)));
        } else if (v == "truth_raw") {
          vs = truth_raw(samples, *truth.exact);
          field = DensityField::kRaw;
        } else {
          throw InputError("--variants: unknown variant '" + v + "' (fit, fit_raw, truth_density, truth_raw)");
        }
        // The level choice is made once per density smoothing and support cut.
        std::map<std::tuple<double, bool, int, std::string>, DensityChoice> by_sigma;
        for (const ScreenSpec& spec : screen) {
          ExtractOptions e = eo;
          e.field = field;
          if (spec.sigma_m >= 0) e.smoothing_m = spec.sigma_m;
          if (spec.sigma_voxels >= 0) e.smoothing_m = spec.sigma_voxels * vs.spacing;
          if (spec.void_radius >= -1) e.void_radius_voxels = spec.void_radius;
          if (spec.cavity >= 0) e.cavity_fill.enabled = spec.cavity != 0;
          if (spec.cavity_guide >= 0) e.cavity_fill.guide_sigma_voxels = spec.cavity_guide;
          if (spec.cavity_margin >= 0) e.cavity_fill.margin_voxels = spec.cavity_margin;
          if (spec.cavity_opening >= 0) e.cavity_fill.guide_opening_voxels = spec.cavity_opening;
          if (spec.cavity_table >= 0) e.cavity_fill.table_margin_voxels = spec.cavity_table;
          if (spec.support) {
            e.support_z_m = capture_support_z(dir / "capture");
            if (!e.support_z_m) throw InputError(dir.string() + "/capture: no table recorded (synthetic.json) for support=1");
          }
          const auto key = std::make_tuple(e.smoothing_m, spec.support, e.void_radius_voxels, e.cavity_fill.to_json().dump());
          auto it = by_sigma.find(key);
          if (it == by_sigma.end()) it = by_sigma.emplace(key, choose_density_surface(vs, scale, e, &cap)).first;
          obj["variants"].push_back(run_variant(v, it->second, spec, truth, vis, co, dump));
          std::fprintf(stderr, "%s %s %s done\n", name.c_str(), v.c_str(), spec.label.c_str());
        }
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
