// Concavity-driven convex decomposition: see concavity_decomposition.h for the method and the papers
// it follows (V-HACD, CoACD).
#include "surface/concavity_decomposition.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/boost/graph/helpers.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Count_stop_predicate.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/GarlandHeckbert_plane_policies.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>
#include <CGAL/convex_hull_3.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>
#include <optional>
#include <tuple>

#include "datasets/cgal_mesh.h"
#include "datasets/core/error.h"
#include "datasets/mesh_check.h"
#include "datasets/object.h"

namespace pong::surface {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using Eigen::Vector3d;
using Clock = std::chrono::steady_clock;

// Merging: how many inexact pairs are made exact at once (in parallel).
constexpr size_t kParallelExact = 4;

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// ---- Hulls ------------------------------------------------------------------------------------------

// A convex hull reduced to what the search needs: its vertices, outward planes n.x = d, volume.
// Fewer than 4 points or coplanar points give an empty hull (volume 0, no planes).
struct Hull {
  std::vector<Vector3d> vertices;
  std::vector<Eigen::Vector3i> faces;  // into vertices
  std::vector<Vector3d> n;
  std::vector<double> d;
  double volume = 0;
  bool solid() const { return !n.empty(); }
  // max over points of depth(x). A point stops being scanned as soon as one plane shows it cannot
  // beat the running maximum; the plane that stopped the previous point is tried first (the points
  // come in voxel order, so neighbours are usually stopped by the same plane): about O(points)
  // instead of O(points x faces), with the same result.
  template <class Get>
  double max_depth(size_t count, size_t stride, const Get& get) const {
    if (n.empty()) return 0;
    double best = 0;
    size_t last = 0;
    for (size_t i = 0; i < count; i += stride) {
      const Vector3d x = get(i);
      if (d[last] - n[last].dot(x) <= best) continue;
      double m = 1e300;
      size_t f = 0;
      for (; f < n.size(); ++f) {
        m = std::min(m, d[f] - n[f].dot(x));
        if (m <= best) break;
      }
      if (f < n.size()) last = f;
      else best = m;
    }
    return best;
  }
  // Distance from an inside point to the hull's boundary (0 outside or for an empty hull).
  double depth(const Vector3d& x) const {
    double m = 1e300;
    for (size_t f = 0; f < n.size(); ++f) m = std::min(m, d[f] - n[f].dot(x));
    return n.empty() ? 0.0 : std::max(0.0, m);
  }
};

// A convex hull in a canonical form: vertices in lexicographic (x, y, z) order; every planar facet
// fanned from its smallest vertex; triangles outward, each starting at its smallest vertex, sorted.
// Why: CGAL's quickhull (convex_hull_3) keeps the horizon of each step in a std::map keyed by vertex
// handles, i.e. by heap address, so the order of the vertices and faces it returns, and how it
// triangulates a facet with more than three coplanar vertices, change from run to run and from thread
// to thread (the hull itself does not: its vertices are exactly the extreme input points, CGAL's
// predicates being exact). Everything downstream sums over that order (volumes, centroids) or jitters
// the points by their position in it (hull_of), so without this two runs differ in their last bits
// and then in their merges.
struct CanonicalHull {
  std::vector<Vector3d> vertices;
  std::vector<Eigen::Vector3i> faces;  // empty when the points are flat (coplanar, collinear, < 4)
};

bool lex_less(const Vector3d& a, const Vector3d& b) {
  return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
}

CanonicalHull canonical_hull(const std::vector<Point>& pts) {
  using Mesh = CGAL::Surface_mesh<Point>;
  CanonicalHull out;
  Mesh sm;
  if (pts.size() >= 4) CGAL::convex_hull_3(pts.begin(), pts.end(), sm);
  else
    for (const auto& p : pts) sm.add_vertex(p);
  // Vertices: sorted; `rank` maps a CGAL vertex index to its sorted position.
  std::vector<Mesh::Vertex_index> vs(sm.vertices().begin(), sm.vertices().end());
  auto coords = [&](Mesh::Vertex_index v) { return Vector3d(sm.point(v).x(), sm.point(v).y(), sm.point(v).z()); };
  std::sort(vs.begin(), vs.end(), [&](Mesh::Vertex_index a, Mesh::Vertex_index b) { return lex_less(coords(a), coords(b)); });
  std::vector<int> rank(sm.number_of_vertices() + sm.number_of_removed_vertices(), -1);
  for (size_t i = 0; i < vs.size(); ++i) rank[vs[i].idx()] = int(i), out.vertices.push_back(coords(vs[i]));
  // Flat input: CGAL returns a triangulated polygon (open) or isolated vertices.
  if (sm.number_of_faces() < 4 || !CGAL::is_closed(sm)) return out;
  // Planar facets: union-find over triangles joined across an edge when the four points are exactly coplanar.
  std::vector<int> parent(sm.number_of_faces() + sm.number_of_removed_faces());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int f) {
    while (parent[size_t(f)] != f) f = parent[size_t(f)] = parent[size_t(parent[size_t(f)])];
    return f;
  };
  for (auto h : sm.halfedges()) {
    const auto f = sm.face(h), g = sm.face(sm.opposite(h));
    if (f.idx() >= g.idx()) continue;
    const Point &a = sm.point(sm.source(h)), &b = sm.point(sm.target(h)), &c = sm.point(sm.target(sm.next(h)));
    const Point& d = sm.point(sm.target(sm.next(sm.opposite(h))));
    if (CGAL::coplanar(a, b, c, d)) parent[size_t(find(int(f.idx())))] = find(int(g.idx()));
  }
  auto facet = [&](Mesh::Halfedge_index h) { return find(int(sm.face(h).idx())); };
  // Each facet's boundary, walked in the faces' (outward) orientation from one boundary halfedge.
  std::vector<char> walked(parent.size(), 0);
  std::vector<int> ring;
  for (auto h0 : sm.halfedges()) {
    const int fc = facet(h0);
    if (walked[size_t(fc)] || facet(sm.opposite(h0)) == fc) continue;
    walked[size_t(fc)] = 1;
    ring.clear();
    auto h = h0;
    do {
      ring.push_back(rank[sm.source(h).idx()]);
      h = sm.next(h);  // the next boundary halfedge leaving target(h): turn through the facet's inner edges
      while (facet(sm.opposite(h)) == fc) h = sm.next(sm.opposite(h));
    } while (h != h0 && ring.size() <= sm.number_of_vertices());
    std::rotate(ring.begin(), std::min_element(ring.begin(), ring.end()), ring.end());
    for (size_t i = 1; i + 1 < ring.size(); ++i) out.faces.emplace_back(ring[0], ring[i], ring[i + 1]);
  }
  std::sort(out.faces.begin(), out.faces.end(),
            [](const Eigen::Vector3i& a, const Eigen::Vector3i& b) { return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3); });
  return out;
}

Hull hull_of(const std::vector<Vector3d>& points) {
  Hull h;
  if (points.size() < 4) {
    h.vertices = points;
    return h;
  }
  // Samples on flat faces are exactly coplanar, which sends CGAL's filtered predicates to exact (GMP)
  // arithmetic most of the time; a deterministic jitter of 1e-9 of the box size breaks the ties.
  // (These hulls only judge parts; the pieces' hulls are built from the unjittered points.) The jitter
  // of a point depends on its position in `points`, which is why that order must be deterministic.
  Eigen::AlignedBox3d in;
  for (const auto& p : points) in.extend(p);
  const double jitter = 1e-9 * in.sizes().maxCoeff();
  std::vector<Point> pts;
  pts.reserve(points.size());
  uint64_t state = 0x9e3779b97f4a7c15ull;
  auto next = [&] {  // splitmix64 -> [-1, 1)
    state += 0x9e3779b97f4a7c15ull;
    uint64_t z = state;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return double((z ^ (z >> 31)) >> 11) * 0x1.0p-52 - 1.0;
  };
  for (const auto& p : points) {
    const double a = next(), b = next(), c = next();
    pts.emplace_back(p.x() + jitter * a, p.y() + jitter * b, p.z() + jitter * c);
  }
  CanonicalHull ch = canonical_hull(pts);
  h.vertices = std::move(ch.vertices);
  if (ch.faces.empty()) return h;  // coplanar input
  h.faces = std::move(ch.faces);
  Eigen::AlignedBox3d box;
  for (const auto& v : h.vertices) box.extend(v);
  const double scale2 = box.sizes().squaredNorm();
  const Vector3d c = std::accumulate(h.vertices.begin(), h.vertices.end(), Vector3d(Vector3d::Zero())) / double(h.vertices.size());
  double vol = 0;
  for (const auto& t : h.faces) {
    const Vector3d &q0 = h.vertices[size_t(t[0])], &q1 = h.vertices[size_t(t[1])], &q2 = h.vertices[size_t(t[2])];
    const Vector3d nn = (q1 - q0).cross(q2 - q0);
    vol += (q0 - c).dot((q1 - c).cross(q2 - c)) / 6;
    if (!(nn.norm() > 1e-10 * scale2)) continue;  // a sliver: its normal is rounding noise
    h.n.push_back(nn.normalized());
    h.d.push_back(h.n.back().dot(q0));
  }
  h.volume = std::abs(vol);
  if (vol < 0)  // CGAL's faces are outward; keep the planes outward whatever happens
    for (size_t f = 0; f < h.n.size(); ++f) h.n[f] = -h.n[f], h.d[f] = -h.d[f];
  return h;
}

