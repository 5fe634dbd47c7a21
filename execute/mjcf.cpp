#include "execute/mjcf.h"

#include <cmath>
#include <algorithm>
#include <array>
#include <functional>
#include <optional>
#include <limits>
#include <map>
#include <tuple>
#include <sstream>
#include <urdf_parser/urdf_parser.h>

#include "datasets/core/error.h"
#include "surface/convex_decomposition.h"

namespace pong::execute {
namespace {

std::string v3(const Eigen::Vector3d& v) {
  std::ostringstream s;
  s.precision(12);
  s << v.x() << ' ' << v.y() << ' ' << v.z();
  return s.str();
}

std::string quat(const Eigen::Matrix3d& R) {  // MuJoCo order: w x y z
  const Eigen::Quaterniond q(R);
  std::ostringstream s;
  s.precision(12);
  s << q.w() << ' ' << q.x() << ' ' << q.y() << ' ' << q.z();
  return s.str();
}

std::string pose_attrs(const Eigen::Isometry3d& T) {
  return "pos=\"" + v3(T.translation()) + "\" quat=\"" + quat(T.linear()) + "\"";
}

double closed_mesh_volume(const TriangleMesh& m) {
  double v = 0;
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    const Eigen::Vector3d a = m.vertices.row(m.faces(f, 0)).transpose(), b = m.vertices.row(m.faces(f, 1)).transpose(),
                          c = m.vertices.row(m.faces(f, 2)).transpose();
    v += a.dot(b.cross(c)) / 6.0;
  }
  return std::abs(v);
}

std::string geom_for_shape(const grasp::CollisionShape& s, const std::string& name, const char* cls) {
  std::ostringstream g;
  g.precision(12);
  g << "<geom name=\"" << name << "\" class=\"" << cls << "\" " << pose_attrs(s.local) << ' ';
  switch (s.type) {
    case grasp::ShapeType::Box: g << "type=\"box\" size=\"" << v3(0.5 * s.size) << "\""; break;
    case grasp::ShapeType::Sphere: g << "type=\"sphere\" size=\"" << s.size(0) << "\""; break;
    case grasp::ShapeType::Cylinder: g << "type=\"cylinder\" size=\"" << s.size(0) << ' ' << 0.5 * s.size(1) << "\""; break;
    case grasp::ShapeType::Capsule: g << "type=\"capsule\" size=\"" << s.size(0) << ' ' << 0.5 * s.size(1) << "\""; break;
  }
  g << "/>";
  return g.str();
}

struct Plane {
  Eigen::Vector3d n;  // outward unit normal
  double d;           // n . x <= d inside
};

// CGAL's hull lists vertices and faces in an order that differs between calls on the same input (it
// depends on memory addresses): sort the vertices lexicographically, start every face at its smallest
// index (orientation kept) and sort the faces, so that the MJCF text and everything computed from the
// mesh are the same in every run (determinism: same grasp + seed = same sim.json).
TriangleMesh canonical(const TriangleMesh& m) {
  std::vector<int> order(m.num_vertices());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  auto row = [&](int i) { return std::make_tuple(m.vertices(i, 0), m.vertices(i, 1), m.vertices(i, 2)); };
  std::sort(order.begin(), order.end(), [&](int a, int b) { return row(a) < row(b); });
  std::vector<int> where(order.size());
  TriangleMesh out;
  out.vertices.resize(m.num_vertices(), 3);
  for (size_t k = 0; k < order.size(); ++k) {
    out.vertices.row(static_cast<Eigen::Index>(k)) = m.vertices.row(order[k]);
    where[order[k]] = static_cast<int>(k);
  }
  std::vector<std::array<int, 3>> faces;
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    std::array<int, 3> t{where[m.faces(f, 0)], where[m.faces(f, 1)], where[m.faces(f, 2)]};
    std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
    faces.push_back(t);
  }
  std::sort(faces.begin(), faces.end());
  out.faces.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t f = 0; f < faces.size(); ++f)
    for (int k = 0; k < 3; ++k) out.faces(static_cast<Eigen::Index>(f), k) = faces[f][k];
  return out;
}

