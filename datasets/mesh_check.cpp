// CGAL is confined to this file (and ground_truth.cpp, cgal_mesh.cpp): Surface_mesh + Polygon_mesh_processing.
#include "datasets/mesh_check.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/boost/graph/helpers.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <queue>
#include <sstream>
#include <vector>

#include "datasets/cgal_mesh.h"
#include "datasets/core/error.h"
#include "datasets/object.h"

namespace pong::datasets {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using SurfaceMesh = CgalMesh;
namespace PMP = CGAL::Polygon_mesh_processing;

struct UnionFind {
  std::vector<int64_t> p;
  explicit UnionFind(int64_t n) : p(n) { std::iota(p.begin(), p.end(), 0); }
  int64_t find(int64_t x) {
    while (p[x] != x) x = p[x] = p[p[x]];
    return x;
  }
  void unite(int64_t a, int64_t b) {
    a = find(a), b = find(b);
    if (a != b) p[std::max(a, b)] = std::min(a, b);
  }
};

// One directed edge of a face: key = (min, max) vertex pair, forward = (from < to).
struct HalfEdge {
  uint64_t key;
  int64_t face;
  bool forward;
  bool operator<(const HalfEdge& o) const { return key != o.key ? key < o.key : face < o.face; }
};

std::vector<HalfEdge> half_edges(const TriangleMesh& m) {
  std::vector<HalfEdge> he;
  he.reserve(3 * m.num_faces());
  for (Eigen::Index f = 0; f < m.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const uint64_t a = static_cast<uint32_t>(m.faces(f, k)), b = static_cast<uint32_t>(m.faces(f, (k + 1) % 3));
      he.push_back({std::min(a, b) << 32 | std::max(a, b), f, a < b});
    }
  std::sort(he.begin(), he.end());
  return he;
}

double soup_area(const TriangleMesh& m) {
  double a = 0;
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    const Eigen::Vector3d p = m.vertices.row(m.faces(f, 0)), q = m.vertices.row(m.faces(f, 1)),
                          r = m.vertices.row(m.faces(f, 2));
    a += 0.5 * (q - p).cross(r - p).norm();
  }
  return a;
}

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

}  // namespace

bool MeshReport::ok() const {
  return faces > 0 && bad_indices == 0 && degenerate_faces == 0 && boundary_edges == 0 &&
         non_manifold_edges == 0 && inconsistent_edges == 0 && non_manifold_vertices == 0 && closed &&
         outward && volume_m3 > 0;
}

bool MeshReport::inward_only() const {
  return faces > 0 && bad_indices == 0 && degenerate_faces == 0 && boundary_edges == 0 &&
         non_manifold_edges == 0 && inconsistent_edges == 0 && non_manifold_vertices == 0 && closed &&
         !outward;
}

std::string MeshReport::problem() const {
  if (ok()) return {};
  if (faces == 0) return "no triangles";
  std::vector<std::string> parts;
  if (bad_indices) parts.push_back(std::to_string(bad_indices) + " faces with out-of-range vertex indices");
  if (degenerate_faces) parts.push_back(std::to_string(degenerate_faces) + " faces repeating a vertex");
  if (boundary_edges) parts.push_back(std::to_string(boundary_edges) + " open boundary edges");
  if (non_manifold_edges) parts.push_back(std::to_string(non_manifold_edges) + " non-manifold edges (3+ faces)");
  if (non_manifold_vertices) parts.push_back(std::to_string(non_manifold_vertices) + " non-manifold vertices");
  if (!parts.empty() || !closed) {
    std::string s = "not watertight: ";
    for (size_t i = 0; i < parts.size(); ++i) s += (i ? ", " : "") + parts[i];
    if (parts.empty()) s += "not closed";
    if (inconsistent_edges) s += ", " + std::to_string(inconsistent_edges) + " inconsistently oriented edges";
    return s;
  }
  if (inconsistent_edges)
    return "inconsistent face orientation: " + std::to_string(inconsistent_edges) +
           " edges whose two faces run the same way; use --orient to fix";
  if (!outward) return "inward-oriented faces (volume " + fmt(volume_m3) + " m^3); use --orient to flip them";
  return "zero or negative volume (" + fmt(volume_m3) + " m^3)";
}

