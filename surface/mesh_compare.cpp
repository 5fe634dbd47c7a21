#include "surface/mesh_compare.h"

#include <tbb/parallel_for.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "datasets/core/error.h"
#include "datasets/core/random.h"
#include "datasets/object.h"

namespace pong::surface {
namespace {

using Eigen::Vector3d;

Vector3d vertex(const TriangleMesh& m, Eigen::Index f, int k) { return m.vertices.row(m.faces(f, k)).transpose(); }

Vector3d face_normal(const TriangleMesh& m, Eigen::Index f) {
  const Vector3d n = (vertex(m, f, 1) - vertex(m, f, 0)).cross(vertex(m, f, 2) - vertex(m, f, 0));
  const double l = n.norm();
  return l > 0 ? Vector3d(n / l) : Vector3d::Zero();
}

// Unsigned distances from every point to the mesh behind `surface`; normals of the closest feature,
// signed distances (> 0 outside) and the closest points when asked for.
std::vector<double> distances(const datasets::GroundTruthSurface& surface, const std::vector<Vector3d>& points,
                              std::vector<Vector3d>* normals, std::vector<double>* signed_d = nullptr,
                              std::vector<Vector3d>* closest = nullptr) {
  std::vector<double> d(points.size());
  if (normals) normals->resize(points.size());
  if (signed_d) signed_d->resize(points.size());
  if (closest) closest->resize(points.size());
  // Each index writes only its own slot: the result does not depend on the thread count.
  tbb::parallel_for(size_t(0), points.size(), [&](size_t i) {
    const auto q = surface.query(points[i]);
    d[i] = (points[i] - q.closest_point).norm();
    if (normals) (*normals)[i] = q.normal;
    if (signed_d) (*signed_d)[i] = q.signed_distance;
    if (closest) (*closest)[i] = q.closest_point;
  });
  return d;
}

// options.seen at every point (0/1 per point; parallel, one slot per index).
std::vector<char> seen_flags(const std::function<bool(const Vector3d&, const Vector3d&)>& seen,
                             const std::vector<Vector3d>& points, const std::vector<Vector3d>& normals) {
  std::vector<char> f(points.size());
  tbb::parallel_for(size_t(0), points.size(), [&](size_t i) { f[i] = seen(points[i], normals[i]) ? 1 : 0; });
  return f;
}

template <class T>
std::vector<T> select(const std::vector<T>& v, const std::vector<char>& flags, char want) {
  std::vector<T> out;
  for (size_t i = 0; i < v.size(); ++i)
    if (flags[i] == want) out.push_back(v[i]);
  return out;
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t h = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(h), v.end());
  if (v.size() % 2) return v[h];
  const double hi = v[h];
  return 0.5 * (hi + *std::max_element(v.begin(), v.begin() + static_cast<long>(h)));
}

// The q-quantile (0 <= q <= 1) by the nearest rank: an actual sample, no interpolation.
double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const double rank = std::ceil(q * static_cast<double>(v.size()));  // 1-based
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(std::max(rank, 1.0)) - 1);
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  return v[k];
}

double fraction_within(const std::vector<double>& d, double tau) {
  return d.empty() ? 0.0 : static_cast<double>(std::count_if(d.begin(), d.end(), [&](double x) { return x <= tau; })) /
                               static_cast<double>(d.size());
}

