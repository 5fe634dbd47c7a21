#include "surface/convex_decomposition.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/convex_hull_3.h>
#include <hacdHACD.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "datasets/cgal_mesh.h"
#include "datasets/core/error.h"
#include "surface/column_winding.h"
#include "datasets/mesh_check.h"
#include "datasets/object.h"

namespace pong::surface {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;

double mesh_signed_volume(const TriangleMesh& m) {
  double v = 0;
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    const Eigen::Vector3d a = m.vertices.row(m.faces(f, 0)), b = m.vertices.row(m.faces(f, 1)), c = m.vertices.row(m.faces(f, 2));
    v += a.dot(b.cross(c));
  }
  return v / 6;
}

// Outward planes n.x <= d of a convex closed mesh.
struct Planes {
  std::vector<Eigen::Vector3d> n;
  std::vector<double> d;
  Eigen::AlignedBox3d box;  // of the mesh's vertices, padded by 1e-9 of its diagonal (rounding)
  double signed_bound(const Eigen::Vector3d& x) const {  // max_f n.x - d: <= 0 inside, lower bound of the distance outside
    double m = -1e300;
    for (size_t f = 0; f < n.size(); ++f) m = std::max(m, n[f].dot(x) - d[f]);
    return m;
  }
  // signed_bound(x) <= 0 (the volume metrics' test): the box first, then up to the first plane x is outside of.
  bool contains(const Eigen::Vector3d& x) const {
    if (!box.contains(x)) return false;
    for (size_t f = 0; f < n.size(); ++f)
      if (n[f].dot(x) - d[f] > 0) return false;
    return true;
  }
};

// Sliver faces (area below 1e-10 of the squared box diagonal, which exact-predicate hulls of nearly
// collinear points do produce) are skipped: their normal is rounding noise and would mark inside
// points as outside; dropping one enlarges the polytope by at most the sliver's width.
Planes planes_of(const TriangleMesh& m) {
  Planes p;
  const double scale2 = (m.bbox_max() - m.bbox_min()).squaredNorm();
  const Eigen::Vector3d lo = m.bbox_min(), hi = m.bbox_max(), pad = Eigen::Vector3d::Constant(1e-9 * (hi - lo).norm());
  p.box = Eigen::AlignedBox3d(lo - pad, hi + pad);
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    const Eigen::Vector3d a = m.vertices.row(m.faces(f, 0)), b = m.vertices.row(m.faces(f, 1)), c = m.vertices.row(m.faces(f, 2));
    const Eigen::Vector3d nn = (b - a).cross(c - a);
    if (!(nn.norm() > 1e-10 * scale2)) continue;
    p.n.push_back(nn.normalized());
    p.d.push_back(p.n.back().dot(a));
  }
  return p;
}

// Distance from x to triangle abc (Ericson, Real-Time Collision Detection, 5.1.5).
double point_triangle_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return (p - a).norm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return (p - b).norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + d1 / (d1 - d3) * ab)).norm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return (p - c).norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + d2 / (d2 - d6) * ac)).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return (p - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b))).norm();
  const double den = 1 / (va + vb + vc);
  return (p - (a + ab * (vb * den) + ac * (vc * den))).norm();
}

double distance_to_convex(const Eigen::Vector3d& x, const TriangleMesh& m, const Planes& pl) {
  if (pl.signed_bound(x) <= 0) return 0;
  double best = 1e300;
  for (Eigen::Index f = 0; f < m.num_faces(); ++f)
    best = std::min(best, point_triangle_distance(x, m.vertices.row(m.faces(f, 0)), m.vertices.row(m.faces(f, 1)),
                                                  m.vertices.row(m.faces(f, 2))));
  return best;
}

}  // namespace

Json DecompositionMetrics::to_json() const {
  return {{"pieces", pieces},
          {"mesh_volume_m3", mesh_volume_m3},
          {"union_volume_m3", union_volume_m3},
          {"excess_volume_pct", 100 * excess_volume},
          {"missing_volume_pct", 100 * missing_volume},
          {"uncovered_pct_of_diagonal", uncovered_pct},
          {"outside_pct_of_diagonal", outside_pct},
          {"diagonal_m", diagonal_m},
          {"seconds", seconds}};
}