// The point where planes i < j < k meet (nullopt when they are nearly parallel).
std::optional<Eigen::Vector3d> meet(const std::vector<Plane>& p, int i, int j, int k) {
  Eigen::Matrix3d A;
  A << p[i].n.transpose(), p[j].n.transpose(), p[k].n.transpose();
  if (std::abs(A.determinant()) < 1e-9) return std::nullopt;
  return Eigen::Vector3d(A.partialPivLu().solve(Eigen::Vector3d(p[i].d, p[j].d, p[k].d)));
}

// Vertices of the bounded intersection of half-spaces n . x <= d with `c` strictly inside, by polarity: the
// planes' dual points n / (d - n . c) have a convex hull whose facets are the primal vertices. Each vertex
// is then recomputed from the first (by index) non-degenerate triple of the planes tight at it, so that a
// vertex where 4+ planes meet has the same bits whichever triangle of the dual hull found it. Sorted.
std::vector<Eigen::Vector3d> halfspace_vertices(const std::vector<Plane>& planes, const Eigen::Vector3d& c, double scale) {
  std::vector<Eigen::Vector3d> dual;
  std::map<std::tuple<double, double, double>, int> index;
  for (size_t i = 0; i < planes.size(); ++i) {
    const double h = planes[i].d - planes[i].n.dot(c);
    if (!(h > 0)) throw NumericalError("bounding hull: the piece's centroid is not strictly inside its hull (flat piece?)");
    dual.push_back(planes[i].n / h);
    index.emplace(std::make_tuple(dual.back().x(), dual.back().y(), dual.back().z()), static_cast<int>(i));
  }
  const TriangleMesh h = surface::convex_hull(dual).mesh;
  std::vector<std::tuple<double, double, double>> out;
  for (Eigen::Index f = 0; f < h.num_faces(); ++f) {
    std::array<int, 3> t{};
    for (int k = 0; k < 3; ++k) {
      const auto it = index.find(std::make_tuple(h.vertices(h.faces(f, k), 0), h.vertices(h.faces(f, k), 1), h.vertices(h.faces(f, k), 2)));
      if (it == index.end()) throw NumericalError("bounding hull: a dual hull vertex is not one of the planes");
      t[k] = it->second;
    }
    std::sort(t.begin(), t.end());
    const auto x0 = meet(planes, t[0], t[1], t[2]);
    if (!x0) continue;
    std::vector<int> tight;
    for (size_t p = 0; p < planes.size(); ++p)
      if (std::abs(planes[p].n.dot(*x0) - planes[p].d) <= 1e-9 * scale) tight.push_back(static_cast<int>(p));
    std::optional<Eigen::Vector3d> x;
    for (size_t a = 0; a < tight.size() && !x; ++a)
      for (size_t b = a + 1; b < tight.size() && !x; ++b)
        for (size_t e = b + 1; e < tight.size() && !x; ++e) x = meet(planes, tight[a], tight[b], tight[e]);
    if (!x) x = x0;
    out.emplace_back(x->x(), x->y(), x->z());
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  std::vector<Eigen::Vector3d> X;
  for (const auto& [a, b, e] : out) {
    const Eigen::Vector3d x(a, b, e);
    bool dup = false;  // the same vertex from triples that were not tight at 1e-9 (numerically): merge
    for (const auto& y : X) dup = dup || (x - y).norm() <= 1e-9 * scale;
    if (!dup) X.push_back(x);
  }
  return X;
}

}  // namespace

Eigen::Vector3d pieces_centre_of_mass(const std::vector<TriangleMesh>& pieces) {
  // Each piece uniform, its mass in proportion to its volume (as write_mjcf splits the object's mass), so
  // the centre is the volume-weighted mean of the pieces' centroids (divergence theorem per triangle).
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  double total = 0;
  for (const TriangleMesh& m : pieces) {
    double v = 0;
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
      const Eigen::Vector3d a = m.vertices.row(m.faces(f, 0)).transpose(), b = m.vertices.row(m.faces(f, 1)).transpose(),
                            d = m.vertices.row(m.faces(f, 2)).transpose();
      const double t = a.dot(b.cross(d)) / 6.0;  // signed volume of the tetrahedron (0, a, b, d)
      v += t;
      c += t * (a + b + d) / 4.0;
    }
    if (std::abs(v) <= 0) continue;
    moment += std::abs(v) * (c / v);
    total += std::abs(v);
  }
  if (!(total > 0)) throw InputError("centre of mass: the convex pieces enclose no volume");
  return moment / total;
}