// The figures on the part of the reference whose flag is `want` (1 seen, 0 unseen).
PartComparison part(const std::vector<char>& test_flags, const std::vector<char>& ref_flags, char want,
                    const std::vector<double>& d_tr, const std::vector<double>& d_rt, const std::vector<double>& angles,
                    double diagonal) {
  PartComparison p;
  const std::vector<double> dt = select(d_tr, test_flags, want), dr = select(d_rt, ref_flags, want);
  const std::vector<double> a = select(angles, test_flags, want);
  p.test_samples = static_cast<int>(dt.size());
  p.reference_samples = static_cast<int>(dr.size());
  p.reference_area_fraction = ref_flags.empty() ? 0.0 : static_cast<double>(dr.size()) / static_cast<double>(ref_flags.size());
  // A side without samples has no figure (NaN, written as null), not a perfect 0.
  p.accuracy_m = dt.empty() ? NAN : mean(dt);
  p.completeness_m = dr.empty() ? NAN : mean(dr);
  p.chamfer_pct_diagonal = 100.0 * 0.5 * (p.accuracy_m + p.completeness_m) / diagonal;
  p.normal_error_median_deg = a.empty() ? NAN : median(a);
  p.normal_error_mean_deg = a.empty() ? NAN : mean(a);
  return p;
}

}  // namespace

void MeshCompareOptions::validate() const {
  if (samples < 1) throw InputError("samples: must be >= 1, got " + std::to_string(samples));
  for (double t : f_thresholds_m)
    if (!(t > 0) || !std::isfinite(t)) throw InputError("f_thresholds_m: every threshold must be finite and > 0");
}

std::vector<Vector3d> sample_mesh_surface(const TriangleMesh& mesh, int count, uint64_t seed, std::vector<int>* faces) {
  std::vector<double> cumulative(static_cast<size_t>(mesh.num_faces()));
  double total = 0;
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    total += 0.5 * (vertex(mesh, f, 1) - vertex(mesh, f, 0)).cross(vertex(mesh, f, 2) - vertex(mesh, f, 0)).norm();
    cumulative[static_cast<size_t>(f)] = total;
  }
  if (!(total > 0)) throw InputError("mesh has no surface area to sample");
  Rng rng(seed);
  std::vector<Vector3d> out;
  out.reserve(static_cast<size_t>(count));
  if (faces) faces->clear();
  for (int i = 0; i < count; ++i) {
    const double u = rng.uniform() * total;
    const auto it = std::lower_bound(cumulative.begin(), cumulative.end(), u);
    const Eigen::Index f = std::min<Eigen::Index>(it - cumulative.begin(), mesh.num_faces() - 1);
    // Uniform on the triangle: the square-root parametrisation (Osada et al. 2002).
    const double r1 = std::sqrt(rng.uniform()), r2 = rng.uniform();
    out.push_back((1 - r1) * vertex(mesh, f, 0) + r1 * (1 - r2) * vertex(mesh, f, 1) + r1 * r2 * vertex(mesh, f, 2));
    if (faces) faces->push_back(static_cast<int>(f));
  }
  return out;
}