ConvexPiece convex_hull(const std::vector<Eigen::Vector3d>& points) {
  std::vector<Point> pts;
  pts.reserve(points.size());
  for (const auto& p : points) pts.emplace_back(p.x(), p.y(), p.z());
  if (pts.size() < 4) throw NumericalError("convex hull: fewer than 4 points");
  datasets::CgalMesh sm;
  CGAL::convex_hull_3(pts.begin(), pts.end(), sm);
  if (sm.number_of_faces() < 4) throw NumericalError("convex hull: the points are coplanar");
  ConvexPiece piece;
  piece.mesh = datasets::from_surface_mesh(sm);
  piece.volume_m3 = mesh_signed_volume(piece.mesh);
  if (piece.volume_m3 < 0) {
    piece.mesh.faces.col(1).swap(piece.mesh.faces.col(2));
    piece.volume_m3 = -piece.volume_m3;
  }
  return piece;
}

std::vector<ConvexPiece> decompose_hacd(const TriangleMesh& mesh, const DecompositionOptions& o, double* seconds) {
  if (o.max_pieces < 1) throw InputError("convex decomposition: the number of pieces must be at least 1 (got " +
                                         std::to_string(o.max_pieces) + ")");
  if (o.max_hull_vertices < 4) throw InputError("convex decomposition: max hull vertices must be at least 4");
  datasets::require_watertight(mesh, "convex decomposition: input mesh");
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<HACD::Vec3<HACD::Real>> pts;
  std::vector<HACD::Vec3<long>> tris;
  pts.reserve(mesh.num_vertices());
  for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i) pts.emplace_back(mesh.vertices(i, 0), mesh.vertices(i, 1), mesh.vertices(i, 2));
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) tris.emplace_back(mesh.faces(f, 0), mesh.faces(f, 1), mesh.faces(f, 2));
  HACD::HACD hacd;
  hacd.SetPoints(pts.data());
  hacd.SetNPoints(pts.size());
  hacd.SetTriangles(tris.data());
  hacd.SetNTriangles(tris.size());
  hacd.SetCompacityWeight(o.hacd_compacity_weight);
  hacd.SetVolumeWeight(o.hacd_volume_weight);
  hacd.SetNClusters(size_t(o.max_pieces));
  hacd.SetNVerticesPerCH(size_t(o.max_hull_vertices));
  // HACD normalises the mesh to a box of size GetScaleFactor() (1000 by default); the concavity is
  // in those units.
  hacd.SetConcavity(o.hacd_concavity * hacd.GetScaleFactor());
  hacd.SetAddExtraDistPoints(o.hacd_extra_points);
  hacd.SetAddFacesPoints(o.hacd_extra_points);
  hacd.SetAddNeighboursDistPoints(false);
  hacd.SetConnectDist(30);
  if (!hacd.Compute()) throw NumericalError("convex decomposition: HACD failed");
  const size_t nc = hacd.GetNClusters();
  if (nc == 0) throw NumericalError("convex decomposition: HACD returned no pieces");
  std::vector<ConvexPiece> pieces;
  for (size_t c = 0; c < nc; ++c) {
    const size_t np = hacd.GetNPointsCH(c), nt = hacd.GetNTrianglesCH(c);
    std::vector<HACD::Vec3<HACD::Real>> hp(np);
    std::vector<HACD::Vec3<long>> ht(nt);
    hacd.GetCH(c, hp.data(), ht.data());
    std::vector<Eigen::Vector3d> v;
    for (const auto& p : hp) v.emplace_back(p.X(), p.Y(), p.Z());
    try {
      pieces.push_back(convex_hull(v));  // a clean, outward, closed hull of HACD's hull points
    } catch (const NumericalError&) {
      // A degenerate (flat) cluster hull: skip it; coverage metrics will show any loss.
    }
  }
  if (pieces.empty()) throw NumericalError("convex decomposition: every HACD piece was degenerate");
  if (seconds) *seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return pieces;
}