TriangleMesh bounding_hull(const TriangleMesh& piece, int max_vertices, double tolerance_m, double* excess_m) {
  std::vector<Eigen::Vector3d> pts(piece.num_vertices());
  for (Eigen::Index v = 0; v < piece.num_vertices(); ++v) pts[v] = piece.vertices.row(v).transpose();
  const TriangleMesh hull = canonical(surface::convex_hull(pts).mesh);
  if (excess_m) *excess_m = 0;
  const double scale = (hull.bbox_max() - hull.bbox_min()).norm();
  if (!(closed_mesh_volume(hull) > 1e-9 * scale * scale * scale))
    throw NumericalError("bounding hull: the piece is flat (no volume)");
  if (max_vertices <= 0 || hull.num_vertices() <= max_vertices) return hull;
  // The hull's facet planes, coplanar triangles merged (same plane to 1e-9).
  std::vector<Plane> facets;
  {
    std::map<std::tuple<long, long, long, long>, int> seen;
    for (Eigen::Index f = 0; f < hull.num_faces(); ++f) {
      const Eigen::Vector3d a = hull.vertices.row(hull.faces(f, 0)).transpose(), b = hull.vertices.row(hull.faces(f, 1)).transpose(),
                            e = hull.vertices.row(hull.faces(f, 2)).transpose();
      const Eigen::Vector3d cr = (b - a).cross(e - a);
      if (!(cr.norm() > 0)) continue;  // a sliver triangle: its plane is its neighbours'
      const Eigen::Vector3d n = cr.normalized();
      const auto key = std::make_tuple(std::lround(n.x() * 1e9), std::lround(n.y() * 1e9), std::lround(n.z() * 1e9),
                                       std::lround(n.dot(a) * 1e9));
      if (seen.emplace(key, 0).second) facets.push_back({n, n.dot(a)});
    }
  }
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : pts) c += p / static_cast<double>(pts.size());
  // Start: support planes of the 6 axis and 8 diagonal directions (a bounded polytope around the hull).
  std::vector<Plane> sel;
  for (int sx = -1; sx <= 1; ++sx)
    for (int sy = -1; sy <= 1; ++sy)
      for (int sz = -1; sz <= 1; ++sz) {
        const int nz = (sx != 0) + (sy != 0) + (sz != 0);
        if (nz != 1 && nz != 3) continue;
        const Eigen::Vector3d n = Eigen::Vector3d(sx, sy, sz).normalized();
        double d = -std::numeric_limits<double>::infinity();
        for (Eigen::Index v = 0; v < hull.num_vertices(); ++v) d = std::max(d, n.dot(hull.vertices.row(v).transpose()));
        sel.push_back({n, d});
      }
  std::vector<Eigen::Vector3d> X = halfspace_vertices(sel, c, scale);
  double excess = 0;
  // Per vertex: its largest offset outside the hull's facet planes and the first facet giving it. Vertices
  // that survive a cut keep their bits (halfspace_vertices recomputes them from the same plane triple), so
  // only the few new ones are scanned against the thousands of facets.
  std::map<std::tuple<double, double, double>, std::pair<double, int>> offsets;
  auto offset_of = [&](const Eigen::Vector3d& x) {
    const auto key = std::make_tuple(x.x(), x.y(), x.z());
    auto it = offsets.find(key);
    if (it != offsets.end()) return it->second;
    std::pair<double, int> best{0.0, -1};
    for (size_t f = 0; f < facets.size(); ++f) {
      const double o = facets[f].n.dot(x) - facets[f].d;
      if (o > best.first) best = {o, static_cast<int>(f)};
    }
    offsets.emplace(key, best);
    return best;
  };
  for (;;) {
    // The vertex farthest outside the hull's facet planes, and the facet that cuts it off most.
    excess = 0;
    int worst = -1;
    for (const auto& x : X) {
      const auto [o, f] = offset_of(x);
      if (o > excess) excess = o, worst = f;
    }
    if (worst < 0 || excess <= tolerance_m) break;
    std::vector<Plane> next = sel;
    next.push_back(facets[worst]);
    std::vector<Eigen::Vector3d> Xn = halfspace_vertices(next, c, scale);
    if (static_cast<int>(Xn.size()) > max_vertices) break;
    sel = std::move(next);
    X = std::move(Xn);
  }
  if (excess_m) *excess_m = excess;
  return canonical(surface::convex_hull(X).mesh);
}