MeshComparison compare_meshes(const TriangleMesh& test, const TriangleMesh& reference, const MeshCompareOptions& o) {
  o.validate();
  if (test.num_faces() == 0) throw InputError("test mesh: has no triangles");
  if (reference.num_faces() == 0) throw InputError("reference mesh: has no triangles");
  std::vector<int> test_faces;
  const std::vector<Vector3d> ts = sample_mesh_surface(test, o.samples, o.seed, &test_faces);
  std::vector<int> ref_faces;
  const std::vector<Vector3d> rs = sample_mesh_surface(reference, o.samples, o.seed ^ 0x5bd1e995ULL, &ref_faces);
  const datasets::GroundTruthSurface ref_surface(reference), test_surface(test);
  std::vector<Vector3d> ref_normals, ref_closest;
  std::vector<double> sd_tr;
  const std::vector<double> d_tr = distances(ref_surface, ts, &ref_normals, &sd_tr, o.seen ? &ref_closest : nullptr);
  const std::vector<double> d_rt = distances(test_surface, rs, nullptr);

  MeshComparison c;
  c.samples = o.samples;
  c.accuracy_m = mean(d_tr);
  c.completeness_m = mean(d_rt);
  c.chamfer_m = 0.5 * (c.accuracy_m + c.completeness_m);
  c.accuracy_median_m = median(d_tr);
  c.signed_accuracy_median_m = median(sd_tr);
  c.completeness_median_m = median(d_rt);
  c.accuracy_p90_m = quantile(d_tr, 0.9);
  c.completeness_p90_m = quantile(d_rt, 0.9);
  c.hausdorff_m = std::max(*std::max_element(d_tr.begin(), d_tr.end()), *std::max_element(d_rt.begin(), d_rt.end()));
  c.reference_diagonal_m = (reference.bbox_max() - reference.bbox_min()).norm();
  c.chamfer_pct_diagonal = 100.0 * c.chamfer_m / c.reference_diagonal_m;
  std::vector<double> angles(ts.size());
  for (size_t i = 0; i < ts.size(); ++i) {
    const double cosang = std::clamp(face_normal(test, test_faces[i]).dot(ref_normals[i]), -1.0, 1.0);
    angles[i] = std::acos(cosang) * 180.0 / std::numbers::pi;
  }
  c.normal_error_median_deg = median(angles);
  c.normal_error_mean_deg = mean(angles);
  for (double tau : o.f_thresholds_m) {
    FScore f;
    f.threshold_m = tau;
    f.precision = fraction_within(d_tr, tau);
    f.recall = fraction_within(d_rt, tau);
    f.f = f.precision + f.recall > 0 ? 2 * f.precision * f.recall / (f.precision + f.recall) : 0.0;
    c.f_scores.push_back(f);
  }
  if (o.seen) {
    // A test sample by its closest reference point and that point's (pseudo-)normal; a reference
    // sample by itself and its face's normal.
    std::vector<Vector3d> rs_normals(rs.size());
    for (size_t i = 0; i < rs.size(); ++i) rs_normals[i] = face_normal(reference, ref_faces[i]);
    const std::vector<char> tf = seen_flags(o.seen, ref_closest, ref_normals), rf = seen_flags(o.seen, rs, rs_normals);
    c.seen = part(tf, rf, 1, d_tr, d_rt, angles, c.reference_diagonal_m);
    c.unseen = part(tf, rf, 0, d_tr, d_rt, angles, c.reference_diagonal_m);
  }
  return c;
}

Json PartComparison::to_json() const {
  const auto figure = [](double x) { return std::isnan(x) ? Json(nullptr) : Json(x); };
  return {{"reference_area_fraction", reference_area_fraction},
          {"test_samples", test_samples},
          {"reference_samples", reference_samples},
          {"accuracy_m", figure(accuracy_m)},
          {"completeness_m", figure(completeness_m)},
          {"chamfer_pct_diagonal", figure(chamfer_pct_diagonal)},
          {"normal_error_median_deg", figure(normal_error_median_deg)},
          {"normal_error_mean_deg", figure(normal_error_mean_deg)}};
}

Json MeshComparison::to_json() const {
  Json fs = Json::array();
  for (const FScore& f : f_scores)
    fs.push_back({{"threshold_m", f.threshold_m}, {"precision", f.precision}, {"recall", f.recall}, {"f_score", f.f}});
  Json j = {{"samples_per_mesh", samples},
          {"accuracy_m", accuracy_m},
          {"completeness_m", completeness_m},
          {"accuracy_median_m", accuracy_median_m},
          {"signed_accuracy_median_m", signed_accuracy_median_m},
          {"accuracy_p90_m", accuracy_p90_m},
          {"completeness_median_m", completeness_median_m},
          {"completeness_p90_m", completeness_p90_m},
          {"chamfer_m", chamfer_m},
          {"chamfer_pct_diagonal", chamfer_pct_diagonal},
          {"reference_diagonal_m", reference_diagonal_m},
          {"hausdorff_m", hausdorff_m},
          {"normal_error_median_deg", normal_error_median_deg},
          {"normal_error_mean_deg", normal_error_mean_deg},
          {"f_scores", fs}};
  if (seen) j["seen"] = seen->to_json();
  if (unseen) j["unseen"] = unseen->to_json();
  return j;
}

}  // namespace pong::surface