double signed_volume(const TriangleMesh& m) {
  // Divergence theorem: the sum of signed tetrahedra (origin, a, b, c).
  double v = 0;
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    const Eigen::Vector3d a = m.vertices.row(m.faces(f, 0)), b = m.vertices.row(m.faces(f, 1)),
                          c = m.vertices.row(m.faces(f, 2));
    v += a.dot(b.cross(c));
  }
  return v / 6.0;
}

MeshReport check_mesh(const TriangleMesh& m) {
  MeshReport r;
  r.vertices = m.num_vertices();
  r.faces = m.num_faces();
  if (r.faces == 0) return r;
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    const int a = m.faces(f, 0), b = m.faces(f, 1), c = m.faces(f, 2);
    if (std::min({a, b, c}) < 0 || std::max({a, b, c}) >= r.vertices) ++r.bad_indices;
    else if (a == b || b == c || a == c) ++r.degenerate_faces;
  }
  if (r.bad_indices || r.degenerate_faces) {
    r.volume_m3 = 0;
    return r;
  }
  // Edge usage.
  const std::vector<HalfEdge> he = half_edges(m);
  UnionFind comps(r.faces);
  for (size_t i = 0; i < he.size();) {
    size_t j = i;
    while (j < he.size() && he[j].key == he[i].key) ++j;
    const size_t n = j - i;
    if (n == 1) ++r.boundary_edges;
    else if (n > 2) ++r.non_manifold_edges;
    else if (he[i].forward == he[i + 1].forward) ++r.inconsistent_edges;
    for (size_t k = i + 1; k < j; ++k) comps.unite(he[i].face, he[k].face);
    i = j;
  }
  for (int64_t f = 0; f < r.faces; ++f) r.components += comps.find(f) == f;
  // Vertex fans: the faces around a vertex, linked through the edges they share there.
  {
    std::vector<int64_t> start(r.vertices + 1, 0);
    for (Eigen::Index f = 0; f < m.num_faces(); ++f)
      for (int k = 0; k < 3; ++k) ++start[m.faces(f, k) + 1];
    std::partial_sum(start.begin(), start.end(), start.begin());
    std::vector<std::pair<int, int>> links(start.back() * 2);  // (other vertex, slot) per incident face
    std::vector<int64_t> fill(start.begin(), start.end() - 1);
    for (Eigen::Index f = 0; f < m.num_faces(); ++f)
      for (int k = 0; k < 3; ++k) {
        const int v = m.faces(f, k);
        const int64_t slot = fill[v]++;
        const int local = static_cast<int>(slot - start[v]);
        links[2 * slot] = {m.faces(f, (k + 1) % 3), local};
        links[2 * slot + 1] = {m.faces(f, (k + 2) % 3), local};
      }
    for (int64_t v = 0; v < r.vertices; ++v) {
      const int64_t n = start[v + 1] - start[v];
      if (n == 0) continue;
      auto* b = links.data() + 2 * start[v];
      std::sort(b, b + 2 * n);
      UnionFind fan(n);
      for (int64_t i = 1; i < 2 * n; ++i)
        if (b[i].first == b[i - 1].first) fan.unite(b[i].second, b[i - 1].second);
      int64_t fans = 0;
      for (int64_t i = 0; i < n; ++i) fans += fan.find(i) == i;
      if (fans > 1) ++r.non_manifold_vertices;
    }
  }
  r.area_m2 = soup_area(m);
  const bool combinatorially_closed = r.boundary_edges == 0 && r.non_manifold_edges == 0 &&
                                      r.inconsistent_edges == 0 && r.non_manifold_vertices == 0;
  if (!combinatorially_closed) {
    r.volume_m3 = signed_volume(m);
    r.closed = r.boundary_edges == 0 && r.non_manifold_edges == 0 && r.non_manifold_vertices == 0;
    return r;
  }
  SurfaceMesh sm;
  if (to_surface_mesh(m, sm) >= 0) {
    r.volume_m3 = signed_volume(m);
    return r;
  }
  r.closed = CGAL::is_closed(sm);
  if (r.closed) {
    // PMP::is_outward_oriented requires a non-degenerate neighbourhood of the extreme vertex (a
    // CGAL precondition, unchecked in release builds): a closed mesh that encloses no volume (e.g.
    // two triangles back to back) is reported as "zero volume" without asking it.
    const double diag = (m.bbox_max() - m.bbox_min()).norm();
    const double soup = signed_volume(m);
    if (std::abs(soup) <= 1e-12 * diag * diag * diag) {
      r.outward = true;
      r.volume_m3 = soup;
      return r;
    }
    r.outward = PMP::is_outward_oriented(sm);
    r.volume_m3 = PMP::volume(sm);
    r.area_m2 = PMP::area(sm);
  }
  return r;
}

