// CollisionWorld: bounding-sphere broad phase, FCL (libccd GJK) distances, own separating-axis penetration
// depths (FCL's EPA aborts, see make_request), gradients via the
// Kinematics point Jacobians.
#include "grasp/collision.h"

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/convex.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>

#include "datasets/core/error.h"

namespace pong::grasp {

namespace {

using Geometry = std::shared_ptr<fcl::CollisionGeometryd>;

Geometry make_geometry(const CollisionShape& s) {
  switch (s.type) {
    case ShapeType::Box: return std::make_shared<fcl::Boxd>(s.size[0], s.size[1], s.size[2]);
    case ShapeType::Sphere: return std::make_shared<fcl::Sphered>(s.size[0]);
    case ShapeType::Cylinder: return std::make_shared<fcl::Cylinderd>(s.size[0], s.size[1]);
    case ShapeType::Capsule: return std::make_shared<fcl::Capsuled>(s.size[0], s.size[1]);
  }
  return nullptr;
}

double bounding_radius(const CollisionShape& s) {
  switch (s.type) {
    case ShapeType::Box: return 0.5 * s.size.norm();
    case ShapeType::Sphere: return s.size[0];
    case ShapeType::Cylinder: return std::hypot(s.size[0], 0.5 * s.size[1]);
    case ShapeType::Capsule: return s.size[0] + 0.5 * s.size[1];
  }
  return 0;
}

fcl::DistanceRequestd make_request(fcl::GJKSolverType solver) {
  fcl::DistanceRequestd r;
  r.enable_nearest_points = true;
  // Unsigned queries only: Debian's libfcl is built with assertions, and both EPA implementations abort
  // the process on configurations met during grasp synthesis (libccd: ComputeVisiblePatch
  // "isOutsidePolytopeFace"; FCL's GST_INDEP has no convex-box distance entry at all). Penetration
  // depths come from sat_penetration below.
  r.enable_signed_distance = false;
  r.gjk_solver_type = solver;
  r.distance_tolerance = 1e-9;
  return r;
}

// Support function of a robot primitive: max over the shape of u . x (world), for a unit u. Exact,
// so the separating-axis gaps below are lower bounds on the distance.
double shape_support(const CollisionShape& s, const Eigen::Isometry3d& pose, const Eigen::Vector3d& u) {
  const Eigen::Vector3d ul = pose.linear().transpose() * u;
  const double c = pose.translation().dot(u);
  switch (s.type) {
    case ShapeType::Box: return c + 0.5 * (ul.cwiseAbs().dot(s.size));
    case ShapeType::Sphere: return c + s.size[0];
    case ShapeType::Cylinder:
      return c + 0.5 * s.size[1] * std::abs(ul.z()) + s.size[0] * std::sqrt(std::max(0.0, 1 - ul.z() * ul.z()));
    case ShapeType::Capsule: return c + 0.5 * s.size[1] * std::abs(ul.z()) + s.size[0];
  }
  return c;
}

// An axis-aligned box in the frame of its pose (an object piece's vertex box, the table): its support
// is >= that of what it contains.
struct FrameBox {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero(), half = Eigen::Vector3d::Zero();  // local
};

// Lower bound on the distance of two convex sets from their support functions along one axis u
// (unit): the gap between their projections, on the side where it is larger (any separating axis
// gives |x - y| >= gap; <= 0 when the projections overlap).
template <class SupportA, class SupportB>
double axis_gap(const SupportA& sa, const SupportB& sb, const Eigen::Vector3d& u) {
  return std::max(-sb(-u) - sa(u), -sa(-u) - sb(u));
}

// The shape's own axes that can separate it (a box's three, the axis of a cylinder or capsule).
int shape_axes(const CollisionShape& s, const Eigen::Isometry3d& ts, Eigen::Vector3d* out) {
  switch (s.type) {
    case ShapeType::Box:
      for (int k = 0; k < 3; ++k) out[k] = ts.linear().col(k);
      return 3;
    case ShapeType::Cylinder:
    case ShapeType::Capsule: out[0] = ts.linear().col(2); return 1;
    case ShapeType::Sphere: return 0;
  }
  return 0;
}

// The best separating-axis gap over candidate axes: the centre line and the faces' axes of both
// bodies (the separating axes of two boxes but the 9 edge-edge ones). Cheap (tens of flops an axis),
// it keeps most far pairs from the narrow phase (on the synthesis benchmark the table's nearly all:
// its bounding sphere is a metre wide).
template <class SupportA, class SupportB>
double best_gap(const SupportA& sa, const SupportB& sb, const Eigen::Vector3d& centre_a, const Eigen::Vector3d& centre_b,
                const Eigen::Vector3d* axes, int n_axes) {
  double gap = -std::numeric_limits<double>::infinity();
  const Eigen::Vector3d line = centre_b - centre_a;
  if (line.norm() > 1e-12) gap = axis_gap(sa, sb, line.normalized());
  for (int k = 0; k < n_axes; ++k) gap = std::max(gap, axis_gap(sa, sb, axes[k]));
  return gap;
}

struct Raw {
  double distance;
  Eigen::Vector3d pa, pb;  // witnesses on a and b (world)
};

// A convex body for the penetration fallback: a robot primitive or a convex polytope, with its pose.
struct Body {
  const CollisionShape* shape = nullptr;                // robot primitive, or
  const std::vector<Eigen::Vector3d>* vertices = nullptr;  // polytope vertices (local)
  const std::vector<Eigen::Vector3d>* normals = nullptr;   // polytope outward face normals (local)
  const std::vector<double>* offsets = nullptr;            // polytope: max of n_k . v over vertices
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();

