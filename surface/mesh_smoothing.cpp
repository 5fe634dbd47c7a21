#include "surface/mesh_smoothing.h"

#define CGAL_EIGEN3_ENABLED 1  // smooth_shape's sparse solver (Eigen is a dependency anyway)

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/angle_and_area_smoothing.h>
#include <CGAL/Polygon_mesh_processing/smooth_shape.h>
#include <CGAL/Surface_mesh.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#include <vtkWindowedSincPolyDataFilter.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "datasets/cgal_mesh.h"
#include "datasets/core/error.h"
#include "datasets/vtk_mesh.h"

namespace pong::surface {

namespace {

using Eigen::Vector3d;
using Rows = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

void windowed_sinc(TriangleMesh& m, const MeshSmoothingOptions& o) {
  const vtkSmartPointer<vtkPolyData> pd = datasets::to_polydata(m);
  auto ws = vtkSmartPointer<vtkWindowedSincPolyDataFilter>::New();
  ws->SetInputData(pd);
  ws->SetNumberOfIterations(o.iterations);
  ws->SetPassBand(o.passband);
  ws->SetFeatureEdgeSmoothing(o.feature_edges);
  ws->SetFeatureAngle(o.feature_angle_deg);
  ws->SetEdgeAngle(o.feature_angle_deg);
  ws->BoundarySmoothingOff();      // closed meshes: there is no boundary
  ws->NonManifoldSmoothingOff();
  ws->NormalizeCoordinatesOn();    // VTK's advice for numerical stability of the polynomial
  ws->Update();
  vtkPolyData* out = ws->GetOutput();
  if (out->GetNumberOfPoints() != m.num_vertices())
    throw NumericalError("mesh smoothing (windowed_sinc): VTK changed the vertex count");
  for (Eigen::Index i = 0; i < m.num_vertices(); ++i) {
    double q[3];
    out->GetPoint(i, q);
    m.vertices.row(i) << q[0], q[1], q[2];
  }
}

template <class F>
void with_surface_mesh(TriangleMesh& m, F&& f) {
  datasets::CgalMesh sm;
  if (const Eigen::Index k = datasets::to_surface_mesh(m, sm); k >= 0)
    throw InputError("mesh smoothing (CGAL): face " + std::to_string(k) + " is not manifold");
  f(sm);
  for (Eigen::Index i = 0; i < m.num_vertices(); ++i) {
    const auto& p = sm.point(datasets::CgalMesh::Vertex_index(datasets::CgalMesh::size_type(i)));
    m.vertices.row(i) << p.x(), p.y(), p.z();
  }
}

// Face normals (unit), areas and centroids of the current vertices.
struct FaceGeometry {
  Rows normal, centroid;
  Eigen::VectorXd area;
};

FaceGeometry face_geometry(const TriangleMesh& m) {
  FaceGeometry g;
  const Eigen::Index nf = m.num_faces();
  g.normal.resize(nf, 3);
  g.centroid.resize(nf, 3);
  g.area.resize(nf);
  tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, nf, 4096), [&](const tbb::blocked_range<Eigen::Index>& r) {
    for (Eigen::Index f = r.begin(); f != r.end(); ++f) {
      const Vector3d a = m.vertices.row(m.faces(f, 0)), b = m.vertices.row(m.faces(f, 1)), c = m.vertices.row(m.faces(f, 2));
      const Vector3d n = (b - a).cross(c - a);
      const double len = n.norm();
      g.area[f] = 0.5 * len;
      g.normal.row(f) = (len > 0 ? Vector3d(n / len) : Vector3d::Zero()).transpose();
      g.centroid.row(f) = ((a + b + c) / 3).transpose();
    }
  });
  return g;
}

// Compressed lists: faces of each vertex, and each face's neighbourhood.
struct Csr {
  std::vector<int64_t> start;
  std::vector<int> items;
  int64_t size(int64_t i) const { return start[i + 1] - start[i]; }
};