// A final piece: the canonical hull of unjittered points. Throws NumericalError when they are flat.
ConvexPiece piece_of(const std::vector<Vector3d>& points) {
  std::vector<Point> pts;
  pts.reserve(points.size());
  for (const auto& p : points) pts.emplace_back(p.x(), p.y(), p.z());
  const CanonicalHull ch = canonical_hull(pts);
  if (ch.faces.empty()) throw NumericalError("convex decomposition: a piece's points are coplanar");
  ConvexPiece piece;
  piece.mesh.vertices.resize(Eigen::Index(ch.vertices.size()), 3);
  for (size_t i = 0; i < ch.vertices.size(); ++i) piece.mesh.vertices.row(Eigen::Index(i)) = ch.vertices[i].transpose();
  piece.mesh.faces.resize(Eigen::Index(ch.faces.size()), 3);
  for (size_t i = 0; i < ch.faces.size(); ++i) piece.mesh.faces.row(Eigen::Index(i)) = ch.faces[i].transpose();
  piece.volume_m3 = datasets::signed_volume(piece.mesh);
  if (piece.volume_m3 < 0) {  // CGAL's faces are outward; keep them so whatever happens
    piece.mesh.faces.col(1).swap(piece.mesh.faces.col(2));
    piece.volume_m3 = -piece.volume_m3;
  }
  return piece;
}

// ---- Merge hulls of bounded size ---------------------------------------------------------------------

// A Fibonacci lattice of `count` unit directions on the sphere (deterministic, nearly uniform: the
// largest angle from any direction to the nearest one is about 2 / sqrt(count) rad).
std::vector<Vector3d> fibonacci_directions(int count) {
  std::vector<Vector3d> dirs;
  dirs.reserve(size_t(count));
  const double golden = M_PI * (3 - std::sqrt(5.0));
  for (int i = 0; i < count; ++i) {
    const double z = 1 - (2 * i + 1) / double(count), r = std::sqrt(std::max(0.0, 1 - z * z)), phi = golden * i;
    dirs.emplace_back(r * std::cos(phi), r * std::sin(phi), z);
  }
  return dirs;
}

// A point set reduced to its extreme points in fixed directions u_k: per direction, the point with the
// largest u_k.x (the first of ties) and that value. Why: a merge is judged on the hull the piece will
// have, the hull of its leaves' mesh polygons, and on a 100k-triangle mesh a leaf hull has thousands
// of vertices. The hull of the extreme points lies inside it and within about R theta^2 / 2 of it (R
// the piece's radius, theta the largest angle from a direction to its nearest u_k: ~0.8% of R for
// the default 256 directions, ~0.2% for 1024), whatever the mesh resolution. The extremes of a union are the better of the two
// sets' extremes per direction, so a merged group's are computed in O(directions) from its two
// groups', never from the polygons again.
struct Extremes {
  std::vector<Vector3d> point;  // per direction
  std::vector<double> value;    // u_k . point[k]
  bool empty() const { return point.empty(); }
};

Extremes extremes_of(const std::vector<Vector3d>& points, const std::vector<Vector3d>& dirs) {
  Extremes e;
  if (points.empty()) return e;
  e.point.assign(dirs.size(), points[0]);
  e.value.assign(dirs.size(), -1e300);
  for (const Vector3d& x : points)
    for (size_t k = 0; k < dirs.size(); ++k) {
      const double t = dirs[k].dot(x);
      if (t > e.value[k]) e.value[k] = t, e.point[k] = x;
    }
  return e;
}

// The extremes of the union (a's point on ties, so the result does not depend on anything but a, b).
Extremes union_of(const Extremes& a, const Extremes& b) {
  if (a.empty()) return b;
  if (b.empty()) return a;
  Extremes e = a;
  for (size_t k = 0; k < e.point.size(); ++k)
    if (b.value[k] > e.value[k]) e.value[k] = b.value[k], e.point[k] = b.point[k];
  return e;
}

// The distinct extreme points, in lexicographic order (the hull input of a judged merge).
std::vector<Vector3d> distinct_points(const Extremes& e) {
  std::vector<Vector3d> out = e.point;
  std::sort(out.begin(), out.end(), lex_less);
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// ---- Voxels -----------------------------------------------------------------------------------------

struct Voxels {
  Vector3d origin;  // centre of voxel (0, 0, 0)
  double h = 0;
  int nx = 0, ny = 0, nz = 0;
  std::vector<int> solid;            // ids of solid voxels (ascending)
  std::vector<float> sd;             // signed distance at every voxel centre
  std::vector<char> band;            // per voxel: sd is exact (centre within 2 h of a triangle's box)
  std::vector<int> sample_of;        // per voxel: its surface sample or -1
  std::vector<Vector3d> samples;     // closest mesh points of the solid voxels near the surface
  std::vector<int> offsets26;        // neighbour id offsets
  std::vector<int> offsets6;

  int id(int i, int j, int k) const { return (i * ny + j) * nz + k; }
  Vector3d centre(int v) const {
    const int k = v % nz, j = (v / nz) % ny, i = v / (nz * ny);
    return origin + h * Vector3d(i, j, k);
  }
  int voxel_at(const Vector3d& x) const {
    const Vector3d g = (x - origin) / h;
    const int i = std::clamp(int(std::lround(g.x())), 0, nx - 1), j = std::clamp(int(std::lround(g.y())), 0, ny - 1),
              k = std::clamp(int(std::lround(g.z())), 0, nz - 1);
    return id(i, j, k);
  }
  bool inside(int v) const { return sd[size_t(v)] < 0; }
  // Trilinear interpolation of the signed distance (accurate to about h near the surface; far
  // outside the grid it is clamped, which only underestimates distances there).
  double sd_at(const Vector3d& x) const {
    const Vector3d g = (x - origin) / h;
    const int i = std::clamp(int(std::floor(g.x())), 0, nx - 2), j = std::clamp(int(std::floor(g.y())), 0, ny - 2),
              k = std::clamp(int(std::floor(g.z())), 0, nz - 2);
    const double u = std::clamp(g.x() - i, 0.0, 1.0), v = std::clamp(g.y() - j, 0.0, 1.0), w = std::clamp(g.z() - k, 0.0, 1.0);
    auto at = [&](int a, int b, int c) { return double(sd[size_t(id(i + a, j + b, k + c))]); };
    const double c00 = at(0, 0, 0) * (1 - u) + at(1, 0, 0) * u, c10 = at(0, 1, 0) * (1 - u) + at(1, 1, 0) * u;
    const double c01 = at(0, 0, 1) * (1 - u) + at(1, 0, 1) * u, c11 = at(0, 1, 1) * (1 - u) + at(1, 1, 1) * u;
    return (c00 * (1 - v) + c10 * v) * (1 - w) + (c01 * (1 - v) + c11 * v) * w;
  }
  // An upper bound of the exact signed distance at x. The distance is 1-Lipschitz, so sd(x) <= ub(c) +
  // |x - c| for each of the 8 voxel centres c around x, with ub(c) an upper bound at c: the exact value
  // in the band; outside it the chamfer value (an overestimate, the sign being exact); inside it -2 h
  // (off the band a centre is more than 2 h from every triangle). Near the surface this is within a
  // fraction of h of the truth, where the trilinear estimate can be off by ~sqrt(3) h either way.
  double sd_upper(const Vector3d& x) const {
    const Vector3d gx = (x - origin) / h;
    const int i = std::clamp(int(std::floor(gx.x())), 0, nx - 2), j = std::clamp(int(std::floor(gx.y())), 0, ny - 2),
              k = std::clamp(int(std::floor(gx.z())), 0, nz - 2);
    double best = 1e300;
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b)
        for (int c = 0; c < 2; ++c) {
          const int v = id(i + a, j + b, k + c);
          const double sv = band[size_t(v)] || sd[size_t(v)] > 0 ? double(sd[size_t(v)]) : -2 * h;
          best = std::min(best, sv + (x - centre(v)).norm());
        }
    return best + 1e-6 * h;  // sd is stored in float (relative rounding ~6e-8)
  }
  double volume_share(int v) const { return std::clamp(0.5 - double(sd[size_t(v)]) / h, 0.0, 1.0) * h * h * h; }
};