  // Support point (world): argmax over the body of u . x, u a world direction.
  Eigen::Vector3d support(const Eigen::Vector3d& u) const {
    const Eigen::Vector3d ul = pose.linear().transpose() * u;
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    if (vertices) {
      double best = -std::numeric_limits<double>::infinity();
      for (const auto& v : *vertices)
        if (const double d = v.dot(ul); d > best) {
          best = d;
          p = v;
        }
      return pose * p;
    }
    const double n = ul.norm();
    const Eigen::Vector3d dir = n > 1e-15 ? Eigen::Vector3d(ul / n) : Eigen::Vector3d::UnitZ();
    switch (shape->type) {
      case ShapeType::Box:
        for (int k = 0; k < 3; ++k) p[k] = (ul[k] >= 0 ? 0.5 : -0.5) * shape->size[k];
        break;
      case ShapeType::Sphere: p = shape->size[0] * dir; break;
      case ShapeType::Capsule:
        p = (ul.z() >= 0 ? 0.5 : -0.5) * shape->size[1] * Eigen::Vector3d::UnitZ() + shape->size[0] * dir;
        break;
      case ShapeType::Cylinder: {
        const Eigen::Vector3d radial(ul.x(), ul.y(), 0);
        p = (ul.z() >= 0 ? 0.5 : -0.5) * shape->size[1] * Eigen::Vector3d::UnitZ();
        if (radial.norm() > 1e-15) p += shape->size[0] * radial.normalized();
        break;
      }
    }
    return pose * p;
  }