double outside_pct(const datasets::GroundTruthSurface& gt, double diagonal, const std::vector<ConvexPiece>& pieces) {
  // Every vertex is queried; then each face centroid and edge midpoint x gets an upper bound of its
  // signed distance, sd(v) + |x - v| for the vertices v of its face (edge), the distance being
  // 1-Lipschitz, and these are queried in decreasing bound until no bound can beat the running
  // maximum: the same maximum as querying them all, with a fraction of the AABB queries (the pieces of
  // a 100k-triangle mesh have ~80k samples, and their vertices lie on or inside the mesh).
  struct Sample {
    Eigen::Vector3d x;
    double bound;
  };
  std::vector<Sample> hs;
  double worst = -1e300;
  for (const auto& p : pieces) {
    const auto& pm = p.mesh;
    std::vector<double> sd(size_t(pm.num_vertices()));
    tbb::parallel_for(size_t(0), sd.size(), [&](size_t i) { sd[i] = gt.signed_distance(pm.vertices.row(Eigen::Index(i)).transpose()); });
    for (double d : sd) worst = std::max(worst, d);
    for (Eigen::Index f = 0; f < pm.num_faces(); ++f) {
      const int ia = pm.faces(f, 0), ib = pm.faces(f, 1), ic = pm.faces(f, 2);
      const Eigen::Vector3d a = pm.vertices.row(ia), b = pm.vertices.row(ib), c = pm.vertices.row(ic);
      const Eigen::Vector3d m = (a + b + c) / 3, e = 0.5 * (a + b);
      hs.push_back({m, std::min({sd[size_t(ia)] + (m - a).norm(), sd[size_t(ib)] + (m - b).norm(), sd[size_t(ic)] + (m - c).norm()})});
      hs.push_back({e, std::min(sd[size_t(ia)], sd[size_t(ib)]) + 0.5 * (a - b).norm()});
    }
  }
  for (auto& h : hs)
    if (!std::isfinite(h.bound)) h.bound = std::numeric_limits<double>::infinity();  // (NaN vertices) queried first
  // Decreasing bound, ties by position: the order does not depend on the run (nor does the maximum).
  std::vector<size_t> order(hs.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t i, size_t j) { return hs[i].bound != hs[j].bound ? hs[i].bound > hs[j].bound : i < j; });
  // A sample is skipped only when its bound is below the maximum by more than rounding (1e-12 D).
  constexpr size_t kChunk = 256;
  const double margin = 1e-12 * diagonal;
  for (size_t start = 0; start < order.size() && hs[order[start]].bound > worst - margin; start += kChunk) {
    const size_t end = std::min(order.size(), start + kChunk);
    worst = std::max(worst, tbb::parallel_reduce(
        tbb::blocked_range<size_t>(start, end), -1e300,
        [&](const tbb::blocked_range<size_t>& r, double w) {
          for (size_t k = r.begin(); k != r.end(); ++k) w = std::max(w, gt.signed_distance(hs[order[k]].x));
          return w;
        },
        [](double x, double y) { return std::max(x, y); }));
  }
  return 100 / diagonal * std::max(0.0, worst);
}

double outside_pct(const TriangleMesh& mesh, const std::vector<ConvexPiece>& pieces) {
  return outside_pct(datasets::GroundTruthSurface(mesh), (mesh.bbox_max() - mesh.bbox_min()).norm(), pieces);
}