void require_watertight(const TriangleMesh& mesh, const std::string& what) {
  const MeshReport r = check_mesh(mesh);
  if (!r.ok()) throw InputError(what + ": " + r.problem());
}

int64_t orient_outward(TriangleMesh& m) {
  const Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor> before = m.faces;
  // 1. Consistent orientation: breadth-first over faces through manifold edges, flipping a face whose
  //    shared edge runs the same way as its already-visited neighbour's.
  const std::vector<HalfEdge> he = half_edges(m);
  std::vector<std::vector<std::pair<int64_t, int64_t>>> adj(m.num_faces());  // neighbour face
  for (size_t i = 0; i + 1 < he.size();) {
    size_t j = i;
    while (j < he.size() && he[j].key == he[i].key) ++j;
    if (j - i == 2) {
      adj[he[i].face].push_back({he[i + 1].face, static_cast<int64_t>(he[i].key)});
      adj[he[i + 1].face].push_back({he[i].face, static_cast<int64_t>(he[i].key)});
    }
    i = j;
  }
  auto runs_forward = [&](int64_t f, uint64_t key) {  // does face f traverse edge key from min to max?
    const int lo = static_cast<int>(key >> 32), hi = static_cast<int>(key & 0xffffffffu);
    for (int k = 0; k < 3; ++k)
      if (m.faces(f, k) == lo && m.faces(f, (k + 1) % 3) == hi) return true;
    return false;
  };
  std::vector<char> seen(m.num_faces(), 0);
  for (int64_t s = 0; s < m.num_faces(); ++s) {
    if (seen[s]) continue;
    seen[s] = 1;
    std::queue<int64_t> q;
    q.push(s);
    while (!q.empty()) {
      const int64_t f = q.front();
      q.pop();
      for (auto [g, key] : adj[f]) {
        if (seen[g]) continue;
        seen[g] = 1;
        if (runs_forward(f, key) == runs_forward(g, key)) std::swap(m.faces(g, 1), m.faces(g, 2));
        q.push(g);
      }
    }
  }
  // 2. Outward: CGAL orients each component (and nested cavities) to bound a volume.
  SurfaceMesh sm;
  if (to_surface_mesh(m, sm) < 0 && CGAL::is_closed(sm)) {
    PMP::orient_to_bound_a_volume(sm);
    Eigen::Index f = 0;
    for (auto face : sm.faces()) {
      int k = 0;
      for (auto v : CGAL::vertices_around_face(sm.halfedge(face), sm)) m.faces(f, k++) = static_cast<int>(v.idx());
      ++f;
    }
  }
  int64_t flipped = 0;
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    // Same cyclic order = not flipped.
    const Eigen::RowVector3i a = before.row(f), b = m.faces.row(f);
    bool same = false;
    for (int k = 0; k < 3; ++k) same |= (a(0) == b(k) && a(1) == b((k + 1) % 3) && a(2) == b((k + 2) % 3));
    flipped += !same;
  }
  return flipped;
}

}  // namespace pong::datasets

namespace pong::datasets {

double mesh_volume(const TriangleMesh& mesh) {
  SurfaceMesh sm;
  if (to_surface_mesh(mesh, sm) >= 0 || !CGAL::is_closed(sm))
    throw InputError("mesh_volume: the mesh is not closed (" + check_mesh(mesh).problem() + ")");
  return PMP::volume(sm);
}

double mesh_area(const TriangleMesh& mesh) { return soup_area(mesh); }

}  // namespace pong::datasets