// Which voxel centres are inside the mesh, from its winding number along the grid lines parallel to
// x: a line (y_j, z_k) crosses triangle f at some x with sign -sign(n_f.x) (entering through an outward
// face means n.x < 0), and the winding number at a centre is the sum over the crossings before it;
// inside = winding > 0.
// Why not the sign of GroundTruthSurface's signed distance: its angle-weighted pseudo-normal sign
// assumes a mesh that does not fold over itself, and coarse marching-cubes meshes do (a 16^3
// reconstruction gave voxels 7 h outside the bounding box a negative distance; those solid voxels
// reached the grid border, where the neighbour offsets leave the grid: the crash of the merge step).
// The winding number is exact for any closed, consistently oriented mesh, folded or not: the
// point-in-triangle tests use CGAL's exact orientation predicate in the (y, z) plane, and a line through
// an edge or a vertex is moved symbolically by (eps, eps^2) (simulation of simplicity), so of the
// triangles sharing an edge exactly one is crossed, and every closed line sums to zero.
std::vector<char> inside_by_winding(const TriangleMesh& mesh, const Voxels& g) {
  using P2 = K::Point_2;
  // Side of the moved point p + (eps, eps^2) of the directed line u -> v (never 0 for u != v).
  auto side = [](const P2& u, const P2& v, const P2& p) {
    const CGAL::Orientation o = CGAL::orientation(u, v, p);
    if (o != CGAL::COLLINEAR) return int(o);
    // cross(v - u, (eps, eps^2)) = (v - u).x eps^2 - (v - u).y eps: the eps term leads.
    if (v.y() != u.y()) return v.y() < u.y() ? 1 : -1;
    return v.x() > u.x() ? 1 : -1;
  };
  struct Crossing {
    int column;  // j * nz + k
    double x;
    int dir;     // +1 entering, -1 leaving (moving towards +x)
    bool operator<(const Crossing& o) const { return std::tie(column, x, dir) < std::tie(o.column, o.x, o.dir); }
  };
  std::vector<Crossing> crossings;
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const Vector3d a = mesh.vertices.row(mesh.faces(f, 0)), b = mesh.vertices.row(mesh.faces(f, 1)),
                   c = mesh.vertices.row(mesh.faces(f, 2));
    const P2 A(a.y(), a.z()), B(b.y(), b.z()), C(c.y(), c.z());
    const CGAL::Orientation o = CGAL::orientation(A, B, C);
    if (o == CGAL::COLLINEAR) continue;  // parallel to x: no moved line crosses it
    const double ylo = std::min({a.y(), b.y(), c.y()}), yhi = std::max({a.y(), b.y(), c.y()});
    const double zlo = std::min({a.z(), b.z(), c.z()}), zhi = std::max({a.z(), b.z(), c.z()});
    // Candidate lines, one more on each side than the box needs (the exact test decides).
    const int j0 = std::max(0, int(std::floor((ylo - g.origin.y()) / g.h)) - 1), j1 = std::min(g.ny - 1, int(std::ceil((yhi - g.origin.y()) / g.h)) + 1);
    const int k0 = std::max(0, int(std::floor((zlo - g.origin.z()) / g.h)) - 1), k1 = std::min(g.nz - 1, int(std::ceil((zhi - g.origin.z()) / g.h)) + 1);
    for (int j = j0; j <= j1; ++j)
      for (int k = k0; k <= k1; ++k) {
        const Vector3d centre = g.centre(g.id(0, j, k));  // the same bits as the voxel centres
        const P2 p(centre.y(), centre.z());
        if (side(A, B, p) != int(o) || side(B, C, p) != int(o) || side(C, A, p) != int(o)) continue;
        // x of the crossing from barycentric weights (rounding here only moves it by ~1e-16 m).
        auto cross = [](const P2& u, const P2& v, const P2& q) {
          return (u.x() - q.x()) * (v.y() - q.y()) - (u.y() - q.y()) * (v.x() - q.x());
        };
        const double wa = cross(B, C, p), wb = cross(C, A, p), wc = cross(A, B, p), sum = wa + wb + wc;
        double x = sum != 0 ? (wa * a.x() + wb * b.x() + wc * c.x()) / sum : (a.x() + b.x() + c.x()) / 3;
        x = std::clamp(x, std::min({a.x(), b.x(), c.x()}), std::max({a.x(), b.x(), c.x()}));
        crossings.push_back({j * g.nz + k, x, o == CGAL::NEGATIVE ? 1 : -1});
      }
  }
  std::sort(crossings.begin(), crossings.end());
  std::vector<char> inside(size_t(g.nx) * g.ny * g.nz, 0);
  for (size_t t = 0; t < crossings.size();) {
    const int column = crossings[t].column, j = column / g.nz, k = column % g.nz;
    int winding = 0;
    for (int i = 0; i < g.nx; ++i) {
      const double x = g.centre(g.id(i, j, k)).x();
      while (t < crossings.size() && crossings[t].column == column && crossings[t].x < x) winding += crossings[t++].dir;
      inside[size_t(g.id(i, j, k))] = winding > 0;
    }
    while (t < crossings.size() && crossings[t].column == column) ++t;
  }
  return inside;
}

Voxels voxelise(const TriangleMesh& mesh, const datasets::GroundTruthSurface& gt, int resolution) {
  Voxels g;
  const Vector3d lo = mesh.bbox_min(), hi = mesh.bbox_max();
  g.h = (hi - lo).maxCoeff() / resolution;
  const int pad = 2;  // border voxel centres are 2 h outside the bounding box, never solid: neighbours stay in the grid
  g.origin = lo - pad * g.h * Vector3d::Ones();
  const Eigen::Vector3i n = (((hi - lo) / g.h).array().ceil().cast<int>() + 2 * pad + 1).matrix();
  g.nx = n.x(), g.ny = n.y(), g.nz = n.z();
  const size_t total = size_t(g.nx) * g.ny * g.nz;
  for (int a = -1; a <= 1; ++a)
    for (int b = -1; b <= 1; ++b)
      for (int c = -1; c <= 1; ++c) {
        if (a == 0 && b == 0 && c == 0) continue;
        g.offsets26.push_back((a * g.ny + b) * g.nz + c);
        if (std::abs(a) + std::abs(b) + std::abs(c) == 1) g.offsets6.push_back((a * g.ny + b) * g.nz + c);
      }
  // Signs everywhere from the winding number (inside_by_winding). Exact distances only near the
  // surface: voxels whose centre is within 2 h (L-inf) of a triangle's box. Far from the mesh an AABB
  // closest-point query is slow and only a rough magnitude is needed (the hull-outside term reads it):
  // a two-sweep chamfer transform from the band.
  const std::vector<char> inside = inside_by_winding(mesh, g);
  std::vector<char> near(total, 0);
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    Vector3d a = mesh.vertices.row(mesh.faces(f, 0)), lo3 = a, hi3 = a;
    for (int k = 1; k < 3; ++k) {
      const Vector3d x = mesh.vertices.row(mesh.faces(f, k));
      lo3 = lo3.cwiseMin(x), hi3 = hi3.cwiseMax(x);
    }
    const Eigen::Vector3i i0 = ((lo3 - g.origin) / g.h - 2 * Vector3d::Ones()).array().ceil().cast<int>().max(0).matrix();
    const Eigen::Vector3i i1 = ((hi3 - g.origin) / g.h + 2 * Vector3d::Ones()).array().floor().cast<int>().matrix();
    for (int i = i0.x(); i <= std::min(i1.x(), g.nx - 1); ++i)
      for (int j = i0.y(); j <= std::min(i1.y(), g.ny - 1); ++j)
        for (int k = i0.z(); k <= std::min(i1.z(), g.nz - 1); ++k) near[size_t(g.id(i, j, k))] = 1;
  }
  std::vector<int> band_ids;
  for (size_t v = 0; v < total; ++v)
    if (near[v]) band_ids.push_back(int(v));
  const float inf = 1e30f;
  g.sd.assign(total, inf);
  std::vector<Vector3d> closest(total, Vector3d::Zero());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, band_ids.size()), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t t = r.begin(); t != r.end(); ++t) {
      const size_t v = size_t(band_ids[t]);
      const auto q = gt.query(g.centre(int(v)));
      g.sd[v] = float(inside[v] ? -std::abs(q.signed_distance) : std::abs(q.signed_distance));
      closest[v] = q.closest_point;
    }
  });
  {  // chamfer transform of |sd| from the band (26 neighbours, weights h |offset|), forward then backward
    std::vector<float> m(total);
    for (size_t v = 0; v < total; ++v) m[v] = near[v] ? std::abs(g.sd[v]) : inf;
    auto relax = [&](int i, int j, int k, int sign) {
      const size_t v = size_t(g.id(i, j, k));
      if (near[v]) return;
      float best = m[v];
      for (int a = -1; a <= 1; ++a)
        for (int b = -1; b <= 1; ++b)
          for (int c = -1; c <= 1; ++c) {
            const int order = a != 0 ? a : (b != 0 ? b : c);  // neighbours already swept
            if (order != -sign) continue;
            const int ii = i + a, jj = j + b, kk = k + c;
            if (ii < 0 || jj < 0 || kk < 0 || ii >= g.nx || jj >= g.ny || kk >= g.nz) continue;
            best = std::min(best, m[size_t(g.id(ii, jj, kk))] + float(g.h * std::sqrt(double(a * a + b * b + c * c))));
          }
      m[v] = best;
    };
    for (int i = 0; i < g.nx; ++i)
      for (int j = 0; j < g.ny; ++j)
        for (int k = 0; k < g.nz; ++k) relax(i, j, k, +1);
    for (int i = g.nx - 1; i >= 0; --i)
      for (int j = g.ny - 1; j >= 0; --j)
        for (int k = g.nz - 1; k >= 0; --k) relax(i, j, k, -1);
    for (size_t v = 0; v < total; ++v)
      if (!near[v]) g.sd[v] = inside[v] ? -m[v] : m[v];
  }
  g.band = near;
  const double band = 0.5 * std::sqrt(3.0) * g.h;
  g.sample_of.assign(total, -1);
  for (size_t v = 0; v < total; ++v) {
    if (!(g.sd[v] < band)) continue;
    // Never solid on the grid's border layer (there the centre is 2 h outside the bounding box, so the
    // winding number is 0 and |sd| >= 2 h anyway): every part's 26 neighbour offsets stay in the grid.
    const int k = int(v % size_t(g.nz)), j = int((v / size_t(g.nz)) % size_t(g.ny)), i = int(v / (size_t(g.nz) * g.ny));
    if (i == 0 || j == 0 || k == 0 || i == g.nx - 1 || j == g.ny - 1 || k == g.nz - 1) continue;
    g.solid.push_back(int(v));
    if (g.sd[v] > -band) {
      g.sample_of[v] = int(g.samples.size());
      g.samples.push_back(closest[v]);
    }
  }
  return g;
}