void SimModelOptions::check() const {
  auto pos = [](double v, const char* f) {
    if (!(v > 0) || !std::isfinite(v)) throw InputError(std::string("simulation option ") + f + ": must be finite and > 0");
  };
  pos(timestep_s, "timestep_s");
  pos(friction, "friction");
  pos(solref_timeconst_s, "solref_timeconst_s");
  pos(impratio, "impratio");
  pos(kp_hand, "kp_hand");
  pos(weld_timeconst_s, "weld_timeconst_s");
  // 24: the starting polytope of bounding_hull (14 support planes) may have that many vertices.
  if (max_piece_vertices != 0 && max_piece_vertices < 24) throw InputError("simulation option max_piece_vertices: must be 0 (off) or >= 24");
  if (!(piece_tolerance_m >= 0)) throw InputError("simulation option piece_tolerance_m: must be >= 0");
  if (!(armature >= 0) || !(extra_damping >= 0)) throw InputError("simulation option armature / extra_damping: must be >= 0");
  if (condim != 1 && condim != 3 && condim != 4 && condim != 6) throw InputError("simulation option condim: must be 1, 3, 4 or 6");
  for (double k : kp_per_joint) pos(k, "kp_per_joint");
  for (double k : kp_arm) pos(k, "kp_arm");
  for (double k : kd_arm)
    if (!(k >= 0) || !std::isfinite(k)) throw InputError("simulation option kd_arm: must be finite and >= 0");
  if (kp_arm.size() != kd_arm.size()) throw InputError("simulation option kd_arm: needs as many values as kp_arm");
  if (!(arm_armature >= 0) || !std::isfinite(arm_armature)) throw InputError("simulation option arm_armature: must be finite and >= 0");
  if (!(torsional_friction >= 0) || !(rolling_friction >= 0) || !std::isfinite(torsional_friction) || !std::isfinite(rolling_friction))
    throw InputError("simulation option friction: the torsional and rolling coefficients must be finite and >= 0");
  pos(solref_dampratio, "solref (damping ratio)");
  for (int k = 0; k < 3; ++k) pos(table_size_m[k], "table_size_m");
  if (nconmax < 1 || njmax < 1) throw InputError("simulation option nconmax / njmax: must be >= 1");
}

Json SimModelOptions::to_json() const {
  return {{"timestep_s", timestep_s},
          {"friction", {friction, torsional_friction, rolling_friction}},
          {"condim", condim},
          {"solref", {solref_timeconst_s, solref_dampratio}},
          {"impratio", impratio},
          {"cone", elliptic_cone ? "elliptic" : "pyramidal"},
          {"multiccd", multiccd},
          {"kp_hand_Nm_per_rad", kp_hand},
          {"kp_per_joint", kp_per_joint},
          {"extra_damping_Nms_per_rad", extra_damping},
          {"armature_kgm2", armature},
          {"weld_timeconst_s", weld_timeconst_s},
          {"kp_arm_Nm_per_rad", kp_arm},
          {"kd_arm_Nms_per_rad", kd_arm},
          {"arm_armature_kgm2", arm_armature},
          {"table_size_m", {table_size_m.x(), table_size_m.y(), table_size_m.z()}},
          {"table", table_plane ? "plane at the table top" : "box"},
          {"max_piece_vertices", max_piece_vertices},
          {"piece_tolerance_m", piece_tolerance_m},
          {"nconmax", nconmax},
          {"njmax", njmax}};
}