  // Candidate separating axes contributed by this body (world, unit; both signs are tried by the caller
  // for robot boxes, polytope normals are outward and used as given).
  void axes(std::vector<Eigen::Vector3d>& out, bool both_signs) const {
    if (normals) {
      for (const auto& n : *normals) out.push_back(pose.linear() * n);
      return;
    }
    if (shape->type == ShapeType::Box || shape->type == ShapeType::Cylinder || shape->type == ShapeType::Capsule)
      for (int k = 0; k < 3; ++k) {
        if (shape->type != ShapeType::Box && k < 2) continue;  // round bodies: only their axis
        out.push_back(pose.linear().col(k));
        if (both_signs) out.push_back(-pose.linear().col(k));
      }
  }
};

// Penetration of robot body a into body b by the separating-axis test over candidate axes (b's face
// normals, a's box axes, the centre-to-centre direction): the smallest overlap over those axes is an
// upper bound on the true penetration depth, so the signed distance returned is a lower bound
// (conservative for a collision constraint), exact when a face of b is the deepest contact.
// Moving a by `depth` along the minimising axis u separates them: u is the normal from b to a.
Raw sat_penetration(const Body& a, const Body& b, bool a_axes) {
  double best = std::numeric_limits<double>::infinity();
  Eigen::Vector3d best_u = Eigen::Vector3d::UnitZ();
  auto consider = [&](const Eigen::Vector3d& u, double h_b) {
    // a must move along +u by h_b(u) - min_a(u . x) to leave b's slab.
    const double overlap = h_b - u.dot(a.support(-u));
    if (overlap < best) {
      best = overlap;
      best_u = u;
    }
  };
  if (b.normals) {
    // b's own face normals: its support value is the face plane's offset (no vertex loop).
    for (size_t k = 0; k < b.normals->size(); ++k) {
      const Eigen::Vector3d u = b.pose.linear() * (*b.normals)[k];
      consider(u, (*b.offsets)[k] + u.dot(b.pose.translation()));
    }
  }
  // Axes that move with a (its box axes, the centre line) tighten the bound but make the distance's
  // q-derivative depend on the axis too; they are used for robot-robot pairs only, so against fixed
  // obstacles the gradient u^T J(p_a) is exact.
  if (!b.normals || a_axes) {
    std::vector<Eigen::Vector3d> axes;
    if (!b.normals) b.axes(axes, true);
    a.axes(axes, true);
    const Eigen::Vector3d dc = a.pose.translation() - b.pose.translation();
    if (dc.norm() > 1e-12) axes.push_back(dc.normalized());
    for (const auto& u : axes) consider(u, u.dot(b.support(u)));
  }
  const Eigen::Vector3d pa = a.support(-best_u);
  return {-best, pa, pa + best * best_u};
}

// Signed distance of bodies in contact. A sphere (or capsule) is its core point (segment) inflated by
// the radius, so while the core stays outside b the exact distance is core distance - radius (FCL's
// GJK on the core, no EPA); a sphere centre inside a polytope is at depth max_f (n_f . c - h_f)
// (exact for convex polytopes). Everything else: the separating-axis bound.
Raw contact_distance(const Body& a, const Body& b, const fcl::CollisionGeometryd* gb, const Eigen::Isometry3d& tb) {
  static const fcl::DistanceRequestd ccd = make_request(fcl::GST_LIBCCD);
  const bool obstacle = b.normals != nullptr;
  if (a.shape && (a.shape->type == ShapeType::Sphere || a.shape->type == ShapeType::Capsule)) {
    const double r = a.shape->size[0];
    std::shared_ptr<fcl::CollisionGeometryd> core;
    if (a.shape->type == ShapeType::Sphere) core = std::make_shared<fcl::Sphered>(1e-9);
    else core = std::make_shared<fcl::Capsuled>(1e-9, a.shape->size[1]);
    fcl::DistanceResultd res;
    fcl::distance(core.get(), fcl::Transform3d(a.pose.matrix()), gb, fcl::Transform3d(tb.matrix()), ccd, res);
    if (res.min_distance > 1e-9) {
      const Eigen::Vector3d pc = res.nearest_points[0], pb = res.nearest_points[1];
      const Eigen::Vector3d u = (pc - pb) / (pc - pb).norm();  // from b to the core
      return {res.min_distance - r, pc - r * u, pb};  // pa on a's surface, toward b
    }
    if (obstacle && a.shape->type == ShapeType::Sphere) {
      const Eigen::Vector3d c = a.pose.translation();
      double best = -std::numeric_limits<double>::infinity();
      Eigen::Vector3d best_u = Eigen::Vector3d::UnitZ();
      for (size_t k = 0; k < b.normals->size(); ++k) {
        const Eigen::Vector3d u = b.pose.linear() * (*b.normals)[k];
        const double d = u.dot(c) - ((*b.offsets)[k] + u.dot(b.pose.translation()));
        if (d > best) {
          best = d;
          best_u = u;
        }
      }
      // Centre at depth -best below face best_u: the sphere must move best_u by r - best to separate.
      const Eigen::Vector3d pa = c - r * best_u;
      return {best - r, pa, c - best * best_u};
    }
  }
  return sat_penetration(a, b, !obstacle);
}

Raw fcl_distance(const fcl::CollisionGeometryd* a, const Eigen::Isometry3d& ta, const fcl::CollisionGeometryd* b,
                 const Eigen::Isometry3d& tb, const Body& body_a, const Body& body_b) {
  static const fcl::DistanceRequestd ccd = make_request(fcl::GST_LIBCCD), indep = make_request(fcl::GST_INDEP);
  const fcl::Transform3d fa(ta.matrix()), fb(tb.matrix());
  fcl::DistanceResultd r1;
  fcl::distance(a, fa, b, fb, ccd, r1);
  if (!(r1.min_distance > 0)) return contact_distance(body_a, body_b, b, tb);  // in contact or penetrating
  Raw out{r1.min_distance, r1.nearest_points[0], r1.nearest_points[1]};
  // libccd's GJK can stop early on exactly parallel faces (two box links side by side at zero spread:
  // 6.6 cm reported for 6.0 cm). Both solvers return distances between points on the two surfaces, i.e.
  // upper bounds when separated, so for separated primitive pairs (FCL's own GJK has no convex entries)
  // the smaller is kept.
  const bool convex = a->getNodeType() == fcl::GEOM_CONVEX || b->getNodeType() == fcl::GEOM_CONVEX;
  const bool spheres = a->getNodeType() == fcl::GEOM_SPHERE || b->getNodeType() == fcl::GEOM_SPHERE;
  if (!convex && !spheres) {
    fcl::DistanceResultd r2;
    fcl::distance(a, fa, b, fb, indep, r2);
    if (r2.min_distance > 0 && r2.min_distance < out.distance)
      out = {r2.min_distance, r2.nearest_points[0], r2.nearest_points[1]};
  }
  return out;
}

// Box as a polytope (for the table): 8 vertices, 6 outward normals.
void box_polytope(const Eigen::Vector3d& size, std::vector<Eigen::Vector3d>& v, std::vector<Eigen::Vector3d>& n) {
  v.clear();
  n.clear();
  for (int k = 0; k < 8; ++k)
    v.emplace_back((k & 1 ? 0.5 : -0.5) * size[0], (k & 2 ? 0.5 : -0.5) * size[1], (k & 4 ? 0.5 : -0.5) * size[2]);
  for (int k = 0; k < 3; ++k) {
    n.push_back(Eigen::Vector3d::Unit(k));
    n.push_back(-Eigen::Vector3d::Unit(k));
  }
}

}  // namespace

struct CollisionWorld::Impl {
  const RobotModel& model;
  std::vector<Geometry> robot;        // per shape
  std::vector<double> robot_radius;   // bounding sphere about the shape origin
  struct Piece {
    Geometry geometry;
    std::vector<Eigen::Vector3d> vertices, normals;  // local, for the penetration fallback
    std::vector<double> offsets;                     // per normal: max over vertices of n . v
    Eigen::Vector3d centre_local;  // bounding sphere, object frame
    double radius;
    FrameBox box;                  // vertex box, object frame
  };
  std::vector<Piece> pieces;
  Eigen::Isometry3d object_pose = Eigen::Isometry3d::Identity();
  Geometry table;
  std::vector<Eigen::Vector3d> table_vertices, table_normals;
  std::vector<double> table_offsets;
  Eigen::Isometry3d table_pose = Eigen::Isometry3d::Identity();
  FrameBox table_box;