// ---- Mesh polygons -----------------------------------------------------------------------------------

using Polygon = std::vector<Vector3d>;

// A part's share of the input mesh: convex polygons (pieces of its triangles), stored flat.
struct Polygons {
  std::vector<Vector3d> pts;
  std::vector<uint32_t> end;  // polygon i is pts[end[i-1] .. end[i])
  size_t size() const { return end.size(); }
  void add(const Polygon& p) {
    pts.insert(pts.end(), p.begin(), p.end());
    end.push_back(uint32_t(pts.size()));
  }
  void append(const Polygons& o) {
    const uint32_t base = uint32_t(pts.size());
    pts.insert(pts.end(), o.pts.begin(), o.pts.end());
    for (uint32_t e : o.end) end.push_back(base + e);
  }
  Polygon at(size_t i) const { return Polygon(pts.begin() + (i ? end[i - 1] : 0), pts.begin() + end[i]); }
  void clear() { pts.clear(), end.clear(); }
  bool empty() const { return end.empty(); }
};

struct Plane {
  Vector3d n = Vector3d::UnitX();
  double d = 0;
  double side(const Vector3d& x) const { return n.dot(x) - d; }
};

// Sutherland-Hodgman: the parts of a convex polygon with side >= 0 and <= 0.
void clip(const Polygon& poly, const Plane& pl, Polygon& pos, Polygon& neg) {
  pos.clear(), neg.clear();
  const size_t n = poly.size();
  for (size_t i = 0; i < n; ++i) {
    const Vector3d &a = poly[i], &b = poly[(i + 1) % n];
    const double sa = pl.side(a), sb = pl.side(b);
    if (sa >= 0) pos.push_back(a);
    if (sa <= 0) neg.push_back(a);
    if ((sa > 0 && sb < 0) || (sa < 0 && sb > 0)) {
      // Computed from the lexicographically smaller end, so the two polygons sharing this edge get the
      // same bits (near-duplicate points would make sliver hull faces).
      const bool ab = std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
      const Vector3d& p = ab ? a : b;
      const Vector3d& q = ab ? b : a;
      const double sp = ab ? sa : sb, sq = ab ? sb : sa;
      const Vector3d x = p + (sp / (sp - sq)) * (q - p);
      pos.push_back(x), neg.push_back(x);
    }
  }
  if (pos.size() < 3) pos.clear();
  if (neg.size() < 3) neg.clear();
}

// The (unnormalised) normal of a planar polygon, Newell's method (robust for slivers).
Vector3d newell_normal(const Polygon& poly) {
  Vector3d n = Vector3d::Zero();
  for (size_t i = 0; i < poly.size(); ++i) {
    const Vector3d &a = poly[i], &b = poly[(i + 1) % poly.size()];
    n += Vector3d((a.y() - b.y()) * (a.z() + b.z()), (a.z() - b.z()) * (a.x() + b.x()), (a.x() - b.x()) * (a.y() + b.y()));
  }
  return n;
}

// A part's hull input: its polygons' distinct points in a fixed order (hull_of's jitter depends on
// the order), then its cap voxel centres.
std::vector<Vector3d> hull_input(const Polygons& polys, const std::vector<Vector3d>& caps) {
  std::vector<Vector3d> pts = polys.pts;
  std::sort(pts.begin(), pts.end(), lex_less);
  pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
  pts.insert(pts.end(), caps.begin(), caps.end());
  return pts;
}

// ---- Parts ------------------------------------------------------------------------------------------

// A connected set of solid voxels, its hull and its concavity.
struct Part {
  std::vector<int> voxels;       // ascending ids
  std::vector<Vector3d> points;  // hull input: surface samples + cap voxel centres (the polygons' points + caps once adopted)
  std::vector<Vector3d> caps;    // the cap voxel centres (inside voxels next to a cut)
  Polygons polys;                // its pieces of the mesh triangles (kept parts only)
  Polygons full;                 // with a proxy (ConcavityOptions::proxy_faces): its pieces of the input
                                 // mesh's own triangles (polys are then the proxy's); empty otherwise
  std::vector<int> samples;      // its surface samples
  Hull hull;
  // A kept part whose hull has more than merge_exact_points vertices (fine meshes) is judged (depth,
  // outside) on the hull of that hull's extreme points in merge_directions directions, as a merge is;
  // empty: judged on `hull`.
  Hull bounded;
  const Hull& judged() const { return bounded.vertices.empty() ? hull : bounded; }
  double volume = 0;  // voxel estimate of the mesh volume in the part (m^3)
  // The hull volume its excess volume is measured on (a kept part: the hull of its voxel samples, see
  // Decomposer::adopt); < 0: hull.volume.
  double excess_hull_volume = -1;
  double depth = 0, outside = 0, concavity = 0;
  double excess() const { return std::max(0.0, (excess_hull_volume >= 0 ? excess_hull_volume : hull.volume) - volume); }
  Extremes extremes;  // merging: the extreme points of its leaves' polygons (empty: judged on all hull vertices)
};

// Per-thread scratch: a stamp per voxel marks membership without clearing.
struct Scratch {
  std::vector<int> stamp;
  int tag = 0;
  std::vector<int> comp;  // voxel -> component of the split being distributed (-1 elsewhere)
};

class Decomposer {
 public:
  Decomposer(const Voxels& g, const ConcavityOptions& o, double diag)
      : g_(g), o_(o), coplanar_(1e-9 * diag), directions_(fibonacci_directions(o.merge_directions)) {}

  // c = max(depth, outside, k cbrt(excess volume)): CoACD's max(h, k R_v) with h taken both ways
  // (part surface inside the hull: depth; hull surface outside the mesh: outside).
  double concavity_of(const Part& p) const { return std::max({p.depth, p.outside, o_.volume_weight * std::cbrt(p.excess())}); }

  double concavity_without_outside(const Part& p) const { return std::max(p.depth, o_.volume_weight * std::cbrt(p.excess())); }

  // The largest signed distance to the mesh over 7 points per hull face (centroid, edge midpoints,
  // points halfway from the centroid to the vertices); hull vertices are on the mesh.
  double outside_of(const Hull& hull) const {
    double w = 0;
    for (const auto& f : hull.faces) {
      const Vector3d &a = hull.vertices[size_t(f[0])], &b = hull.vertices[size_t(f[1])], &c = hull.vertices[size_t(f[2])];
      const Vector3d m = (a + b + c) / 3;
      for (const Vector3d& x : {m, Vector3d(0.5 * (a + b)), Vector3d(0.5 * (b + c)), Vector3d(0.5 * (c + a)), Vector3d(0.5 * (m + a)),
                                Vector3d(0.5 * (m + b)), Vector3d(0.5 * (m + c))})
        w = std::max(w, g_.sd_at(x));
    }
    return w;
  }

  // Completes a part from its voxels (ascending): points, samples, volume, hull, depth, concavity.
  // `member` must return true exactly for the voxels of the part's parent cell side (the cap test).
  // `light` (judging candidate planes only): every second surface sample and no cap points for the
  // hull, every third sample for the depth; about 3x cheaper and it ranks planes the same way.
  template <class Member>
  void finish(Part& p, const Member& member, bool light = false) const {
    p.points.clear(), p.samples.clear(), p.caps.clear();
    p.volume = 0;
    for (int v : p.voxels) {
      p.volume += g_.volume_share(v);
      if (g_.sample_of[size_t(v)] >= 0) {
        p.samples.push_back(g_.sample_of[size_t(v)]);
        if (!light || p.samples.size() % 2 == 0) p.points.push_back(g_.samples[size_t(g_.sample_of[size_t(v)])]);
      } else if (g_.inside(v) && !light) {
        for (int off : g_.offsets6)
          if (g_.sd[size_t(v + off)] < 0 && !member(v + off)) {  // an inside voxel on a cut: part of a cap
            p.points.push_back(g_.centre(v));
            p.caps.push_back(g_.centre(v));
            break;
          }
      }
    }
    p.hull = hull_of(p.points);
    if (!light) {  // a kept part: its hull becomes that of its polygons (adopt, after distribute)
      p.excess_hull_volume = p.hull.volume;
      return;
    }
    p.depth = p.hull.max_depth(p.samples.size(), 3, [&](size_t i) { return g_.samples[size_t(p.samples[i])]; });
    p.outside = outside_of(p.hull);
    p.concavity = concavity_of(p);
  }

  // 26-connected components of `side` (ascending voxel ids), as finished parts.
  std::vector<Part> components(const std::vector<int>& side, Scratch& s, bool light = false) const {
    if (s.stamp.empty()) s.stamp.assign(g_.sd.size(), 0);
    const int in = ++s.tag, seen = ++s.tag;
    for (int v : side) s.stamp[size_t(v)] = in;
    std::vector<Part> parts;
    std::vector<int> stack;
    for (int v0 : side) {
      if (s.stamp[size_t(v0)] != in) continue;
      Part p;
      stack.assign(1, v0);
      s.stamp[size_t(v0)] = seen;
      while (!stack.empty()) {
        const int v = stack.back();
        stack.pop_back();
        p.voxels.push_back(v);
        for (int off : g_.offsets26)
          if (s.stamp[size_t(v + off)] == in) s.stamp[size_t(v + off)] = seen, stack.push_back(v + off);
      }
      std::sort(p.voxels.begin(), p.voxels.end());
      parts.push_back(std::move(p));
    }
    // Member test for caps: a voxel of this side (stamp == seen after the search).
    for (auto& p : parts) finish(p, [&](int v) { return s.stamp[size_t(v)] == seen; }, light);
    return parts;
  }

