// GroundTruthSurface (object.h): exact signed distance to a closed triangle mesh.
// CGAL's AABB tree finds the closest triangle; the sign comes from the angle-weighted pseudo-normal of
// the closest feature (Baerentzen & Aanaes, IEEE TVCG 2005): the face normal in a face's interior,
// the sum of the two face normals on an edge, the incident-angle-weighted sum of face normals at a
// vertex. For a closed, consistently oriented mesh, sign((p - c) . n) is then the inside/outside sign.
//
// Except next to a fold: decimation can leave a sliver triangle flipped over onto its neighbour (its
// normal points into the solid, the dihedral angle with the neighbour is near 360 deg). The edge's summed
// normal is then short and points anywhere, and points millimetres outside were reported inside (the
// teacup decimated to 50k triangles: 3 of 38,675 grid points). Faces around the vertices of such edges
// (normals at more than 120 deg) take the sign from CGAL's Side_of_triangle_mesh instead (ray shooting
// with exact predicates and a fixed seed: deterministic), built only for meshes that have folds.
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Simple_cartesian.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <memory>
#include <unordered_map>
#include <vector>

#include "datasets/cgal_mesh.h"
#include "datasets/core/error.h"
#include "datasets/object.h"

namespace pong::datasets {
namespace {

using K = CGAL::Simple_cartesian<double>;
using Triangles = std::vector<K::Triangle_3>;
using Primitive = CGAL::AABB_triangle_primitive<K, Triangles::const_iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;
using Eigen::Vector3d;
using SideOf = CGAL::Side_of_triangle_mesh<CgalMesh, CGAL::Exact_predicates_inexact_constructions_kernel>;

// Faces whose normals meet at more than this angle's cosine across an edge are a fold (see the top).
constexpr double kFoldCosine = -0.5;

// Closest point of triangle (a, b, c) to p and the feature it lies on (C. Ericson, "Real-Time
// Collision Detection", 2005, section 5.1.5). feature: 0-2 vertex a/b/c, 3-5 edge ab/bc/ca, 6 face.
Vector3d closest_on_triangle(const Vector3d& p, const Vector3d& a, const Vector3d& b, const Vector3d& c,
                             int* feature) {
  const Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return *feature = 0, a;
  const Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return *feature = 1, b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return *feature = 3, a + v * ab;
  }
  const Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return *feature = 2, c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return *feature = 5, a + w * ac;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return *feature = 4, b + w * (c - b);
  }
  const double denom = 1.0 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  return *feature = 6, a + ab * v + ac * w;
}

struct FoldTest {
  std::vector<uint8_t> near_fold;  // per face: a vertex of it is on a folded edge
  CgalMesh mesh;                   // the mesh again, for `side`
  std::unique_ptr<SideOf> side;
};

// The faces around the vertices of folded edges (fold_vertex, found with the edge normals) and the exact
// inside test for them; null when the mesh has no fold or is not a manifold surface (then the
// pseudo-normal signs are kept).
std::unique_ptr<FoldTest> find_folds(const TriangleMesh& mesh, const std::vector<uint8_t>& fold_vertex) {
  if (std::find(fold_vertex.begin(), fold_vertex.end(), 1) == fold_vertex.end()) return nullptr;
  auto t = std::make_unique<FoldTest>();
  const auto& F = mesh.faces;
  t->near_fold.resize(size_t(F.rows()));
  for (Eigen::Index f = 0; f < F.rows(); ++f) t->near_fold[size_t(f)] = fold_vertex[F(f, 0)] | fold_vertex[F(f, 1)] | fold_vertex[F(f, 2)];
  if (to_surface_mesh(mesh, t->mesh) >= 0) return nullptr;
  t->side = std::make_unique<SideOf>(t->mesh);
  (*t->side)(t->mesh.point(CgalMesh::Vertex_index(0)));  // builds its AABB tree now, not in a const query
  return t;
}

}  // namespace

struct GroundTruthSurface::Impl {
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> V;
  Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor> F;
  Triangles triangles;
  Tree tree;
  std::vector<Vector3d> face_normal;    // unit (zero for degenerate faces)
  std::vector<Vector3d> vertex_normal;  // angle-weighted, unit
  std::vector<Vector3d> edge_normal;    // 3 per face: edges (0,1), (1,2), (2,0); unit
  std::unique_ptr<FoldTest> folds;      // null: no fold, the pseudo-normal signs are exact
};