Csr vertex_faces(const TriangleMesh& m) {
  Csr c;
  c.start.assign(m.num_vertices() + 1, 0);
  for (Eigen::Index f = 0; f < m.num_faces(); ++f)
    for (int e = 0; e < 3; ++e) ++c.start[m.faces(f, e) + 1];
  for (size_t i = 1; i < c.start.size(); ++i) c.start[i] += c.start[i - 1];
  c.items.resize(c.start.back());
  std::vector<int64_t> fill(c.start.begin(), c.start.end() - 1);
  for (Eigen::Index f = 0; f < m.num_faces(); ++f)
    for (int e = 0; e < 3; ++e) c.items[fill[m.faces(f, e)]++] = int(f);
  return c;
}

// Faces whose centroid lies within `radius` of face f's, reached from f through shared vertices
// (a breadth-first search that does not cross to the far side of a thin wall through space).
Csr face_neighbourhoods(const TriangleMesh& m, const Csr& vf, const Rows& centroid, double radius) {
  const Eigen::Index nf = m.num_faces();
  std::vector<std::vector<int>> lists(nf);
  const double r2 = radius * radius;
  tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, nf, 1024), [&](const tbb::blocked_range<Eigen::Index>& r) {
    std::vector<int> seen_stamp(nf, -1), queue;
    for (Eigen::Index f = r.begin(); f != r.end(); ++f) {
      std::vector<int>& out = lists[f];
      queue.assign(1, int(f));
      seen_stamp[f] = int(f);
      const Vector3d c0 = centroid.row(f);
      for (size_t q = 0; q < queue.size(); ++q) {
        const int g = queue[q];
        out.push_back(g);
        for (int e = 0; e < 3; ++e) {
          const int v = m.faces(g, e);
          for (int64_t k = vf.start[v]; k < vf.start[v + 1]; ++k) {
            const int h = vf.items[k];
            if (seen_stamp[h] == int(f)) continue;
            seen_stamp[h] = int(f);
            if ((Vector3d(centroid.row(h)) - c0).squaredNorm() <= r2) queue.push_back(h);
          }
        }
      }
    }
  });
  Csr c;
  c.start.assign(nf + 1, 0);
  for (Eigen::Index f = 0; f < nf; ++f) c.start[f + 1] = c.start[f] + int64_t(lists[f].size());
  if (c.start.back() > int64_t(4e8)) throw ResourceError("mesh smoothing (bilateral_normal): neighbourhoods too large; lower --smooth-radius");
  c.items.resize(c.start.back());
  for (Eigen::Index f = 0; f < nf; ++f) std::copy(lists[f].begin(), lists[f].end(), c.items.begin() + c.start[f]);
  return c;
}

double mean_edge_length(const TriangleMesh& m) {
  double s = 0;
  for (Eigen::Index f = 0; f < m.num_faces(); ++f)
    for (int e = 0; e < 3; ++e) s += (m.vertices.row(m.faces(f, e)) - m.vertices.row(m.faces(f, (e + 1) % 3))).norm();
  return s / double(3 * m.num_faces());
}