  struct Split {
    std::vector<Part> pos, neg;
    double cost = 1e300;
  };

  Split split(const Part& p, const Plane& pl, Scratch& s, bool light = false) const {
    std::vector<int> a, b;
    for (int v : p.voxels) (pl.side(g_.centre(v)) >= 0 ? a : b).push_back(v);
    Split r;
    if (a.empty() || b.empty()) return r;
    if (light) {  // candidates: each side judged whole (no component search: its cost grows with the solid)
      r.pos.resize(1), r.neg.resize(1);
      r.pos[0].voxels = std::move(a), r.neg[0].voxels = std::move(b);
      for (auto* side : {&r.pos[0], &r.neg[0]}) finish(*side, [](int) { return true; }, true);
    } else {
      r.pos = components(a, s);
      r.neg = components(b, s);
      std::vector<Part*> comps;
      std::vector<int> sides;
      for (auto& c : r.pos) comps.push_back(&c), sides.push_back(+1);
      for (auto& c : r.neg) comps.push_back(&c), sides.push_back(-1);
      distribute(p.polys, &pl, comps, sides, s, &Part::polys);
      if (!p.full.empty()) distribute(p.full, &pl, comps, sides, s, &Part::full);
      for (Part* c : comps) adopt(*c);
    }
    double worst = 0, sum = 0;
    for (const auto* side : {&r.pos, &r.neg})
      for (const auto& c : *side) worst = std::max(worst, c.concavity), sum += c.concavity;
    r.cost = worst + 0.1 * sum;  // CoACD judges a cut by its worst part; the sum breaks ties
    return r;
  }

  // Gives each polygon of `polys` (clipped by `plane` when there is one) to one of `comps` (sides[k]: the
  // side of the plane comps[k] lies on, 0 without a plane), so that every polygon keeps an owner: the
  // union of the pieces covers the mesh by construction. The owner is a component of the polygon's own
  // side holding the voxel of its centroid, else of one of its vertices; else the nearest voxel of its
  // side among the 26 around the centroid's; else the nearest voxel of its side (rare: a scan). A
  // polygon lying in the plane goes whole to the side behind it. The owner can be a component that does
  // not surround the polygon (near the plane its voxel may lie across it); that part's hull, judged
  // next (adopt), then shows it, and the part is cut again. (Owners on either side of the plane, by
  // the voxel alone: the tape dispenser's worst piece 2.65% of D instead of 1.95%.) In parallel over
  // chunks of polygons, concatenated in order: the result does not depend on the thread count.
  // `into` names the components' polygon set that receives them (Part::polys or, under a proxy, Part::full).
  void distribute(const Polygons& polys, const Plane* plane, const std::vector<Part*>& comps, const std::vector<int>& sides,
                  Scratch& s, Polygons Part::*into) const {
    if (comps.empty()) return;
    if (s.comp.empty()) s.comp.assign(g_.sd.size(), -1);
    for (size_t k = 0; k < comps.size(); ++k)
      for (int v : comps[k]->voxels) s.comp[size_t(v)] = int(k);
    const std::vector<int>& comp = s.comp;
    auto owner = [&](const Polygon& poly, int side) {
      if (comps.size() == 1) return 0;
      Vector3d centroid = Vector3d::Zero();
      for (const auto& x : poly) centroid += x;
      centroid /= double(poly.size());
      auto eligible = [&](int c) { return side == 0 || sides[size_t(c)] == side; };
      for (int k = -1; k < int(poly.size()); ++k) {
        const int c = comp[size_t(g_.voxel_at(k < 0 ? centroid : poly[size_t(k)]))];
        if (c >= 0 && eligible(c)) return c;
      }
      const int v0 = g_.voxel_at(centroid);
      int best = -1;
      double bd = 1e300;
      for (int off : g_.offsets26) {
        const int v = v0 + off;
        if (v < 0 || size_t(v) >= comp.size() || comp[size_t(v)] < 0 || !eligible(comp[size_t(v)])) continue;
        const double dd = (g_.centre(v) - centroid).squaredNorm();
        if (dd < bd) bd = dd, best = comp[size_t(v)];
      }
      if (best >= 0) return best;
      for (size_t c = 0; c < comps.size(); ++c) {
        if (!eligible(int(c))) continue;
        for (int v : comps[c]->voxels) {
          const double dd = (g_.centre(v) - centroid).squaredNorm();
          if (dd < bd) bd = dd, best = int(c);
        }
      }
      return best >= 0 ? best : 0;
    };
    // A polygon longer than h goes whole to a component only when all its vertices' voxels belong
    // to that one; else it is halved across its longest edge until it is so or no longer than h,
    // then placed by `owner`. Why: a polygon goes whole to one part, so a coarse mesh's long
    // triangles (the 2000-triangle tape dispenser has 34 mm slivers along its cradle, 11 voxels
    // long) would carry a part's hull far beyond its voxels. The triangles used to be split to <= h
    // up front, but a fine mesh's flat faces are long slivers (the 100k-triangle camera: 600k pieces
    // from its 100k triangles, whose hulls were most of its time), and a piece inside a triangle
    // adds no hull vertex.
    auto place = [&](const Polygon& poly, int side, std::vector<Polygons>& dest, std::vector<Polygon>& stack) {
      if (comps.size() == 1) {
        dest[size_t(owner(poly, side))].add(poly);
        return;
      }
      stack.assign(1, poly);
      Polygon lo, hi;
      while (!stack.empty()) {
        Polygon q = std::move(stack.back());
        stack.pop_back();
        size_t e = 0;
        double longest = 0;
        for (size_t i = 0; i < q.size(); ++i) {
          const double l = (q[(i + 1) % q.size()] - q[i]).squaredNorm();
          if (l > longest) longest = l, e = i;
        }
        if (longest > g_.h * g_.h) {
          const int c0 = comp[size_t(g_.voxel_at(q[0]))];
          bool one = c0 >= 0 && (side == 0 || sides[size_t(c0)] == side);
          for (size_t i = 1; one && i < q.size(); ++i) one = comp[size_t(g_.voxel_at(q[i]))] == c0;
          if (one) {
            dest[size_t(c0)].add(q);
            continue;
          }
          const Vector3d a = q[e], b = q[(e + 1) % q.size()];
          const Plane half{(b - a).normalized(), (b - a).normalized().dot(0.5 * (a + b))};
          clip(q, half, hi, lo);
          if (!hi.empty() && !lo.empty()) {
            stack.push_back(std::move(hi)), stack.push_back(std::move(lo));
            continue;
          }
        }
        dest[size_t(owner(q, side))].add(q);
      }
    };
    const size_t n = polys.size(), chunks = std::min<size_t>(64, std::max<size_t>(1, n / 256));
    std::vector<std::vector<Polygons>> out(chunks, std::vector<Polygons>(comps.size()));
    tbb::parallel_for(size_t(0), chunks, [&](size_t ch) {
      Polygon poly, pos, neg;
      std::vector<Polygon> stack;
      for (size_t i = ch * n / chunks; i < (ch + 1) * n / chunks; ++i) {
        poly = polys.at(i);
        if (!plane) {
          place(poly, 0, out[ch], stack);
          continue;
        }
        // A polygon lying in the plane (the L shape's inner faces lie in its natural cuts) goes whole
        // to the side its solid is on, behind its outward normal. Clipping would give it to both
        // sides, and on the side it does not bound its owner is only the nearest component (its
        // hull then spans the face: 17% of D outside on the L read from OBJ).
        double far = 0;
        for (const auto& x : poly) far = std::max(far, std::abs(plane->side(x)));
        if (far <= coplanar_) {
          const Vector3d normal = newell_normal(poly);
          const int side = normal.dot(plane->n) > 0 ? -1 : +1;
          place(poly, side, out[ch], stack);
          continue;
        }
        clip(poly, *plane, pos, neg);
        if (!pos.empty()) place(pos, +1, out[ch], stack);
        if (!neg.empty()) place(neg, -1, out[ch], stack);
      }
    });
    for (size_t k = 0; k < comps.size(); ++k) {
      Polygons& mine = comps[k]->*into;
      mine.clear();
      for (size_t ch = 0; ch < chunks; ++ch) mine.append(out[ch][k]);
      for (int v : comps[k]->voxels) s.comp[size_t(v)] = -1;
    }
  }

  // Makes a part's hull the hull its piece will have: of its polygons' points and its cap voxel
  // centres (so what the cutting judges is the leaf's own hull, not the hull of its voxel samples,
  // which was up to 1.7% of D smaller in "outside" on the tape dispenser). Depth and outside against
  // that hull; the excess volume stays measured on the voxel samples' hull (finish), whose volume is
  // consistent with the voxel estimate of the part's volume: the polygon hull reaches the cut planes
  // exactly while the voxel volume counts a voxel by its centre's side, so comparing the two adds
  // (cap area) x h / 2 of spurious excess (1.2% of D on the L shape's diagonal cut: it was cut again
  // and again into 6 exact pieces).
  void adopt(Part& p) const {
    p.points = hull_input(p.polys, p.caps);
    p.hull = hull_of(p.points);
    // Why bounded: at 100k triangles a part's polygon hull has thousands of vertices and its exact
    // outside (7 AABB queries per face, most of them needed) took 19 of the camera's 27 s of CPU.
    p.bounded = Hull{};
    if (!directions_.empty() && p.hull.vertices.size() > size_t(o_.merge_exact_points))
      p.bounded = hull_of(distinct_points(extremes_of(p.hull.vertices, directions_)));
    const Hull& h = p.judged();
    p.depth = h.max_depth(p.samples.size(), 1, [&](size_t i) { return g_.samples[size_t(p.samples[i])]; });
    p.outside = outside_of(h);
    p.concavity = concavity_of(p);
  }