// Reads what to_json writes (so a sim.json's recorded settings.model can be given back as an input), plus the
// short names the command line and earlier configurations use (kp_hand, extra_damping, armature, kp_arm,
// kd_arm, arm_armature, solref_timeconst_s, table_plane, a single number for friction). Unknown keys are
// refused: a misspelt gain would otherwise be silently ignored.
SimModelOptions SimModelOptions::from_json(const Json& m, SimModelOptions o) {
  if (!m.is_object()) throw InputError("pickup option model: expected an object");
  auto fail = [](const std::string& k, const std::string& what) -> void {
    throw InputError("pickup option model." + k + ": " + what);
  };
  auto number = [&](const std::string& k, const Json& v) {
    if (!v.is_number()) fail(k, "expected a number");
    return v.get<double>();
  };
  auto integer = [&](const std::string& k, const Json& v) {
    if (!v.is_number_integer()) fail(k, "expected an integer");
    return v.get<int>();
  };
  auto boolean = [&](const std::string& k, const Json& v) {
    if (!v.is_boolean()) fail(k, "expected true or false");
    return v.get<bool>();
  };
  auto numbers = [&](const std::string& k, const Json& v, size_t min_n, size_t max_n) {
    std::vector<double> out;
    if (v.is_number()) out.push_back(v.get<double>());
    else if (v.is_array()) for (const Json& x : v) out.push_back(number(k, x));
    else fail(k, "expected a number or an array of numbers");
    if (out.size() < min_n || out.size() > max_n)
      fail(k, "expected " + (min_n == max_n ? std::to_string(min_n) : std::to_string(min_n) + " to " + std::to_string(max_n)) +
                  " values, got " + std::to_string(out.size()));
    return out;
  };
  auto list = [&](const std::string& k, const Json& v) {
    if (!v.is_array()) fail(k, "expected an array of numbers");
    return numbers(k, v, 0, v.size());
  };
  for (const auto& [k, v] : m.items()) {
    if (k == "timestep_s") o.timestep_s = number(k, v);
    else if (k == "friction") {  // sliding [, torsional [, rolling]]
      const auto f = numbers(k, v, 1, 3);
      o.friction = f[0];
      if (f.size() > 1) o.torsional_friction = f[1];
      if (f.size() > 2) o.rolling_friction = f[2];
    } else if (k == "condim") o.condim = integer(k, v);
    else if (k == "solref") {  // time constant [, damping ratio]
      const auto r = numbers(k, v, 1, 2);
      o.solref_timeconst_s = r[0];
      if (r.size() > 1) o.solref_dampratio = r[1];
    } else if (k == "solref_timeconst_s") o.solref_timeconst_s = number(k, v);
    else if (k == "impratio") o.impratio = number(k, v);
    else if (k == "cone") {
      const std::string c = v.is_string() ? v.get<std::string>() : "";
      if (c != "elliptic" && c != "pyramidal") fail(k, "expected \"elliptic\" or \"pyramidal\"");
      o.elliptic_cone = c == "elliptic";
    } else if (k == "multiccd") o.multiccd = boolean(k, v);
    else if (k == "kp_hand" || k == "kp_hand_Nm_per_rad") o.kp_hand = number(k, v);
    else if (k == "kp_per_joint") o.kp_per_joint = list(k, v);
    else if (k == "extra_damping" || k == "extra_damping_Nms_per_rad") o.extra_damping = number(k, v);
    else if (k == "armature" || k == "armature_kgm2") o.armature = number(k, v);
    else if (k == "weld_timeconst_s") o.weld_timeconst_s = number(k, v);
    else if (k == "kp_arm" || k == "kp_arm_Nm_per_rad") o.kp_arm = list(k, v);
    else if (k == "kd_arm" || k == "kd_arm_Nms_per_rad") o.kd_arm = list(k, v);
    else if (k == "arm_armature" || k == "arm_armature_kgm2") o.arm_armature = number(k, v);
    else if (k == "table_size_m") {
      const auto t = numbers(k, v, 3, 3);
      o.table_size_m = Eigen::Vector3d(t[0], t[1], t[2]);
    } else if (k == "table_plane") o.table_plane = boolean(k, v);
    else if (k == "table") {
      const std::string t = v.is_string() ? v.get<std::string>() : "";
      if (t != "plane" && t != "plane at the table top" && t != "box") fail(k, "expected \"plane\" or \"box\"");
      o.table_plane = t != "box";
    } else if (k == "max_piece_vertices") o.max_piece_vertices = integer(k, v);
    else if (k == "piece_tolerance_m") o.piece_tolerance_m = number(k, v);
    else if (k == "nconmax") o.nconmax = integer(k, v);
    else if (k == "njmax") o.njmax = integer(k, v);
    else fail(k, "unknown field");
  }
  return o;
}

