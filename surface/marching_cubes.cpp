#include "surface/marching_cubes.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <vtkCellArray.h>
#include <vtkFlyingEdges3D.h>
#include <vtkFloatArray.h>
#include <vtkIdList.h>
#include <vtkImageData.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "datasets/core/error.h"
#include "datasets/mesh_check.h"
#include "datasets/mesher.h"

namespace pong::surface {

namespace {

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double signed_volume(const TriangleMesh& m) {
  double v = 0;
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    const Eigen::Vector3d a = m.vertices.row(m.faces(f, 0)), b = m.vertices.row(m.faces(f, 1)), c = m.vertices.row(m.faces(f, 2));
    v += a.dot(b.cross(c));
  }
  return v / 6;
}

int find(std::vector<int>& p, int x) {
  while (p[x] != x) x = p[x] = p[p[x]];
  return x;
}

}  // namespace

int64_t face_components(const TriangleMesh& m, std::vector<int>* comp) {
  std::vector<int> parent(m.num_vertices());
  std::iota(parent.begin(), parent.end(), 0);
  for (Eigen::Index f = 0; f < m.num_faces(); ++f)
    for (int e = 1; e < 3; ++e) {
      const int a = find(parent, m.faces(f, 0)), b = find(parent, m.faces(f, e));
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  std::vector<int> label(m.num_vertices(), -1);
  int n = 0;
  comp->resize(m.num_faces());
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    const int r = find(parent, m.faces(f, 0));
    if (label[r] < 0) label[r] = n++;
    (*comp)[f] = label[r];
  }
  return n;
}