  // Lower bounds on distances (before margins): robot shape s at ts vs a box at `pose`, and two robot
  // shapes.
  double box_lower_bound(int s, const Eigen::Isometry3d& ts, const FrameBox& box, const Eigen::Isometry3d& pose) const {
    const CollisionShape& sh = model.shapes()[s];
    const auto sa = [&](const Eigen::Vector3d& u) { return shape_support(sh, ts, u); };
    // The box's world centre and rotation once per pair, not once per support query.
    const Eigen::Vector3d centre = pose * box.centre;
    const Eigen::Matrix3d rt = pose.linear().transpose();
    const auto sb = [&](const Eigen::Vector3d& u) { return centre.dot(u) + (rt * u).cwiseAbs().dot(box.half); };
    Eigen::Vector3d axes[6];
    for (int k = 0; k < 3; ++k) axes[k] = pose.linear().col(k);
    const int n = 3 + shape_axes(sh, ts, axes + 3);
    return best_gap(sa, sb, ts.translation(), centre, axes, n);
  }
  double pair_lower_bound(int a, const Eigen::Isometry3d& ta, int b, const Eigen::Isometry3d& tb) const {
    const CollisionShape &sha = model.shapes()[a], &shb = model.shapes()[b];
    const auto sa = [&](const Eigen::Vector3d& u) { return shape_support(sha, ta, u); };
    const auto sb = [&](const Eigen::Vector3d& u) { return shape_support(shb, tb, u); };
    Eigen::Vector3d axes[6];
    const int na = shape_axes(sha, ta, axes);
    const int n = na + shape_axes(shb, tb, axes + na);
    return best_gap(sa, sb, ta.translation(), tb.translation(), axes, n);
  }