std::string make_mjcf(const SimScene& scene, const SimModelOptions& o) {
  o.check();
  if (!scene.hand) throw InputError("MJCF: no robot model");
  const grasp::RobotModel& model = *scene.hand;
  const bool arm = model.mode() == grasp::RobotMode::ArmHand;
  const std::vector<bool> is_hand_q = model.hand_joints();
  int n_hand = 0, n_arm = 0;
  for (int k = 0; k < model.num_joints(); ++k) (is_hand_q[model.free_dof() + k] ? n_hand : n_arm) += 1;
  if (scene.q_hand.size() != n_hand || !scene.q_hand.allFinite())
    throw InputError("MJCF: q_hand has " + std::to_string(scene.q_hand.size()) + " values, the hand has " +
                     std::to_string(n_hand) + " joints (or non-finite values)");
  if (arm && (scene.q_arm.size() != n_arm || !scene.q_arm.allFinite()))
    throw InputError("MJCF: q_arm has " + std::to_string(scene.q_arm.size()) + " values, the arm has " +
                     std::to_string(n_arm) + " joints (or non-finite values)");
  if (arm && static_cast<int>(o.kp_arm.size()) != n_arm)
    throw InputError("simulation option kp_arm: needs one value per arm joint (" + std::to_string(n_arm) + ")");
  if (!(scene.object_mass_kg > 0)) throw InputError("MJCF: object mass must be > 0");
  if (scene.pieces.empty()) throw InputError("MJCF: the object has no convex pieces");
  if (!o.kp_per_joint.empty() && static_cast<int>(o.kp_per_joint.size()) != n_hand)
    throw InputError("simulation option kp_per_joint: needs one value per hand joint (" + std::to_string(n_hand) + ")");

  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDFFile(scene.urdf.string());
  if (!urdf) throw IoError(scene.urdf.string() + ": could not be read or parsed as URDF");

  std::ostringstream x;
  x.precision(12);
  x << "<mujoco model=\"pong_pickup\">\n"
    << "  <compiler angle=\"radian\" autolimits=\"true\" inertiafromgeom=\"auto\" boundmass=\"1e-6\" boundinertia=\"1e-10\"/>\n"
    << "  <option timestep=\"" << o.timestep_s << "\" cone=\"" << (o.elliptic_cone ? "elliptic" : "pyramidal")
    << "\" impratio=\"" << o.impratio << "\" gravity=\"0 0 -9.81\">\n"
    << "    <flag multiccd=\"" << (o.multiccd ? "enable" : "disable") << "\"/>\n  </option>\n"
    << "  <visual><global offwidth=\"1280\" offheight=\"960\"/></visual>\n"
    << "  <size nconmax=\"" << o.nconmax << "\" njmax=\"" << o.njmax << "\"/>\n"
    << "  <default>\n"
    << "    <geom condim=\"" << o.condim << "\" friction=\"" << o.friction << ' ' << o.torsional_friction << ' '
    << o.rolling_friction << "\" solref=\"" << o.solref_timeconst_s << ' ' << o.solref_dampratio << "\"/>\n"
    // Collision filter: robot {1, 0}, object {2, 1|4}, table {4, 1|2}: robot-object, robot-table and
    // object-table collide; robot-robot does not.
    << "    <default class=\"robot\"><geom contype=\"1\" conaffinity=\"0\" density=\"0\" rgba=\"0.2 0.2 0.22 1\"/></default>\n"
    // The arm links of config.table_excluded_links (the base on the table) collide with nothing.
    << "    <default class=\"robot_base\"><geom contype=\"8\" conaffinity=\"0\" density=\"0\" rgba=\"0.85 0.85 0.85 1\"/></default>\n"
    << "    <default class=\"object\"><geom contype=\"2\" conaffinity=\"5\" rgba=\"0.85 0.55 0.2 1\"/></default>\n"
    << "  </default>\n";

  // Object pieces as inline-vertex meshes (MuJoCo takes their convex hull).
  x << "  <asset>\n";
  for (size_t i = 0; i < scene.pieces.size(); ++i) {
    TriangleMesh p = scene.pieces[i];
    if (o.max_piece_vertices > 0 && p.num_vertices() > o.max_piece_vertices) {
      try {
        p = bounding_hull(scene.pieces[i], o.max_piece_vertices, o.piece_tolerance_m);
      } catch (const NumericalError&) {
        // A nearly flat sliver (its centroid not strictly inside its hull): simulated exactly, as before.
      }
    }
    x << "    <mesh name=\"piece_" << i << "\" vertex=\"";
    for (Eigen::Index v = 0; v < p.num_vertices(); ++v) x << (v ? " " : "") << v3(p.vertices.row(v).transpose());
    x << "\"/>\n";
  }
  x << "    <texture name=\"grid\" type=\"2d\" builtin=\"checker\" rgb1=\"0.75 0.75 0.75\" rgb2=\"0.6 0.6 0.6\" width=\"256\" height=\"256\"/>\n"
    << "    <material name=\"table\" texture=\"grid\" texrepeat=\"8 8\"/>\n  </asset>\n";

  x << "  <worldbody>\n"
    << "    <light pos=\"0 0 2\" dir=\"0 0 -1\" directional=\"true\"/>\n"
    << "    <geom name=\"table\" contype=\"4\" conaffinity=\"3\" material=\"table\" ";
  if (o.table_plane)  // size: half extents of the rendered rectangle (the collision plane is infinite), grid spacing
    x << "type=\"plane\" size=\"" << 0.5 * o.table_size_m.x() << ' ' << 0.5 * o.table_size_m.y() << " 0.05\" pos=\""
      << v3(Eigen::Vector3d(scene.table_centre_xy.x(), scene.table_centre_xy.y(), scene.table_top_z)) << "\"/>\n";
  else
    x << "type=\"box\" size=\"" << v3(0.5 * o.table_size_m) << "\" pos=\""
      << v3(Eigen::Vector3d(scene.table_centre_xy.x(), scene.table_centre_xy.y(), scene.table_top_z - 0.5 * o.table_size_m.z()))
      << "\"/>\n";

  // Object: mass split over the pieces by volume.
  std::vector<double> vol(scene.pieces.size());
  double total = 0;
  for (size_t i = 0; i < vol.size(); ++i) total += vol[i] = closed_mesh_volume(scene.pieces[i]);
  if (!(total > 0)) throw InputError("MJCF: the convex pieces enclose no volume");
  x << "    <body name=\"object\" " << pose_attrs(scene.T_world_object) << ">\n      <freejoint name=\"object_free\"/>\n";
  for (size_t i = 0; i < vol.size(); ++i)
    x << "      <geom name=\"piece_" << i << "\" class=\"object\" type=\"mesh\" mesh=\"piece_" << i << "\" mass=\""
      << std::max(scene.object_mass_kg * vol[i] / total, 1e-6) << "\"/>\n";
  x << "    </body>\n";

  // Hand only: the wrist target the palm is welded to.
  if (!arm) x << "    <body name=\"wrist_target\" mocap=\"true\" " << pose_attrs(scene.palm_world) << "/>\n";

  // The robot: links in the RobotModel's tree; link 0 is the hand root (palm) with a free joint (hand only)
  // or the arm base, fixed at the world origin (arm + hand).
  const auto& excluded = model.config().table_excluded_links;
  // Position of q index j among the arm (resp. hand) joints.
  auto arm_index = [&](int j) {
    int n = 0;
    for (int i = model.free_dof(); i < j; ++i) n += is_hand_q[i] ? 0 : 1;
    return n;
  };
  auto hand_index = [&](int j) {
    int n = 0;
    for (int i = model.free_dof(); i < j; ++i) n += is_hand_q[i] ? 1 : 0;
    return n;
  };
  const auto& links = model.links();
  std::vector<std::vector<int>> children(links.size());
  for (size_t l = 1; l < links.size(); ++l) children[links[l].parent].push_back(static_cast<int>(l));
  std::function<void(int, int)> emit = [&](int l, int depth) {
    const grasp::RobotLink& link = links[l];
    const std::string ind(2 * depth, ' ');
    const Eigen::Isometry3d pose = l == 0 ? (arm ? Eigen::Isometry3d::Identity() : scene.palm_world) : link.origin;
    x << ind << "<body name=\"" << link.name << "\" " << pose_attrs(pose) << ">\n";
    if (l == 0 && !arm) x << ind << "  <freejoint name=\"palm_free\"/>\n";
    const urdf::LinkConstSharedPtr ul = urdf->getLink(link.name);
    if (ul && ul->inertial && ul->inertial->mass > 0) {
      const auto& in = *ul->inertial;
      // MuJoCo refuses quat together with fullinertia: rotate the tensor into the link frame instead.
      const auto& r = in.origin.rotation;
      const Eigen::Matrix3d R = Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
      Eigen::Matrix3d I;
      I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
      const Eigen::Matrix3d Il = R * I * R.transpose();
      x << ind << "  <inertial pos=\"" << in.origin.position.x << ' ' << in.origin.position.y << ' ' << in.origin.position.z
        << "\" mass=\"" << in.mass << "\" fullinertia=\"" << Il(0, 0) << ' ' << Il(1, 1) << ' ' << Il(2, 2) << ' ' << Il(0, 1)
        << ' ' << Il(0, 2) << ' ' << Il(1, 2) << "\"/>\n";
    } else if (link.joint >= 0 || (l == 0 && !arm)) {
      throw InputError(scene.urdf.string() + ": link '" + link.name + "': a moving link needs an <inertial> with mass > 0");
    }
    if (link.joint >= 0) {
      const int j = link.joint;  // q index (FreeHand: >= 6)
      const urdf::JointConstSharedPtr uj = urdf->getJoint(link.joint_name);
      const double urdf_damping = uj && uj->dynamics ? uj->dynamics->damping : 0.0;
      // Arm joints: the impedance's D term as (implicit) joint damping; hand joints: the URDF's + extra.
      const int arm_k = is_hand_q[j] ? -1 : arm_index(j);
      const double damping = arm_k >= 0 ? o.kd_arm[arm_k] : urdf_damping + o.extra_damping;
      x << ind << "  <joint name=\"" << link.joint_name << "\" type=\""
        << (link.joint_type == grasp::JointType::Prismatic ? "slide" : "hinge") << "\" axis=\"" << v3(link.axis)
        << "\" range=\"" << model.lower()[j] << ' ' << model.upper()[j] << "\" damping=\"" << damping << "\" armature=\""
        << (arm_k >= 0 ? o.arm_armature : o.armature) << "\"/>\n";
    }
    const bool base = std::find(excluded.begin(), excluded.end(), link.name) != excluded.end();
    for (size_t k = 0; k < link.shapes.size(); ++k)
      x << ind << "  " << geom_for_shape(model.shapes()[link.shapes[k]], link.name + "_geom" + std::to_string(k), base ? "robot_base" : "robot")
        << "\n";
    for (int c : children[l]) emit(c, depth + 1);
    x << ind << "</body>\n";
  };
  emit(0, 2);
  x << "  </worldbody>\n";

  if (!arm)
    x << "  <equality>\n    <weld name=\"wrist\" body1=\"" << links[0].name << "\" body2=\"wrist_target\" solref=\""
      << o.weld_timeconst_s << " 1\"/>\n  </equality>\n";

  // Actuators in joint order (ArmHand: the 7 arm joints first, then the hand's 16).
  x << "  <actuator>\n";
  for (int k = 0; k < model.num_joints(); ++k) {
    const int j = model.free_dof() + k;
    const int arm_k = is_hand_q[j] ? -1 : arm_index(j);
    double kp = 0;
    if (arm_k >= 0) kp = o.kp_arm[arm_k];
    else kp = o.kp_per_joint.empty() ? o.kp_hand : o.kp_per_joint[hand_index(j)];
    const double eff = model.effort()[j];
    x << "    <position name=\"act_" << model.joint_names()[k] << "\" joint=\"" << model.joint_names()[k] << "\" kp=\"" << kp << "\"";
    // Hand set-points stay in the joint range; the arm's include a velocity feed-forward (simulation.cpp).
    if (arm_k < 0) x << " ctrlrange=\"" << model.lower()[j] << ' ' << model.upper()[j] << "\"";
    // Hand: eq. 15 limited to the URDF effort. Arm: not limited here, because the actuator's share
    // kp (q_d - q) + kd qd_d includes the velocity feed-forward that cancels the joint damping -kd qd: only
    // their sum is the motor torque (simulation.cpp records its peak against the URDF effort).
    if (arm_k < 0 && std::isfinite(eff) && eff > 0) x << " forcelimited=\"true\" forcerange=\"" << -eff << ' ' << eff << "\"";
    x << "/>\n";
  }
  x << "  </actuator>\n</mujoco>\n";
  return x.str();
}

}  // namespace pong::execute