TriangleMesh extract_mesh(const ScalarGrid& field, double level, bool inside_greater, const MeshOptions& o,
                          const ImplicitSurface* project_onto, MeshStats* stats) {
  check_scalar_grid(field, "mesh extraction");
  MeshStats st;
  auto t0 = std::chrono::steady_clock::now();
  const auto [lo_it, hi_it] = std::minmax_element(field.values.begin(), field.values.end());
  if (!std::isfinite(level) || !(level > *lo_it && level < *hi_it)) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "no surface at level %.6g: the field spans [%.6g, %.6g]", level, *lo_it, *hi_it);
    throw InputError(buf);
  }
  if (o.target_faces < 0) throw InputError("mesh extraction: target faces must be >= 0");
  o.smoothing.validate();
  // VTK image: x fastest, padded by one layer on every side with an outside value.
  const Eigen::Vector3i n = field.dims, p = n + Eigen::Vector3i::Constant(2);
  const double range = *hi_it - *lo_it;
  const float outside = float(inside_greater ? level - range : level + range);
  const float tiny = float(1e-6 * range);
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetDimensions(p.x(), p.y(), p.z());
  const Eigen::Vector3d origin = field.origin - Eigen::Vector3d::Constant(field.spacing);
  image->SetOrigin(origin.x(), origin.y(), origin.z());
  image->SetSpacing(field.spacing, field.spacing, field.spacing);
  auto values = vtkSmartPointer<vtkFloatArray>::New();
  values->SetNumberOfTuples(vtkIdType(p.x()) * p.y() * p.z());
  float* v = values->GetPointer(0);
  const float flevel = float(level);
  tbb::parallel_for(tbb::blocked_range<int>(0, p.z()), [&](const tbb::blocked_range<int>& r) {
    for (int z = r.begin(); z != r.end(); ++z)
      for (int y = 0; y < p.y(); ++y)
        for (int x = 0; x < p.x(); ++x) {
          float f = outside;
          if (x > 0 && y > 0 && z > 0 && x <= n.x() && y <= n.y() && z <= n.z()) {
            f = float(field.at(x - 1, y - 1, z - 1));
            if (std::abs(f - flevel) < tiny) f = flevel + (f < flevel ? -tiny : tiny);
          }
          v[(int64_t(z) * p.y() + y) * p.x() + x] = f;
        }
  });
  image->GetPointData()->SetScalars(values);
  auto fe = vtkSmartPointer<vtkFlyingEdges3D>::New();
  fe->SetInputData(image);
  fe->SetValue(0, level);
  fe->ComputeNormalsOff();
  fe->ComputeGradientsOff();
  fe->ComputeScalarsOff();
  fe->InterpolateAttributesOff();
  fe->Update();
  vtkPolyData* pd = fe->GetOutput();
  TriangleMesh mesh;
  {
    const vtkIdType nv = pd->GetNumberOfPoints();
    mesh.vertices.resize(nv, 3);
    vtkPoints* pts = pd->GetPoints();
    tbb::parallel_for(tbb::blocked_range<vtkIdType>(0, nv, 8192), [&](const tbb::blocked_range<vtkIdType>& r) {
      for (vtkIdType i = r.begin(); i != r.end(); ++i) {
        double q[3];
        pts->GetPoint(i, q);
        mesh.vertices.row(i) << q[0], q[1], q[2];
      }
    });
    vtkCellArray* polys = pd->GetPolys();
    mesh.faces.resize(polys->GetNumberOfCells(), 3);
    Eigen::Index nf = 0;
    vtkIdType npts = 0;
    const vtkIdType* ids = nullptr;
    polys->InitTraversal();
    while (polys->GetNextCell(npts, ids)) {
      if (npts != 3) continue;
      const int a = int(ids[0]), b = int(ids[1]), cc = int(ids[2]);
      if (a == b || b == cc || a == cc) continue;
      mesh.faces.row(nf++) << a, b, cc;
    }
    mesh.faces.conservativeResize(nf, 3);
  }
  st.contour_faces = mesh.num_faces();
  st.seconds_contour = since(t0);
  if (mesh.num_faces() == 0) throw InputError("no surface at this level: marching cubes produced no triangles");

  t0 = std::chrono::steady_clock::now();
  // Largest component.
  std::vector<int> comp;
  st.components = face_components(mesh, &comp);
  if (o.largest_component && st.components > 1) {
    std::vector<int64_t> size(st.components, 0);
    for (int c : comp) ++size[c];
    const int keep = int(std::max_element(size.begin(), size.end()) - size.begin());
    std::vector<int> remap(mesh.num_vertices(), -1);
    TriangleMesh out;
    out.faces.resize(size[keep], 3);
    Eigen::Index nf = 0;
    int nv = 0;
    for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
      if (comp[f] != keep) continue;
      for (int e = 0; e < 3; ++e) {
        int& r = remap[mesh.faces(f, e)];
        if (r < 0) r = nv++;
        out.faces(nf, e) = r;
      }
      ++nf;
    }
    out.vertices.resize(nv, 3);
    for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i)
      if (remap[i] >= 0) out.vertices.row(remap[i]) = mesh.vertices.row(i);
    st.removed_faces = mesh.num_faces() - nf;
    mesh = std::move(out);
  }
  // Newton step onto the smooth level set (a vertex moves at most half a cell: a guard against
  // flat regions of the function).
  if (project_onto) {
    tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, mesh.num_vertices(), 4096), [&](const tbb::blocked_range<Eigen::Index>& r) {
      for (Eigen::Index i = r.begin(); i != r.end(); ++i) {
        const Eigen::Vector3d x = mesh.vertices.row(i);
        double s;
        Eigen::Vector3d g;
        project_onto->evaluate(x, &s, &g, nullptr);
        const double g2 = g.squaredNorm();
        if (!(g2 > 0) || !std::isfinite(s)) continue;
        Eigen::Vector3d step = s * g / g2;
        const double len = step.norm(), cap = 0.5 * field.spacing;
        if (len > cap) step *= cap / len;
        mesh.vertices.row(i) = (x - step).transpose();
      }
    });
  }
  st.smoothing = smooth_mesh(mesh, o.smoothing);
  if (signed_volume(mesh) < 0) {
    mesh.faces.col(1).swap(mesh.faces.col(2));
    st.flipped = 1;
  }
  st.seconds_clean = since(t0);
  if (o.target_faces > 0 && o.target_faces < mesh.num_faces()) {
    t0 = std::chrono::steady_clock::now();
    mesh = datasets::decimate_mesh(mesh, o.target_faces);
    if (signed_volume(mesh) < 0) mesh.faces.col(1).swap(mesh.faces.col(2));
    st.seconds_decimate = since(t0);
  }
  if (o.check) {
    t0 = std::chrono::steady_clock::now();
    const datasets::MeshReport rep = datasets::check_mesh(mesh);
    st.seconds_check = since(t0);
    if (!rep.ok()) throw NumericalError("surface mesh: cleaned mesh is not watertight: " + rep.problem());
    st.watertight = true;
  }
  st.faces = mesh.num_faces();
  st.vertices = mesh.num_vertices();
  if (stats) *stats = st;
  return mesh;
}