  explicit Impl(const RobotModel& m) : model(m) {
    for (const auto& s : m.shapes()) {
      robot.push_back(make_geometry(s));
      robot_radius.push_back(bounding_radius(s));
    }
  }

  // Fills d from raw FCL output; `margin` already known; gradient from the robot witness(es).
  void finish(const Kinematics& kin, const Raw& raw, double margin, const Eigen::Vector3d& fallback_dir,
              const DistanceOptions& o, BodyDistance& d) const {
    d.near = true;
    d.distance = raw.distance - margin;
    d.point_robot = raw.pa;
    d.point_other = raw.pb;
    Eigen::Vector3d n = raw.pa - raw.pb;  // separated: from other to robot
    if (raw.distance < 0) n = -n;         // penetrating: pa is inside b, the separating direction is pb - pa
    const double len = n.norm();
    if (len > 1e-12 && std::abs(raw.distance) > 1e-12)
      n /= len;
    else
      n = fallback_dir.norm() > 1e-12 ? Eigen::Vector3d(fallback_dir.normalized()) : Eigen::Vector3d::UnitZ();
    d.normal = n;
    if (o.gradients) kin.add_point_gradient(model.shapes()[d.shape].link, d.point_robot, n, 1.0, d.gradient);
  }

  void reset(BodyDistance& d, int shape, int other, const DistanceOptions& o) const {
    d.shape = shape;
    d.other = other;
    d.distance = o.cutoff;
    d.near = false;
    d.normal = Eigen::Vector3d::UnitZ();
    d.point_robot.setZero();
    d.point_other.setZero();
    if (o.gradients)
      d.gradient.setZero(model.dof());
    else
      d.gradient.resize(0);
  }