GroundTruthSurface::GroundTruthSurface(const TriangleMesh& mesh) : impl_(std::make_unique<Impl>()) {
  if (mesh.num_faces() == 0) throw InputError("GroundTruthSurface: the mesh has no triangles");
  Impl& m = *impl_;
  m.V = mesh.vertices;
  m.F = mesh.faces;
  const Eigen::Index nf = m.F.rows(), nv = m.V.rows();
  m.triangles.reserve(nf);
  m.face_normal.resize(nf);
  m.vertex_normal.assign(nv, Vector3d::Zero());
  m.edge_normal.assign(3 * nf, Vector3d::Zero());
  struct EdgeSum {
    Vector3d sum = Vector3d::Zero();  // of its faces' normals
    int first = -1;                   // its first face
  };
  std::unordered_map<uint64_t, EdgeSum> edge_sum;
  edge_sum.reserve(3 * nf / 2 + 1);
  std::vector<uint8_t> fold_vertex(nv, 0);
  auto key = [](int a, int b) {
    return static_cast<uint64_t>(std::min(a, b)) << 32 | static_cast<uint32_t>(std::max(a, b));
  };
  for (Eigen::Index f = 0; f < nf; ++f) {
    const Vector3d p[3] = {m.V.row(m.F(f, 0)), m.V.row(m.F(f, 1)), m.V.row(m.F(f, 2))};
    m.triangles.emplace_back(K::Point_3(p[0].x(), p[0].y(), p[0].z()), K::Point_3(p[1].x(), p[1].y(), p[1].z()),
                             K::Point_3(p[2].x(), p[2].y(), p[2].z()));
    const Vector3d n = (p[1] - p[0]).cross(p[2] - p[0]);
    const double len = n.norm();
    m.face_normal[f] = len > 0 ? Vector3d(n / len) : Vector3d::Zero();
    for (int k = 0; k < 3; ++k) {
      const Vector3d e1 = p[(k + 1) % 3] - p[k], e2 = p[(k + 2) % 3] - p[k];
      const double l1 = e1.norm(), l2 = e2.norm();
      if (l1 > 0 && l2 > 0) {
        const double angle = std::acos(std::clamp(e1.dot(e2) / (l1 * l2), -1.0, 1.0));
        m.vertex_normal[m.F(f, k)] += angle * m.face_normal[f];
      }
      const int a = m.F(f, k), b = m.F(f, (k + 1) % 3);
      EdgeSum& e = edge_sum[key(a, b)];
      if (e.first < 0) e.first = int(f);
      else if (m.face_normal[f].dot(m.face_normal[e.first]) < kFoldCosine) fold_vertex[a] = fold_vertex[b] = 1;
      e.sum += m.face_normal[f];
    }
  }
  for (auto& n : m.vertex_normal) n.normalize();
  m.folds = find_folds(mesh, fold_vertex);
  for (Eigen::Index f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) m.edge_normal[3 * f + k] = edge_sum.at(key(m.F(f, k), m.F(f, (k + 1) % 3))).sum.normalized();
  m.tree.insert(m.triangles.cbegin(), m.triangles.cend());
  m.tree.build();
  m.tree.accelerate_distance_queries();
}

GroundTruthSurface::~GroundTruthSurface() = default;
GroundTruthSurface::GroundTruthSurface(GroundTruthSurface&&) noexcept = default;
GroundTruthSurface& GroundTruthSurface::operator=(GroundTruthSurface&&) noexcept = default;

GroundTruthSurface::Query GroundTruthSurface::query(const Vector3d& p) const {
  const Impl& m = *impl_;
  const auto hit = m.tree.closest_point_and_primitive(K::Point_3(p.x(), p.y(), p.z()));
  const int f = static_cast<int>(hit.second - m.triangles.cbegin());
  const Vector3d a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
  int feature = 6;
  Query q;
  q.face = f;
  q.closest_point = closest_on_triangle(p, a, b, c, &feature);
  if (feature < 3) q.normal = m.vertex_normal[m.F(f, feature)];
  else if (feature < 6) q.normal = m.edge_normal[3 * f + (feature - 3)];
  else q.normal = m.face_normal[f];
  if (!q.normal.allFinite() || q.normal.squaredNorm() == 0) q.normal = m.face_normal[f];
  const Vector3d d = p - q.closest_point;
  const double dist = d.norm();
  q.signed_distance = d.dot(q.normal) < 0 ? -dist : dist;
  if (m.folds && m.folds->near_fold[f] && dist > 0) {
    const CGAL::Bounded_side b = (*m.folds->side)(CgalMesh::Point(p.x(), p.y(), p.z()));
    if (b != CGAL::ON_BOUNDARY && (b == CGAL::ON_BOUNDED_SIDE) != (q.signed_distance < 0)) {
      // The fold's pseudo-normal had the wrong side: the outward direction is along p - c.
      q.signed_distance = -q.signed_distance;
      q.normal = (q.signed_distance > 0 ? 1.0 : -1.0) * d / dist;
    }
  }
  return q;
}

double GroundTruthSurface::signed_distance(const Vector3d& p) const { return query(p).signed_distance; }

Vector3d GroundTruthSurface::closest_point(const Vector3d& p, Vector3d* outward_normal) const {
  const Query q = query(p);
  if (outward_normal) *outward_normal = q.normal;
  return q.closest_point;
}

}  // namespace pong::datasets