  // Candidate planes for a part: axes and principal axes, evenly spaced positions across its extent.
  std::vector<Plane> candidates(const Part& p) const {
    std::vector<Vector3d> dirs = {Vector3d::UnitX(), Vector3d::UnitY(), Vector3d::UnitZ()};
    if (p.samples.size() >= 4) {
      Vector3d mean = Vector3d::Zero();
      for (int s : p.samples) mean += g_.samples[size_t(s)];
      mean /= double(p.samples.size());
      Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
      for (int s : p.samples) {
        const Vector3d e = g_.samples[size_t(s)] - mean;
        cov += e * e.transpose();
      }
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
      for (int a = 0; a < 3; ++a) {
        Vector3d e = es.eigenvectors().col(a);
        const int big = int(std::distance(e.data(), std::max_element(e.data(), e.data() + 3, [](double x, double y) {
                                             return std::abs(x) < std::abs(y);
                                           })));
        if (e[big] < 0) e = -e;  // a fixed sign: deterministic planes
        if (std::abs(e[big]) < 0.99) dirs.push_back(e);  // skip near-axis duplicates
      }
    }
    std::vector<Plane> out;
    for (const auto& n : dirs) {
      double lo = 1e300, hi = -1e300;
      for (int v : p.voxels) {
        const double t = n.dot(g_.centre(v));
        lo = std::min(lo, t), hi = std::max(hi, t);
      }
      if (hi - lo < 1.5 * g_.h) continue;
      const int m = o_.candidates_per_axis;
      for (int i = 1; i <= m; ++i) out.push_back({n, lo + (hi - lo) * i / (m + 1)});
    }
    return out;
  }

  // Evaluates the planes in parallel; the lowest cost wins, the first in candidate order on ties.
  std::pair<int, double> best_of(const Part& p, const std::vector<Plane>& planes) const {
    std::vector<double> cost(planes.size(), 1e300);
    tbb::parallel_for(size_t(0), planes.size(), [&](size_t i) { cost[i] = split(p, planes[i], scratch_.local(), true).cost; });
    int best = -1;
    for (size_t i = 0; i < planes.size(); ++i)
      if (best < 0 || cost[i] < cost[size_t(best)]) best = int(i);
    return {best, best < 0 ? 1e300 : cost[size_t(best)]};
  }

  // The best plane: the coarse candidates, then a finer search around the winner (positions between
  // its neighbours, and its direction tilted by about 10 degrees).
  bool best_plane(const Part& p, Plane* out) const {
    const auto coarse = candidates(p);
    if (coarse.empty()) return false;
    auto [bi, bc] = best_of(p, coarse);
    if (bi < 0 || bc >= 1e299) return false;
    Plane best = coarse[size_t(bi)];
    const double step = coarse.size() >= 2 ? std::abs(coarse[1].d - coarse[0].d) : g_.h;
    std::vector<Plane> fine;
    for (double f : {-0.5, -0.25, 0.25, 0.5}) fine.push_back({best.n, best.d + f * step});
    Vector3d mid = Vector3d::Zero();  // tilt about the part's centroid projected on the plane
    for (int v : p.voxels) mid += g_.centre(v);
    mid /= double(p.voxels.size());
    const Vector3d c = mid - best.side(mid) * best.n;
    Vector3d u = best.n.unitOrthogonal(), w = best.n.cross(u);
    for (const Vector3d& t : {u, Vector3d(-u), w, Vector3d(-w)}) {
      const Vector3d n = (best.n + 0.18 * t).normalized();
      fine.push_back({n, n.dot(c)});
    }
    auto [fi, fc] = best_of(p, fine);
    if (fi >= 0 && fc < bc) best = fine[size_t(fi)];
    *out = best;
    return true;
  }

 private:
  const Voxels& g_;
  const ConcavityOptions& o_;
  double coplanar_;  // a polygon within this of a cut plane lies in it (rounding of n.x - d: ~1e-17 m)
  std::vector<Vector3d> directions_;  // merge_directions fixed directions (Part::bounded)
  mutable tbb::enumerable_thread_specific<Scratch> scratch_;

 public:
  const std::vector<Vector3d>& directions() const { return directions_; }
  Scratch& scratch() const { return scratch_.local(); }
};

// How far a hull bulges out of the mesh, exactly: the largest exact signed distance to the mesh
// (AABB tree) over 7 points per hull face (centroid, edge midpoints, halfway from the centroid to each
// vertex), the target the issue sets ("no piece surface > 2% of D outside"; decomposition_metrics
// samples vertices, centroids and edge midpoints). Why not the voxel estimate (Decomposer::outside_of)
// here: it reads a trilinear interpolation of the voxel distances, which is off by up to about
// sqrt(3) h, and h is ~1.5% of D at 48 voxels: too coarse to rank merges against a 2% target.
// Cost: every point gets an upper bound of its distance outside, and points are queried in decreasing
// bound until the bound cannot beat the running maximum, nor `floor` (the other terms of the
// concavity: below them the outside term does not change the concavity). Two bounds, the smaller
// wins, both from the distance being 1-Lipschitz: (1) Voxels::sd_upper, from the 8 voxel centres
// around the point (within a fraction of h of the truth near the surface; the former bound, the
// trilinear estimate + 1.8 h, was 2-4% of D above it, and not a proven bound); (2) the distance to
// the nearest vertex of its face: every hull vertex is a point of the solid (a mesh point or an inside
// voxel centre), so a point within r of one is at most r outside. (2) is what makes fine hulls cheap: with hundreds of vertices
// most faces are a few mm across. Without them nearly every point of a hull lying close to the mesh
// was queried (about 90% of the 100k-triangle camera's time).
double exact_outside(const Hull& hull, const Voxels& g, const datasets::GroundTruthSurface& gt, double floor) {
  std::vector<std::pair<double, Vector3d>> pts;
  Eigen::AlignedBox3d box;
  for (const auto& v : hull.vertices) box.extend(v);
  const double jitter = hull.vertices.empty() ? 0.0 : 4e-9 * box.sizes().maxCoeff();  // hull_of moves its points by ~1e-9
  for (const auto& f : hull.faces) {
    const Vector3d &a = hull.vertices[size_t(f[0])], &b = hull.vertices[size_t(f[1])], &c = hull.vertices[size_t(f[2])];
    const Vector3d m = (a + b + c) / 3;
    for (const Vector3d& x : {m, Vector3d(0.5 * (a + b)), Vector3d(0.5 * (b + c)), Vector3d(0.5 * (c + a)), Vector3d(0.5 * (m + a)),
                              Vector3d(0.5 * (m + b)), Vector3d(0.5 * (m + c))}) {
      const double near = std::sqrt(std::min({(x - a).squaredNorm(), (x - b).squaredNorm(), (x - c).squaredNorm()})) + jitter;
      const double bound = std::min(near, g.sd_upper(x));
      if (bound > floor) pts.emplace_back(bound, x);  // else it can never be queried
    }
  }
  // Decreasing bound; ties by position, so the order (and the result) does not depend on the run.
  std::sort(pts.begin(), pts.end(), [](const auto& p, const auto& q) {
    if (p.first != q.first) return p.first > q.first;
    return lex_less(p.second, q.second);
  });
  double best = 0;
  for (const auto& [bound, x] : pts) {
    if (bound <= std::max(best, floor)) break;
    best = std::max(best, gt.query(x).signed_distance);
  }
  return best;
}

// The copy the cutting and merging are judged on (step 5 of the header): about `faces` triangles by
// CGAL's edge collapse with Garland-Heckbert plane quadrics (Garland and Heckbert, SIGGRAPH 1997).
// Why not datasets::decimate_mesh (VTK's quadric decimation): it is not topology-preserving, and on
// the 100k-triangle teddy bear it left non-manifold edges at 20k and 40k triangles; an edge collapse
// keeps a closed 2-manifold closed and manifold (CGAL tests the link condition). Checked anyway
// (orientation, volume); on failure the mesh itself is judged (returned empty).
TriangleMesh proxy_of(const TriangleMesh& mesh, int64_t faces) {
  namespace SMS = CGAL::Surface_mesh_simplification;
  datasets::CgalMesh sm;
  if (datasets::to_surface_mesh(mesh, sm) >= 0) return {};
  SMS::GarlandHeckbert_plane_policies<datasets::CgalMesh, K> policies(sm);
  SMS::Count_stop_predicate<datasets::CgalMesh> stop(size_t(faces) * 3 / 2);  // edges of a closed triangle mesh: 3 F / 2
  SMS::edge_collapse(sm, stop, CGAL::parameters::get_cost(policies.get_cost()).get_placement(policies.get_placement()));
  sm.collect_garbage();  // (its compaction order is the vertex order the copy has always had)
  TriangleMesh d = datasets::from_surface_mesh(sm);
  if (d.num_faces() == 0 || d.num_faces() >= mesh.num_faces() || !datasets::check_mesh(d).ok()) return {};
  return d;
}

Polygons triangles_of(const TriangleMesh& mesh) {
  Polygons out;
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f)
    out.add({mesh.vertices.row(mesh.faces(f, 0)), mesh.vertices.row(mesh.faces(f, 1)), mesh.vertices.row(mesh.faces(f, 2))});
  return out;
}

}  // namespace