  // Robot shape vs object pieces: the nearest piece.
  void vs_object(const Kinematics& kin, int s, const Eigen::Isometry3d& ts, const DistanceOptions& o,
                 BodyDistance& d) const {
    reset(d, s, -1, o);
    const double margin = model.shapes()[s].margin;
    const Eigen::Vector3d c = ts.translation();
    double best = std::numeric_limits<double>::infinity();
    Raw best_raw{};
    int best_piece = -1;
    // Pieces in order of their bounding-sphere lower bound, so that the search stops early.
    std::array<std::pair<double, int>, 64> order_small;
    std::vector<std::pair<double, int>> order_big;
    std::pair<double, int>* order = order_small.data();
    if (pieces.size() > order_small.size()) {
      order_big.resize(pieces.size());
      order = order_big.data();
    }
    int count = 0;
    for (size_t p = 0; p < pieces.size(); ++p) {
      const Eigen::Vector3d pc = object_pose * pieces[p].centre_local;
      double lower = (c - pc).norm() - robot_radius[s] - pieces[p].radius - margin;
      if (lower > o.cutoff) continue;
      if (o.box_bounds) lower = std::max(lower, box_lower_bound(s, ts, pieces[p].box, object_pose) - margin);
      if (lower <= o.cutoff) order[count++] = {lower, static_cast<int>(p)};
    }
    std::sort(order, order + count);
    for (int k = 0; k < count; ++k) {
      const auto [lower, p] = order[k];
      // A piece whose bound exceeds the best distance cannot be nearer, except in contact: there the
      // best is a conservative depth estimate (sat_penetration), and another piece that may touch
      // (bound <= 0, i.e. <= -margin here) may have a deeper estimate; skipping it made the distance jump
      // as pieces entered and left the evaluated set, and SLSQP crawled (the tiny sphere of the
      // evaluation test lost its feasible grasps). So: every piece that may touch, then the nearer ones.
      if (lower > std::max(best, -margin)) break;
      const Raw raw = fcl_distance(robot[s].get(), ts, pieces[p].geometry.get(), object_pose,
                                   Body{&model.shapes()[s], nullptr, nullptr, nullptr, ts},
                                   Body{nullptr, &pieces[p].vertices, &pieces[p].normals, &pieces[p].offsets, object_pose});
      if (raw.distance - margin < best) {
        best = raw.distance - margin;
        best_raw = raw;
        best_piece = static_cast<int>(p);
      }
    }
    if (best_piece < 0 || best > o.cutoff) return;
    d.other = best_piece;
    finish(kin, best_raw, margin, c - object_pose * pieces[best_piece].centre_local, o, d);
  }

  void vs_table(const Kinematics& kin, int s, const Eigen::Isometry3d& ts, const DistanceOptions& o,
                BodyDistance& d) const {
    reset(d, s, -1, o);
    const double margin = model.shapes()[s].margin;
    const double lower = o.box_bounds ? box_lower_bound(s, ts, table_box, table_pose) - margin
                                      : (ts.translation() - table_pose.translation()).norm() - robot_radius[s] -
                                            table_box.half.norm() - margin;
    if (lower > o.cutoff) return;
    const Raw raw = fcl_distance(robot[s].get(), ts, table.get(), table_pose, Body{&model.shapes()[s], nullptr, nullptr, nullptr, ts},
                                 Body{nullptr, &table_vertices, &table_normals, &table_offsets, table_pose});
    if (raw.distance - margin > o.cutoff) return;
    finish(kin, raw, margin, table_pose.linear().col(2), o, d);
  }