double uncovered_pct(const TriangleMesh& mesh, const std::vector<ConvexPiece>& pieces, int64_t max_surface_samples) {
  const double diagonal = (mesh.bbox_max() - mesh.bbox_min()).norm();
  std::vector<Planes> planes;
  for (const auto& p : pieces) planes.push_back(planes_of(p.mesh));
  // Mesh surface samples outside the union.
  std::vector<Eigen::Vector3d> samples;
  for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i) samples.push_back(mesh.vertices.row(i));
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f)
    samples.push_back((mesh.vertices.row(mesh.faces(f, 0)) + mesh.vertices.row(mesh.faces(f, 1)) + mesh.vertices.row(mesh.faces(f, 2))) / 3);
  if (int64_t(samples.size()) > max_surface_samples) {  // deterministic thinning
    const double step = double(samples.size()) / max_surface_samples;
    std::vector<Eigen::Vector3d> t;
    for (int64_t i = 0; i < max_surface_samples; ++i) t.push_back(samples[size_t(i * step)]);
    samples.swap(t);
  }
  return 100 / diagonal * tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, samples.size()), 0.0,
      [&](const tbb::blocked_range<size_t>& r, double worst) {
        for (size_t s = r.begin(); s != r.end(); ++s) {
          double best = 1e300;
          for (size_t p = 0; p < pieces.size() && best > 0; ++p) {
            if (planes[p].signed_bound(samples[s]) >= best) continue;  // lower bound already worse
            best = std::min(best, distance_to_convex(samples[s], pieces[p].mesh, planes[p]));
          }
          worst = std::max(worst, best);
        }
        return worst;
      },
      [](double a, double b) { return std::max(a, b); });
}

DecompositionMetrics decomposition_metrics(const TriangleMesh& mesh, const std::vector<ConvexPiece>& pieces,
                                           const MetricsOptions& o) {
  DecompositionMetrics m;
  m.pieces = int(pieces.size());
  const datasets::GroundTruthSurface gt(mesh);
  const Eigen::Vector3d lo = mesh.bbox_min(), hi = mesh.bbox_max();
  m.diagonal_m = (hi - lo).norm();
  m.mesh_volume_m3 = mesh_signed_volume(mesh);
  std::vector<Planes> planes;
  Eigen::AlignedBox3d box(lo, hi);
  for (const auto& p : pieces) {
    planes.push_back(planes_of(p.mesh));
    box.extend(Eigen::Vector3d(p.mesh.bbox_min()));
    box.extend(Eigen::Vector3d(p.mesh.bbox_max()));
  }
  // Volumes by cell-centre sampling of the joint box.
  const double h = box.sizes().maxCoeff() / o.volume_samples;
  Eigen::Vector3i n;
  for (int a = 0; a < 3; ++a) n[a] = std::max(1, int(std::ceil(box.sizes()[a] / h)));
  struct Acc {
    int64_t both = 0, mesh_only = 0, union_only = 0;
  };
  const ColumnWinding in_mesh_test(mesh, box.min().head<2>(), h, n.x(), n.y());
  const Acc acc = tbb::parallel_reduce(
      tbb::blocked_range<int>(0, n.x()), Acc{},
      [&](const tbb::blocked_range<int>& r, Acc a) {
        for (int i = r.begin(); i != r.end(); ++i)
          for (int j = 0; j < n.y(); ++j)
            for (int k = 0; k < n.z(); ++k) {
              const Eigen::Vector3d x(in_mesh_test.column_x(i), in_mesh_test.column_y(j), box.min().z() + h * (k + 0.5));
              bool in_union = false;
              for (const auto& p : planes)
                if (p.contains(x)) {
                  in_union = true;
                  break;
                }
              const bool in_mesh = in_mesh_test.inside(i, j, x.z());
              a.both += in_union && in_mesh;
              a.mesh_only += in_mesh && !in_union;
              a.union_only += in_union && !in_mesh;
            }
        return a;
      },
      [](Acc a, const Acc& b) {
        a.both += b.both, a.mesh_only += b.mesh_only, a.union_only += b.union_only;
        return a;
      });
  const double cell = h * h * h;
  m.union_volume_m3 = double(acc.both + acc.union_only) * cell;
  const double sampled_mesh = double(acc.both + acc.mesh_only) * cell;
  m.excess_volume = double(acc.union_only) * cell / sampled_mesh;
  m.missing_volume = double(acc.mesh_only) * cell / sampled_mesh;
  m.uncovered_pct = uncovered_pct(mesh, pieces, o.max_surface_samples);
  m.outside_pct = outside_pct(gt, m.diagonal_m, pieces);
  return m;
}

}  // namespace pong::surface