Json ConcavityStats::attempts_json() const {
  Json a = Json::array();
  for (const auto& t : attempts)
    a.push_back({{"voxels", t.voxels},
                 {"outside_pct_of_diagonal", std::isfinite(t.outside_pct) ? Json(t.outside_pct) : Json(nullptr)},
                 {"seconds", t.seconds}});
  return a;
}

Json ConcavityStats::to_json() const {
  return {{"voxels_solid", voxels_solid},         {"surface_samples", surface_samples},   {"cuts", cuts},
          {"parts_after_cutting", parts_after_cutting}, {"merges", merges}, {"merge_hull_points_max", merge_hull_points_max},
          {"exact_merge_evaluations", exact_merge_evaluations},            {"seconds_voxels", seconds_voxels},
          {"seconds_cutting", seconds_cutting},   {"seconds_merging", seconds_merging}, {"seconds_pieces", seconds_pieces},
          {"piece_leaves", piece_leaves},         {"piece_concavity_m", piece_concavity_m},
          {"proxy_faces", proxy_faces},           {"seconds_proxy", seconds_proxy},
          {"voxels_used", voxels_used},           {"outside_pct_of_diagonal", outside_pct},
          {"attempts", attempts_json()}};
}

namespace {

// One decomposition at o.voxels (steps 1-5 of the header); gt_mesh is the mesh's; fills `st`.
std::vector<ConvexPiece> decompose_once(const TriangleMesh& mesh, const datasets::GroundTruthSurface& gt_mesh,
                                        const ConcavityOptions& o, ConcavityStats& st) {
  const auto t0 = Clock::now();
  const double diag = (mesh.bbox_max() - mesh.bbox_min()).norm();
  // The voxels come from the mesh itself; the hulls are judged on the mesh or, for a fine one, on its
  // edge-collapsed copy (step 5), made on one thread while the voxels take the other. `mesh` itself
  // always makes the pieces.
  Voxels g;
  TriangleMesh proxy;
  tbb::parallel_invoke(
      [&] {
        const auto tp = Clock::now();
        if (o.proxy_faces > 0 && mesh.num_faces() > o.proxy_faces) proxy = proxy_of(mesh, o.proxy_faces);
        st.seconds_proxy = since(tp);
      },
      [&] { g = voxelise(mesh, gt_mesh, o.voxels); });
  const bool use_proxy = proxy.num_faces() > 0;
  const TriangleMesh& judged_mesh = use_proxy ? proxy : mesh;
  st.proxy_faces = use_proxy ? proxy.num_faces() : 0;
  // The exact outside term reads the judged mesh's AABB tree (the copy's: 10x smaller at 100k).
  std::optional<datasets::GroundTruthSurface> gt_proxy;
  if (use_proxy) gt_proxy.emplace(proxy);
  const datasets::GroundTruthSurface& gt = use_proxy ? *gt_proxy : gt_mesh;
  st.voxels_solid = int(g.solid.size());
  st.surface_samples = int(g.samples.size());
  st.seconds_voxels = since(t0);

  // Cutting. Every part carries its pieces of the mesh's triangles (split at each cut, Decomposer::
  // distribute), so the hull a kept part is judged on is the hull its piece will have.
  const auto t1 = Clock::now();
  Decomposer dec(g, o, diag);
  // The parts that are kept (not the candidates) get the exact outside term, so the part cut next and
  // the stop test follow the target's measure; candidate planes are still ranked on the voxel estimate.
  auto exact = [&](std::vector<Part>& ps) {
    tbb::parallel_for(size_t(0), ps.size(), [&](size_t i) {
      ps[i].outside = exact_outside(ps[i].judged(), g, gt, dec.concavity_without_outside(ps[i]));
      ps[i].concavity = dec.concavity_of(ps[i]);
    });
  };
  std::vector<Part> parts = dec.components(g.solid, dec.scratch());
  {
    // The judged mesh's triangles (halved where needed as they are placed: Decomposer::distribute);
    // with a proxy the input mesh's too, which make the pieces.
    std::vector<Part*> comps;
    for (auto& p : parts) comps.push_back(&p);
    const std::vector<int> no_side(parts.size(), 0);
    dec.distribute(triangles_of(judged_mesh), nullptr, comps, no_side, dec.scratch(), &Part::polys);
    if (use_proxy) dec.distribute(triangles_of(mesh), nullptr, comps, no_side, dec.scratch(), &Part::full);
    tbb::parallel_for(size_t(0), parts.size(), [&](size_t i) { dec.adopt(parts[i]); });
  }
  exact(parts);
  std::vector<char> done(parts.size(), 0);  // no plane improves it
  const int max_parts = o.max_cut_parts > 0 ? o.max_cut_parts : 5 * o.max_pieces;
  while (int(parts.size()) < max_parts) {
    int worst = -1;
    for (size_t i = 0; i < parts.size(); ++i)
      if (!done[i] && parts[i].concavity > o.concavity * diag && (worst < 0 || parts[i].concavity > parts[size_t(worst)].concavity))
        worst = int(i);
    if (worst < 0) break;
    Plane pl;
    if (!dec.best_plane(parts[size_t(worst)], &pl)) {
      done[size_t(worst)] = 1;
      continue;
    }
    Decomposer::Split s = dec.split(parts[size_t(worst)], pl, dec.scratch());
    if (s.pos.empty() || s.neg.empty()) {
      done[size_t(worst)] = 1;
      continue;
    }
    exact(s.pos), exact(s.neg);
    ++st.cuts;
    std::vector<Part> born;
    for (auto* side : {&s.pos, &s.neg})
      for (auto& c : *side) born.push_back(std::move(c));
    parts[size_t(worst)] = std::move(born[0]);
    done[size_t(worst)] = 0;
    for (size_t i = 1; i < born.size(); ++i) parts.push_back(std::move(born[i])), done.push_back(0);
  }
  st.parts_after_cutting = int(parts.size());
  // The leaves' points: their polygons' points and cap voxel centres (inside the mesh, they keep the
  // pieces solid); the union of the leaves' hulls contains every mesh triangle.
  // A leaf's points are parts[i].points (Decomposer::adopt); its polygons are no longer needed. With a
  // proxy they are the input mesh's polygons' points instead (and the caps): the pieces cover the mesh.
  for (auto& p : parts) {
    if (use_proxy) p.points = hull_input(p.full, p.caps);
    p.polys = Polygons{}, p.full = Polygons{};
  }
  st.seconds_cutting = since(t1);

  // Merging: groups of leaves; cost of a pair = concavity of the merged part, its outside term exact.
  // The exact outside term (AABB distance queries) is most of the cost, and only the cheapest pair is
  // merged each time, so it is computed lazily: every pair first gets the other terms (hull, depth,
  // volume), a lower bound of its concavity; the pair with the smallest key is made exact until the
  // smallest is exact. That is the pair a full evaluation would pick (the smallest (cost, pair): every
  // other pair's cost is >= its key >= this one), so the result does not change, only its cost.
  const auto t2 = Clock::now();
  std::vector<int> owner_of(g.sd.size(), -1);
  for (size_t i = 0; i < parts.size(); ++i)
    for (int v : parts[i].voxels) owner_of[size_t(v)] = int(i);
  std::vector<Part> group = parts;  // group i starts as leaf i; merged groups are emptied
  const std::vector<Vector3d>& directions = dec.directions();
  tbb::parallel_for(size_t(0), group.size(), [&](size_t i) {  // group hulls = leaf hulls (Decomposer::adopt)
    if (!directions.empty()) group[i].extremes = extremes_of(group[i].hull.vertices, directions);
  });
  std::atomic<size_t> judged_points_max{0};
  std::vector<int> group_of(parts.size());
  std::iota(group_of.begin(), group_of.end(), 0);
  std::vector<char> alive(parts.size(), 1);
  // The merged part of a pair without its outside term (concavity = the lower bound).
  auto merged = [&](int a, int b) {
    Part m;
    const size_t both = group[size_t(a)].hull.vertices.size() + group[size_t(b)].hull.vertices.size();
    if (!directions.empty()) m.extremes = union_of(group[size_t(a)].extremes, group[size_t(b)].extremes);  // kept for later merges
    if (directions.empty() || both <= size_t(o.merge_exact_points)) {  // exact: every vertex of the two hulls
      m.points = group[size_t(a)].hull.vertices;
      m.points.insert(m.points.end(), group[size_t(b)].hull.vertices.begin(), group[size_t(b)].hull.vertices.end());
    } else {
      m.points = distinct_points(m.extremes);
    }
    for (size_t seen = judged_points_max.load(); m.points.size() > seen && !judged_points_max.compare_exchange_weak(seen, m.points.size());) {
    }
    m.samples = group[size_t(a)].samples;
    m.samples.insert(m.samples.end(), group[size_t(b)].samples.begin(), group[size_t(b)].samples.end());
    m.volume = group[size_t(a)].volume + group[size_t(b)].volume;
    m.hull = hull_of(m.points);
    m.depth = m.hull.max_depth(m.samples.size(), 2, [&](size_t i) { return g.samples[size_t(m.samples[i])]; });
    m.outside = 0;
    m.concavity = dec.concavity_without_outside(m);
    return m;
  };
  struct Candidate {
    Part part;
    bool exact = false;  // part.concavity is the cost (else a lower bound of it)
  };
  std::map<std::pair<int, int>, Candidate> pairs;
  auto bound = [&](const std::vector<std::pair<int, int>>& todo) {
    std::vector<Part> ms(todo.size());
    tbb::parallel_for(size_t(0), todo.size(), [&](size_t i) { ms[i] = merged(todo[i].first, todo[i].second); });
    for (size_t i = 0; i < todo.size(); ++i) pairs[todo[i]] = Candidate{std::move(ms[i]), false};
  };
  // Outside-first: a merge whose exact outside exceeds outside_limit * D comes after every merge that
  // does not (the target (c) is on the outside; depth and excess volume only rank). The key (over,
  // concavity) stays a lower bound: an inexact pair is never "over" and its concavity is a lower bound.
  const double outside_limit = o.outside_limit * diag;
  auto over = [&](const Candidate& c) { return outside_limit > 0 && c.exact && c.part.outside > outside_limit; };
  // The pairs ordered by (key, pair): the first is the one to merge once it is exact.
  auto smallest = [&](size_t count) {
    std::vector<std::map<std::pair<int, int>, Candidate>::iterator> order;
    for (auto it = pairs.begin(); it != pairs.end(); ++it) order.push_back(it);
    count = std::min(count, order.size());
    std::partial_sort(order.begin(), order.begin() + std::ptrdiff_t(count), order.end(), [&](const auto& x, const auto& y) {
      const bool ox = over(x->second), oy = over(y->second);
      if (ox != oy) return oy;
      if (x->second.part.concavity != y->second.part.concavity) return x->second.part.concavity < y->second.part.concavity;
      return x->first < y->first;
    });
    order.resize(count);
    return order;
  };
  // Makes the smallest pair exact; the next few inexact ones too, in parallel (likely needed next).
  auto cheapest_exact = [&] {
    while (true) {
      auto order = smallest(2 * kParallelExact);
      if (order.front()->second.exact) return order.front();
      std::vector<Candidate*> todo;
      for (auto& it : order)
        if (!it->second.exact && todo.size() < kParallelExact) todo.push_back(&it->second);
      tbb::parallel_for(size_t(0), todo.size(), [&](size_t i) {
        Part& m = todo[i]->part;
        // Queried down to the limit too: above the other terms alone "over" could be missed.
        m.outside = exact_outside(m.hull, g, gt, outside_limit > 0 ? std::min(m.concavity, outside_limit) : m.concavity);
        m.concavity = dec.concavity_of(m);
        todo[i]->exact = true;
      });
      st.exact_merge_evaluations += int(todo.size());
    }
  };
  std::vector<std::pair<int, int>> todo;
  for (int v : g.solid)
    for (int off : g.offsets26) {
      const int a = owner_of[size_t(v)], b = owner_of[size_t(v + off)];
      if (a >= 0 && b >= 0 && a < b) todo.emplace_back(a, b);
    }
  std::sort(todo.begin(), todo.end());
  todo.erase(std::unique(todo.begin(), todo.end()), todo.end());
  bound(todo);
  int n_alive = int(parts.size());
  while (n_alive > 1) {
    if (pairs.empty()) {  // separate mesh components: allow any pair
      if (n_alive <= o.max_pieces) break;
      std::vector<std::pair<int, int>> all;
      for (int a = 0; a < int(group.size()); ++a)
        for (int b = a + 1; b < int(group.size()); ++b)
          if (alive[size_t(a)] && alive[size_t(b)]) all.emplace_back(a, b);
      bound(all);
    }
    const auto best = cheapest_exact();
    if (n_alive <= o.max_pieces && best->second.part.concavity > o.merge_concavity * diag) break;
    const auto [a, b] = best->first;
    group[size_t(a)] = std::move(best->second.part);
    group[size_t(b)] = Part{};
    alive[size_t(b)] = 0;
    --n_alive;
    ++st.merges;
    for (auto& go : group_of)
      if (go == b) go = a;
    std::vector<std::pair<int, int>> again;
    for (auto it = pairs.begin(); it != pairs.end();) {
      auto [x, y] = it->first;
      if (x == a || y == a || x == b || y == b) {
        const int u = (x == b ? a : x), w = (y == b ? a : y);
        if (u != w) again.emplace_back(std::min(u, w), std::max(u, w));
        it = pairs.erase(it);
      } else {
        ++it;
      }
    }
    std::sort(again.begin(), again.end());
    again.erase(std::unique(again.begin(), again.end()), again.end());
    bound(again);
  }
  st.seconds_merging = since(t2);
  st.merge_hull_points_max = int(judged_points_max.load());

  // Pieces on the full mesh: the hull of each group's leaf points.
  const auto t4 = Clock::now();
  std::vector<std::vector<Vector3d>> group_points(parts.size());
  for (size_t i = 0; i < parts.size(); ++i) {
    auto& gp = group_points[size_t(group_of[i])];
    gp.insert(gp.end(), parts[i].points.begin(), parts[i].points.end());
  }
  std::vector<size_t> nonempty;
  for (size_t i = 0; i < group_points.size(); ++i)
    if (!group_points[i].empty()) nonempty.push_back(i);
  std::vector<ConvexPiece> pieces(nonempty.size());
  tbb::parallel_for(size_t(0), nonempty.size(), [&](size_t k) {  // each piece from its own points: any thread count
    const auto& gp = group_points[nonempty[k]];
    try {
      pieces[k] = piece_of(gp);
    } catch (const NumericalError&) {
      // Flat: thicken by a micrometre-scale offset along every axis so the piece still covers them.
      auto pts = gp;
      const double e = 1e-6 * diag;
      for (const auto& x : gp)
        for (int a = 0; a < 3; ++a) pts.push_back(x + e * Vector3d::Unit(a));
      pieces[k] = piece_of(pts);
    }
  });
  for (size_t i : nonempty) {
    st.piece_leaves.push_back(int(std::count(group_of.begin(), group_of.end(), int(i))));
    st.piece_concavity_m.push_back(group[i].concavity);
  }
  st.seconds_pieces += since(t4);
  if (pieces.empty()) throw NumericalError("convex decomposition: no piece has volume");
  return pieces;
}

}  // namespace