  void self_pair(const Kinematics& kin, int a, int b, const DistanceOptions& o, BodyDistance& d) const {
    reset(d, a, b, o);
    const Eigen::Isometry3d ta = kin.shape_pose(a), tb = kin.shape_pose(b);
    const double lower = (ta.translation() - tb.translation()).norm() - robot_radius[a] - robot_radius[b] - o.self_margin;
    if (lower > o.cutoff) return;
    if (o.box_bounds && pair_lower_bound(a, ta, b, tb) - o.self_margin > o.cutoff) return;
    const Raw raw = fcl_distance(robot[a].get(), ta, robot[b].get(), tb, Body{&model.shapes()[a], nullptr, nullptr, nullptr, ta},
                                 Body{&model.shapes()[b], nullptr, nullptr, nullptr, tb});
    if (raw.distance - o.self_margin > o.cutoff) return;
    finish(kin, raw, o.self_margin, ta.translation() - tb.translation(), o, d);
    // The other body moves too: subtract its point velocity along n.
    if (o.gradients) kin.add_point_gradient(model.shapes()[b].link, d.point_other, d.normal, -1.0, d.gradient);
  }
};

CollisionWorld::CollisionWorld(const RobotModel& model) : impl_(std::make_unique<Impl>(model)) {}
CollisionWorld::~CollisionWorld() = default;

void CollisionWorld::set_object(const std::vector<TriangleMesh>& pieces, const Eigen::Isometry3d& world_from_object) {
  std::vector<Impl::Piece> out;
  for (size_t p = 0; p < pieces.size(); ++p) {
    const TriangleMesh& m = pieces[p];
    const std::string where = "object piece " + std::to_string(p);
    if (m.num_vertices() < 4 || m.num_faces() < 4) throw InputError(where + ": fewer than 4 vertices / faces");
    if (!m.vertices.allFinite()) throw InputError(where + ": non-finite vertices");
    if ((m.faces.array() < 0).any() || (m.faces.array() >= m.num_vertices()).any())
      throw InputError(where + ": face index out of range");
    auto verts = std::make_shared<std::vector<Eigen::Vector3d>>();
    for (Eigen::Index v = 0; v < m.num_vertices(); ++v) verts->push_back(m.vertices.row(v).transpose());
    auto faces = std::make_shared<std::vector<int>>();
    for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
      faces->push_back(3);
      for (int k = 0; k < 3; ++k) faces->push_back(m.faces(f, k));
    }
    Impl::Piece piece;
    piece.centre_local = 0.5 * (m.vertices.colwise().minCoeff() + m.vertices.colwise().maxCoeff()).transpose();
    piece.radius = 0;
    for (const auto& v : *verts) piece.radius = std::max(piece.radius, (v - piece.centre_local).norm());
    piece.box.centre = piece.centre_local;
    piece.box.half = 0.5 * (m.vertices.colwise().maxCoeff() - m.vertices.colwise().minCoeff()).transpose();
    piece.geometry = std::make_shared<fcl::Convexd>(verts, static_cast<int>(m.num_faces()), faces);
    piece.vertices = *verts;
    for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
      const Eigen::Vector3d a = m.vertices.row(m.faces(f, 0)).transpose(), b = m.vertices.row(m.faces(f, 1)).transpose(),
                            c = m.vertices.row(m.faces(f, 2)).transpose();
      const Eigen::Vector3d n = (b - a).cross(c - a);
      if (n.norm() < 1e-14) continue;  // degenerate sliver
      const Eigen::Vector3d u = n.normalized();
      bool duplicate = false;
      for (const auto& e : piece.normals) duplicate = duplicate || e.dot(u) > 1 - 1e-9;
      if (!duplicate) piece.normals.push_back(u);
    }
    for (const auto& u : piece.normals) {
      double h = -std::numeric_limits<double>::infinity();
      for (const auto& v : piece.vertices) h = std::max(h, u.dot(v));
      piece.offsets.push_back(h);
    }
    out.push_back(std::move(piece));
  }
  impl_->pieces = std::move(out);
  set_object_pose(world_from_object);
}

void CollisionWorld::set_object_pose(const Eigen::Isometry3d& pose) {
  if (!pose.matrix().allFinite()) throw InputError("collision world: object pose: non-finite");
  impl_->object_pose = pose;
}
void CollisionWorld::clear_object() { impl_->pieces.clear(); }
int CollisionWorld::num_pieces() const { return static_cast<int>(impl_->pieces.size()); }