ScalarGrid sample_surface(const ImplicitSurface& s, double h, double margin) {
  if (!(h > 0)) throw InputError("surface sampling: spacing must be positive");
  const Eigen::AlignedBox3d b = s.bounds();
  ScalarGrid g;
  g.spacing = h;
  g.origin = b.min().array() - margin;
  for (int a = 0; a < 3; ++a) g.dims[a] = int(std::ceil((b.max()[a] - b.min()[a] + 2 * margin) / h)) + 1;
  if (double(g.dims.x()) * g.dims.y() * g.dims.z() > 2e8) throw ResourceError("surface sampling: grid too large");
  g.values.resize(g.num_points());
  tbb::parallel_for(tbb::blocked_range<int>(0, g.dims.x()), [&](const tbb::blocked_range<int>& r) {
    for (int i = r.begin(); i != r.end(); ++i)
      for (int j = 0; j < g.dims.y(); ++j)
        for (int k = 0; k < g.dims.z(); ++k) g.values[g.index(i, j, k)] = s.value(g.position(i, j, k));
  });
  return g;
}

void add_curvature_scalars(TriangleMesh& mesh, const ImplicitSurface& surface, const SigmaOptions& sigma) {
  const Eigen::Index n = mesh.num_vertices();
  Eigen::VectorXf k1(n), k2(n), H(n), K(n), s1(n), s2(n), sv(n);
  tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, n, 2048), [&](const tbb::blocked_range<Eigen::Index>& r) {
    for (Eigen::Index i = r.begin(); i != r.end(); ++i) {
      const Eigen::Vector3d x = mesh.vertices.row(i);
      double v;
      Eigen::Vector3d g;
      Eigen::Matrix3d h;
      surface.evaluate(x, &v, &g, &h);
      sv[i] = float(v);
      try {
        const Curvature c = curvature_from_derivatives(g, h);
        const ContactUncertainty u = contact_uncertainty(c, sigma);
        k1[i] = float(c.kappa1), k2[i] = float(c.kappa2), H[i] = float(c.mean()), K[i] = float(c.gaussian());
        s1[i] = float(u.sigma1), s2[i] = float(u.sigma2);
      } catch (const NumericalError&) {
        k1[i] = k2[i] = H[i] = K[i] = s1[i] = s2[i] = NAN;
      }
    }
  });
  mesh.vertex_scalars["kappa1"] = k1;
  mesh.vertex_scalars["kappa2"] = k2;
  mesh.vertex_scalars["mean_curvature"] = H;
  mesh.vertex_scalars["gaussian_curvature"] = K;
  mesh.vertex_scalars["sigma1"] = s1;
  mesh.vertex_scalars["sigma2"] = s2;
  mesh.vertex_scalars["s"] = sv;
}

}  // namespace pong::surface