std::vector<ConvexPiece> decompose_concavity(const TriangleMesh& mesh, const ConcavityOptions& o, double* seconds,
                                             ConcavityStats* stats_out) {
  if (o.max_pieces < 1)
    throw InputError("convex decomposition: the number of pieces must be at least 1 (got " + std::to_string(o.max_pieces) + ")");
  if (o.voxels < 8) throw InputError("convex decomposition: voxels must be at least 8 (got " + std::to_string(o.voxels) + ")");
  if (o.merge_directions < 0)
    throw InputError("convex decomposition: merge directions must be >= 0 (got " + std::to_string(o.merge_directions) + ")");
  if (o.merge_exact_points < 0)
    throw InputError("convex decomposition: merge exact points must be >= 0 (got " + std::to_string(o.merge_exact_points) + ")");
  if (!(o.outside_limit >= 0))
    throw InputError("convex decomposition: outside limit must be >= 0 (got " + std::to_string(o.outside_limit) + ")");
  if (o.proxy_faces < 0)
    throw InputError("convex decomposition: proxy faces must be >= 0 (got " + std::to_string(o.proxy_faces) + ")");
  for (int v : o.retry_voxels)
    if (v < 8) throw InputError("convex decomposition: retry voxels must be at least 8 (got " + std::to_string(v) + ")");
  if (mesh.num_faces() == 0 || mesh.num_vertices() == 0) throw InputError("convex decomposition: input mesh: empty mesh");
  datasets::require_watertight(mesh, "convex decomposition: input mesh");
  const auto t0 = Clock::now();
  // The voxel size is the method's resolution, and how far a piece bulges out of the mesh does not
  // fall monotonically with it (README Surface, "Session 17"): a decomposition that misses the
  // outside limit is made again at each of retry_voxels in turn, until one meets it; the lowest
  // outside wins (the earlier attempt on ties). Each attempt is judged by the target's own measure.
  const datasets::GroundTruthSurface gt_mesh(mesh);  // AABB tree: voxels, exact outside, the attempts' measure
  const double diag = (mesh.bbox_max() - mesh.bbox_min()).norm();
  ConcavityStats st;  // the kept attempt's (voxels_used, outside_pct: its figures)
  std::vector<ConvexPiece> pieces;
  std::vector<ConcavityStats::Attempt> attempts;
  const double limit = 100 * o.outside_limit;
  std::vector<int> tried;
  for (size_t k = 0; k <= o.retry_voxels.size(); ++k) {
    if (k > 0 && (limit <= 0 || st.outside_pct <= limit)) break;
    ConcavityOptions ok = o;
    if (k > 0) ok.voxels = o.retry_voxels[k - 1];
    if (std::find(tried.begin(), tried.end(), ok.voxels) != tried.end()) continue;  // deterministic: the same pieces
    tried.push_back(ok.voxels);
    const auto ta = Clock::now();
    ConcavityStats sk;
    std::vector<ConvexPiece> pk;
    try {
      pk = decompose_once(mesh, gt_mesh, ok, sk);
    } catch (const NumericalError&) {
      if (k == 0) throw;
      attempts.push_back({ok.voxels, NAN, since(ta)});  // a retry that fails keeps the earlier pieces
      continue;
    }
    const double out = outside_pct(gt_mesh, diag, pk);
    attempts.push_back({ok.voxels, out, since(ta)});
    if (k == 0 || out < st.outside_pct) {
      st = std::move(sk);
      st.voxels_used = ok.voxels, st.outside_pct = out;
      pieces = std::move(pk);
    }
  }
  st.attempts = std::move(attempts);
  if (seconds) *seconds = since(t0);
  if (stats_out) *stats_out = st;
  return pieces;
}

}  // namespace pong::surface