void CollisionWorld::set_table(const Eigen::Vector3d& size, const Eigen::Isometry3d& pose) {
  if (!size.allFinite() || (size.array() <= 0).any()) throw InputError("collision world: table size must be positive");
  if (!pose.matrix().allFinite()) throw InputError("collision world: table pose: non-finite");
  impl_->table = std::make_shared<fcl::Boxd>(size[0], size[1], size[2]);
  box_polytope(size, impl_->table_vertices, impl_->table_normals);
  impl_->table_offsets.clear();
  for (int k = 0; k < 6; ++k) impl_->table_offsets.push_back(0.5 * size[k / 2]);
  impl_->table_pose = pose;
  impl_->table_box.centre.setZero();
  impl_->table_box.half = 0.5 * size;
}
void CollisionWorld::clear_table() { impl_->table.reset(); }
bool CollisionWorld::has_table() const { return impl_->table != nullptr; }

void CollisionWorld::distances(const Kinematics& kin, const DistanceOptions& o, DistanceReport& out) const {
  if (&kin.model() != &impl_->model) throw InputError("collision world: Kinematics built for another RobotModel");
  if (!(o.cutoff > 0)) throw InputError("collision world: cutoff must be > 0");
  const RobotModel& m = impl_->model;
  const int ns = static_cast<int>(m.shapes().size());
  size_t n_obj = 0, n_tip = 0, n_table = 0;
  const bool object = o.object && !impl_->pieces.empty();
  const bool table = o.table && impl_->table;
  auto slot = [](std::vector<BodyDistance>& v, size_t& n) -> BodyDistance& {
    if (v.size() <= n) v.resize(n + 1);
    return v[n++];
  };
  for (int s = 0; s < ns; ++s) {
    const CollisionShape& sh = m.shapes()[s];
    const Eigen::Isometry3d ts = kin.shape_pose(s);
    if (sh.fingertip ? (o.fingertips && !impl_->pieces.empty()) : object)
      impl_->vs_object(kin, s, ts, o, sh.fingertip ? slot(out.fingertip, n_tip) : slot(out.object, n_obj));
    if (table && m.table_checked(s)) impl_->vs_table(kin, s, ts, o, slot(out.table, n_table));
  }
  out.object.resize(n_obj);
  out.fingertip.resize(n_tip);
  out.table.resize(n_table);
  if (o.self) {
    out.self.resize(m.self_pairs().size());
    for (size_t k = 0; k < m.self_pairs().size(); ++k)
      impl_->self_pair(kin, m.self_pairs()[k].first, m.self_pairs()[k].second, o, out.self[k]);
  } else {
    out.self.clear();
  }
}

DistanceReport CollisionWorld::distances(const Kinematics& kin, const DistanceOptions& options) const {
  DistanceReport r;
  distances(kin, options, r);
  return r;
}

namespace {
double min_of(const std::vector<BodyDistance>& v) {
  double m = std::numeric_limits<double>::infinity();
  for (const auto& d : v) m = std::min(m, d.distance);
  return m;
}
}  // namespace
double DistanceReport::min_object() const { return min_of(object); }
double DistanceReport::min_fingertip() const { return min_of(fingertip); }
double DistanceReport::min_table() const { return min_of(table); }
double DistanceReport::min_self() const { return min_of(self); }

PrimitiveDistance primitive_distance(const CollisionShape& a, const Eigen::Isometry3d& pa, const CollisionShape& b,
                                     const Eigen::Isometry3d& pb) {
  const Geometry ga = make_geometry(a), gb = make_geometry(b);
  const Raw r = fcl_distance(ga.get(), pa, gb.get(), pb, Body{&a, nullptr, nullptr, nullptr, pa}, Body{&b, nullptr, nullptr, nullptr, pb});
  return {r.distance, r.pa, r.pb};
}

}  // namespace pong::grasp
