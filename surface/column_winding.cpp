#include "surface/column_winding.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <cmath>

#include "datasets/core/error.h"

namespace pong::surface {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using P2 = K::Point_2;

// Whether p + (eps, eps^2), for an infinitesimal eps > 0, lies strictly left of the line a -> b. Off the
// line the exact orientation decides. On it, the perturbation's first non-zero term does:
// orient(a, b, p') = orient(a, b, p) - (b.y - a.y) eps + (b.x - a.x) eps^2. The rule is antisymmetric in
// (a, b), so the two triangles sharing an edge see a column on it consistently.
bool left_of(const P2& a, const P2& b, const P2& p) {
  switch (CGAL::orientation(a, b, p)) {
    case CGAL::LEFT_TURN: return true;
    case CGAL::RIGHT_TURN: return false;
    default: return b.y() < a.y() || (b.y() == a.y() && b.x() > a.x());
  }
}

double cross2(double ux, double uy, double vx, double vy) { return ux * vy - uy * vx; }

}  // namespace

ColumnWinding::ColumnWinding(const TriangleMesh& mesh, const Eigen::Vector2d& origin, double h, int nx, int ny)
    : origin_(origin), h_(h), nx_(nx), ny_(ny) {
  if (!(h > 0) || nx < 1 || ny < 1) throw InputError("column winding: the grid needs h > 0 and at least one column");
  columns_.resize(size_t(nx) * ny);
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    Eigen::Vector3d v[3];
    for (int c = 0; c < 3; ++c) v[c] = mesh.vertices.row(mesh.faces(f, c));
    P2 a(v[0].x(), v[0].y()), b(v[1].x(), v[1].y()), c(v[2].x(), v[2].y());
    // Seen from +z, a counter-clockwise face has its outward normal up: an upward ray leaves the solid
    // there (-1 above it); a clockwise one is entered (+1).
    int s = -1;
    switch (CGAL::orientation(a, b, c)) {
      case CGAL::LEFT_TURN: break;
      case CGAL::RIGHT_TURN:
        std::swap(b, c);
        std::swap(v[1], v[2]);
        s = +1;
        break;
      default: continue;  // vertical face
    }
    const double xmin = std::min({a.x(), b.x(), c.x()}), xmax = std::max({a.x(), b.x(), c.x()});
    const double ymin = std::min({a.y(), b.y(), c.y()}), ymax = std::max({a.y(), b.y(), c.y()});
    // Candidate columns with one column of margin for rounding; the exact test below decides.
    const int i0 = std::max(0, int(std::floor((xmin - origin.x()) / h - 0.5)) - 1);
    const int i1 = std::min(nx - 1, int(std::ceil((xmax - origin.x()) / h - 0.5)) + 1);
    const int j0 = std::max(0, int(std::floor((ymin - origin.y()) / h - 0.5)) - 1);
    const int j1 = std::min(ny - 1, int(std::ceil((ymax - origin.y()) / h - 0.5)) + 1);
    const double ux = v[1].x() - v[0].x(), uy = v[1].y() - v[0].y(), wx = v[2].x() - v[0].x(), wy = v[2].y() - v[0].y();
    const double det = cross2(ux, uy, wx, wy);
    for (int i = i0; i <= i1; ++i)
      for (int j = j0; j <= j1; ++j) {
        const P2 p(column_x(i), column_y(j));
        if (!(left_of(a, b, p) && left_of(b, c, p) && left_of(c, a, p))) continue;
        // Height of the face over the column: p - v0 = s1 (v1 - v0) + s2 (v2 - v0).
        const double px = p.x() - v[0].x(), py = p.y() - v[0].y();
        const double s1 = cross2(px, py, wx, wy) / det, s2 = cross2(ux, uy, px, py) / det;
        // The crossing's own sign for now; the winding above it once the column is sorted.
        columns_[size_t(i) * ny + j].push_back({v[0].z() + s1 * (v[1].z() - v[0].z()) + s2 * (v[2].z() - v[0].z()), s});
      }
  }
  for (auto& c : columns_) {
    std::sort(c.begin(), c.end(), [](const Crossing& p, const Crossing& q) {
      return p.z != q.z ? p.z < q.z : p.winding_above < q.winding_above;
    });
    for (size_t k = 1; k < c.size(); ++k) c[k].winding_above += c[k - 1].winding_above;
  }
}

bool ColumnWinding::inside(int i, int j, double z) const {
  if (i < 0 || j < 0 || i >= nx_ || j >= ny_) return false;
  const auto& c = columns_[size_t(i) * ny_ + j];
  const auto it = std::lower_bound(c.begin(), c.end(), z, [](const Crossing& x, double v) { return x.z < v; });
  return it != c.begin() && std::prev(it)->winding_above > 0;
}

}  // namespace pong::surface