// Zheng et al. 2011 local bilateral normal filter, then Sun et al. 2007 vertex update.
double bilateral_normal(TriangleMesh& m, const MeshSmoothingOptions& o) {
  const double radius = o.radius_m > 0 ? o.radius_m : 2 * mean_edge_length(m);
  const double sigma_s = radius / 2;
  const double inv_2ss = 1 / (2 * sigma_s * sigma_s), inv_2sr = 1 / (2 * o.sigma_r * o.sigma_r);
  const Csr vf = vertex_faces(m);
  FaceGeometry g = face_geometry(m);
  const Csr nb = face_neighbourhoods(m, vf, g.centroid, radius);
  const Eigen::Index nf = m.num_faces();
  // Spatial weights depend on the (fixed, input) centroids only: eq. 7's W_s(|c_i - c_j|) A_j.
  std::vector<float> ws(nb.items.size());
  tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, nf, 2048), [&](const tbb::blocked_range<Eigen::Index>& r) {
    for (Eigen::Index f = r.begin(); f != r.end(); ++f)
      for (int64_t k = nb.start[f]; k < nb.start[f + 1]; ++k) {
        const int h = nb.items[k];
        ws[k] = float(g.area[h] * std::exp(-(g.centroid.row(h) - g.centroid.row(f)).squaredNorm() * inv_2ss));
      }
  });
  Rows n = g.normal, next(nf, 3);
  for (int it = 0; it < o.normal_iterations; ++it) {
    tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, nf, 2048), [&](const tbb::blocked_range<Eigen::Index>& r) {
      for (Eigen::Index f = r.begin(); f != r.end(); ++f) {
        const Vector3d ni = n.row(f);
        Vector3d acc = Vector3d::Zero();
        for (int64_t k = nb.start[f]; k < nb.start[f + 1]; ++k) {
          const Vector3d nj = n.row(nb.items[k]);
          acc += double(ws[k]) * std::exp(-(nj - ni).squaredNorm() * inv_2sr) * nj;
        }
        const double len = acc.norm();
        next.row(f) = (len > 0 ? Vector3d(acc / len) : ni).transpose();
      }
    });
    std::swap(n, next);
  }
  // Vertex update: each vertex moves towards the planes (filtered normal, current centroid) of its faces.
  Rows x = m.vertices, xn(m.num_vertices(), 3);
  for (int it = 0; it < o.iterations; ++it) {
    TriangleMesh cur;
    cur.vertices = x;
    cur.faces = m.faces;
    g = face_geometry(cur);
    tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, x.rows(), 4096), [&](const tbb::blocked_range<Eigen::Index>& r) {
      for (Eigen::Index v = r.begin(); v != r.end(); ++v) {
        const Vector3d xv = x.row(v);
        Vector3d d = Vector3d::Zero();
        for (int64_t k = vf.start[v]; k < vf.start[v + 1]; ++k) {
          const int f = vf.items[k];
          const Vector3d nf_ = n.row(f);
          d += nf_ * nf_.dot(Vector3d(g.centroid.row(f)) - xv);
        }
        const int64_t cnt = vf.size(v);
        xn.row(v) = (cnt > 0 ? Vector3d(xv + d / double(cnt)) : xv).transpose();
      }
    });
    std::swap(x, xn);
  }
  m.vertices = x;
  return radius;
}

}  // namespace

std::string mesh_smoothing_name(MeshSmoothing m) {
  switch (m) {
    case MeshSmoothing::kNone: return "none";
    case MeshSmoothing::kWindowedSinc: return "windowed_sinc";
    case MeshSmoothing::kCgalShape: return "cgal_shape";
    case MeshSmoothing::kCgalAngleArea: return "cgal_angle_area";
    case MeshSmoothing::kBilateralNormal: return "bilateral_normal";
  }
  return "?";
}

MeshSmoothing parse_mesh_smoothing(const std::string& s) {
  for (MeshSmoothing m : {MeshSmoothing::kNone, MeshSmoothing::kWindowedSinc, MeshSmoothing::kCgalShape,
                          MeshSmoothing::kCgalAngleArea, MeshSmoothing::kBilateralNormal})
    if (s == mesh_smoothing_name(m)) return m;
  throw InputError("--smooth: unknown method '" + s + "' (none, windowed_sinc, cgal_shape, cgal_angle_area, bilateral_normal)");
}

void MeshSmoothingOptions::validate() const {
  auto bad = [](const char* flag, const char* what, double v) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "%s must be %s (got %g)", flag, what, v);
    throw InputError(buf);
  };
  if (method == MeshSmoothing::kNone) return;
  if (!(iterations >= 1 && iterations <= 1000)) bad("--smooth-iterations", "in [1, 1000]", iterations);
  if (!(passband > 0 && passband < 2)) bad("--smooth-passband", "in (0, 2)", passband);
  if (!(feature_angle_deg > 0 && feature_angle_deg < 180)) bad("--smooth-feature-angle", "in (0, 180) degrees", feature_angle_deg);
  if (!(time_step > 0 && std::isfinite(time_step))) bad("--smooth-time-step", "> 0", time_step);
  if (!(normal_iterations >= 1 && normal_iterations <= 1000)) bad("--smooth-normal-iterations", "in [1, 1000]", normal_iterations);
  if (!(radius_m >= 0 && std::isfinite(radius_m))) bad("--smooth-radius", ">= 0 m (0: 2 mean edge lengths)", radius_m);
  if (!(sigma_r > 0 && sigma_r <= 2)) bad("--smooth-sigma-r", "in (0, 2]", sigma_r);
}

Json MeshSmoothingOptions::to_json() const {
  Json j = {{"method", mesh_smoothing_name(method)}};
  switch (method) {
    case MeshSmoothing::kNone: break;
    case MeshSmoothing::kWindowedSinc:
      j["iterations"] = iterations, j["passband"] = passband, j["feature_edges"] = feature_edges;
      if (feature_edges) j["feature_angle_deg"] = feature_angle_deg;
      break;
    case MeshSmoothing::kCgalShape: j["iterations"] = iterations, j["time_step"] = time_step; break;
    case MeshSmoothing::kCgalAngleArea: j["iterations"] = iterations; break;
    case MeshSmoothing::kBilateralNormal:
      j["iterations"] = iterations, j["normal_iterations"] = normal_iterations, j["radius_m"] = radius_m,
      j["sigma_r"] = sigma_r;
      break;
  }
  return j;
}

MeshSmoothingOptions mesh_smoothing_from_json(const JsonReader& j, const MeshSmoothingOptions& defaults) {
  MeshSmoothingOptions o = defaults;
  const std::vector<std::string> known = {"method", "iterations", "passband", "feature_edges", "feature_angle_deg",
                                          "time_step", "normal_iterations", "radius_m", "sigma_r"};
  for (const std::string& k : j.keys())
    if (std::find(known.begin(), known.end(), k) == known.end())
      j.at(k).fail("unknown mesh smoothing option (method, iterations, passband, feature_edges, feature_angle_deg, "
                   "time_step, normal_iterations, radius_m, sigma_r)");
  if (auto v = j.find("method")) {
    try {
      o.method = parse_mesh_smoothing(v->string());
    } catch (const InputError& e) {
      v->fail(e.what());
    }
  }
  {
    if (auto v = j.find("iterations")) o.iterations = int(v->integer());
    if (auto v = j.find("passband")) o.passband = v->number();
    if (auto v = j.find("feature_edges")) o.feature_edges = v->boolean();
    if (auto v = j.find("feature_angle_deg")) o.feature_angle_deg = v->number();
    if (auto v = j.find("time_step")) o.time_step = v->number();
    if (auto v = j.find("normal_iterations")) o.normal_iterations = int(v->integer());
    if (auto v = j.find("radius_m")) o.radius_m = v->number();
    if (auto v = j.find("sigma_r")) o.sigma_r = v->number();
  }
  try {
    o.validate();
  } catch (const InputError& e) {
    j.fail(e.what());
  }
  return o;
}

MeshSmoothingStats smooth_mesh(TriangleMesh& mesh, const MeshSmoothingOptions& o) {
  o.validate();
  MeshSmoothingStats st;
  if (o.method == MeshSmoothing::kNone) return st;
  if (mesh.num_faces() == 0) throw InputError("mesh smoothing: the mesh has no faces");
  const auto t0 = std::chrono::steady_clock::now();
  const Rows before = mesh.vertices;
  switch (o.method) {
    case MeshSmoothing::kNone: break;
    case MeshSmoothing::kWindowedSinc: windowed_sinc(mesh, o); break;
    case MeshSmoothing::kCgalShape:
      with_surface_mesh(mesh, [&](auto& sm) {
        CGAL::Polygon_mesh_processing::smooth_shape(sm, o.time_step,
                                                    CGAL::parameters::number_of_iterations(unsigned(o.iterations)));
      });
      break;
    case MeshSmoothing::kCgalAngleArea:
      with_surface_mesh(mesh, [&](auto& sm) {
        CGAL::Polygon_mesh_processing::angle_and_area_smoothing(
            sm, CGAL::parameters::number_of_iterations(unsigned(o.iterations)).use_safety_constraints(false));
      });
      break;
    case MeshSmoothing::kBilateralNormal: st.radius_m = bilateral_normal(mesh, o); break;
  }
  if (!mesh.vertices.allFinite())
    throw NumericalError("mesh smoothing (" + mesh_smoothing_name(o.method) + "): non-finite vertex coordinates");
  const Eigen::VectorXd d = (mesh.vertices - before).rowwise().norm();
  st.max_displacement_m = d.maxCoeff();
  st.mean_displacement_m = d.mean();
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return st;
}

}  // namespace pong::surface
