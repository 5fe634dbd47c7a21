#include "grasp/contact_model.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>
#include <vector>

#include "datasets/core/error.h"

namespace pong::grasp {
namespace {

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

std::string col_name(const char* field, int i) { return std::string(field) + "[" + std::to_string(i) + "]"; }

void check_finite(const Eigen::Matrix3Xd& m, const char* field) {
  for (int i = 0; i < m.cols(); ++i)
    if (!m.col(i).allFinite()) throw InputError(col_name(field, i) + ": not a finite vector (NaN or inf)");
}

Eigen::Matrix3d cross_matrix(const Eigen::Vector3d& a) {
  Eigen::Matrix3d m;
  m << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
  return m;
}

}  // namespace

void ContactSet::check(double tol) const {
  const int n = size();
  if (n < 2) throw InputError("contacts: need at least 2 contacts, got " + std::to_string(n));
  if (normals.cols() != n)
    throw InputError("normals: expected " + std::to_string(n) + " (one per contact), got " +
                     std::to_string(normals.cols()));
  if (t1.cols() != n)
    throw InputError("t1: expected " + std::to_string(n) + " (one per contact), got " + std::to_string(t1.cols()));
  if (t2.cols() != n)
    throw InputError("t2: expected " + std::to_string(n) + " (one per contact), got " + std::to_string(t2.cols()));
  check_finite(points, "contacts");
  check_finite(normals, "normals");
  check_finite(t1, "t1");
  check_finite(t2, "t2");
  for (int i = 0; i < n; ++i) {
    const double nn = normals.col(i).norm();
    if (nn == 0.0) throw InputError(col_name("normals", i) + ": zero vector");
    if (std::abs(nn - 1.0) > tol)
      throw InputError(col_name("normals", i) + ": not unit length (|n| = " + fmt(nn) + ")");
    const double a = t1.col(i).norm(), b = t2.col(i).norm();
    if (std::abs(a - 1.0) > tol) throw InputError(col_name("t1", i) + ": not unit length (|t1| = " + fmt(a) + ")");
    if (std::abs(b - 1.0) > tol) throw InputError(col_name("t2", i) + ": not unit length (|t2| = " + fmt(b) + ")");
    const double d1 = t1.col(i).dot(normals.col(i)), d2 = t2.col(i).dot(normals.col(i));
    const double d12 = t1.col(i).dot(t2.col(i));
    if (std::abs(d1) > tol) throw InputError(col_name("t1", i) + ": not orthogonal to the normal (t1.n = " + fmt(d1) + ")");
    if (std::abs(d2) > tol) throw InputError(col_name("t2", i) + ": not orthogonal to the normal (t2.n = " + fmt(d2) + ")");
    if (std::abs(d12) > tol) throw InputError(col_name("t2", i) + ": not orthogonal to t1 (t1.t2 = " + fmt(d12) + ")");
  }
}

void frogger_frame(const Eigen::Vector3d& n, Eigen::Vector3d& t1, Eigen::Vector3d& t2) {
  Eigen::Vector3d z(1.2, 2.3, 3.4);
  Eigen::Vector3d t = z - n.dot(z) * n;
  if (t.norm() < 1e-6 * z.norm()) {
    z = Eigen::Vector3d(3.4, -1.2, 2.3);
    t = z - n.dot(z) * n;
  }
  t1 = t.normalized();
  t2 = n.cross(t1);
}

ContactSet make_contacts(const Eigen::Matrix3Xd& points, const Eigen::Matrix3Xd& normals) {
  ContactSet c;
  c.points = points;
  c.normals = normals;
  c.t1.resize(3, normals.cols());
  c.t2.resize(3, normals.cols());
  for (int i = 0; i < normals.cols(); ++i) {
    const double nn = normals.col(i).norm();
    if (!(nn > 0.0) || !std::isfinite(nn)) {
      // Leave a recognisable frame; check() reports the normal itself.
      c.t1.col(i) = Eigen::Vector3d::UnitX();
      c.t2.col(i) = Eigen::Vector3d::UnitY();
      continue;
    }
    Eigen::Vector3d a, b;
    frogger_frame(normals.col(i) / nn, a, b);
    c.t1.col(i) = a;
    c.t2.col(i) = b;
  }
  return c;
}

void PyramidOptions::check() const {
  if (!std::isfinite(mu) || mu <= 0.0) throw InputError("mu: must be a positive number, got " + fmt(mu));
  if (n_s < 3 || n_s > 64) throw InputError("n_s: pyramid sides must be in [3, 64], got " + std::to_string(n_s));
  if (!std::isfinite(torque_scale) || torque_scale <= 0.0)
    throw InputError("torque_scale: must be a positive length, got " + fmt(torque_scale));
  if (!torque_origin.allFinite()) throw InputError("torque_origin: not a finite vector");
  if (!std::isfinite(generator_phase)) throw InputError("generator_phase: not a finite number");
  if (!(unit_tolerance > 0.0 && unit_tolerance < 0.1))
    throw InputError("unit_tolerance: must be in (0, 0.1), got " + fmt(unit_tolerance));
}

GeneratorTrig::GeneratorTrig(const PyramidOptions& o) {
  if (o.n_s < 1 || o.n_s > static_cast<int>(c.size()))
    throw InputError("n_s: pyramid sides must be in [1, 64] here, got " + std::to_string(o.n_s));
  for (int j = 0; j < o.n_s; ++j) {
    const double a = generator_angle(j, o);
    c[j] = std::cos(a);
    s[j] = std::sin(a);
  }
}

Eigen::Matrix<double, 6, 3> basis_map(const Eigen::Vector3d& r, const Eigen::Vector3d& g, double mu) {
  Eigen::Matrix<double, 6, 3> T;
  const Eigen::Matrix3d F = Eigen::Matrix3d::Identity() + mu * cross_matrix(g);
  T.topRows<3>() = F;
  T.bottomRows<3>() = cross_matrix(r) * F;
  return T;
}

void wrench_matrix(const ContactSet& c, const PyramidOptions& o, Matrix6Xd& W) {
  const int nf = c.size(), ns = o.n_s;
  W.resize(6, nf * ns);
  const GeneratorTrig trig(o);
  for (int i = 0; i < nf; ++i) {
    const Eigen::Vector3d r = torque_arm(c.points.col(i), o);
    const Eigen::Vector3d n = c.normals.col(i);
    for (int j = 0; j < ns; ++j) {
      const Eigen::Vector3d g = trig.c[j] * c.t1.col(i) + trig.s[j] * c.t2.col(i);
      const Eigen::Vector3d f = n + o.mu * g.cross(n);  // eq. 5-6
      W.col(i * ns + j) << f, r.cross(f);
    }
  }
}

Matrix6Xd wrench_matrix(const ContactSet& c, const PyramidOptions& o) {
  Matrix6Xd W;
  wrench_matrix(c, o, W);
  return W;
}

Matrix6Xd unit_wrench_matrix(const ContactSet& c, const PyramidOptions& o) {
  const int nf = c.size(), ns = o.n_s;
  Matrix6Xd W(6, nf * ns);
  for (int i = 0; i < nf; ++i) {
    const Eigen::Vector3d r = torque_arm(c.points.col(i), o);
    const Eigen::Vector3d n = c.normals.col(i);
    for (int j = 0; j < ns; ++j) {
      const Eigen::Vector3d g = generator(c.t1.col(i), c.t2.col(i), j, o);
      const Eigen::Vector3d f = (n + o.mu * g.cross(n)).normalized();
      W.col(i * ns + j) << f, r.cross(f);
    }
  }
  return W;
}

int structural_dependencies(const int* columns, int count, int n_s) {
  if (count <= 3) return 0;
  // Finger of each column (one integer division per column, not per pair), then a double loop over
  // the few columns (<= n_w) counting each finger once.
  constexpr int kStack = 64;
  std::array<int, kStack> stack;
  std::vector<int> heap;
  int* finger = stack.data();
  if (count > kStack) {
    heap.resize(count);
    finger = heap.data();
  }
  for (int a = 0; a < count; ++a) finger[a] = columns[a] / n_s;
  int total = 0;
  for (int a = 0; a < count; ++a) {
    const int f = finger[a];
    bool first = true;
    for (int b = 0; b < a; ++b)
      if (finger[b] == f) {
        first = false;
        break;
      }
    if (!first) continue;
    int s = 0;
    for (int b = a; b < count; ++b)
      if (finger[b] == f) ++s;
    total += std::max(0, s - 3);
  }
  return total;
}

void ContactGradient::resize_zero(int n_f) {
  x.setZero(3, n_f);
  n.setZero(3, n_f);
  t1.setZero(3, n_f);
  t2.setZero(3, n_f);
  sigma.setZero(2, n_f);
}

void accumulate_finger_wrench_gradient(const ContactSet& c, const PyramidOptions& o, const GeneratorTrig& trig,
                                       const Matrix6Xd& G, int i, ContactGradient& out) {
  const int ns = o.n_s;
  const double mu = o.mu;
  const Eigen::Vector3d r = torque_arm(c.points.col(i), o);
  const Eigen::Vector3d n = c.normals.col(i);
  Eigen::Vector3d dx = Eigen::Vector3d::Zero(), dn = Eigen::Vector3d::Zero();
  Eigen::Vector3d dt1 = Eigen::Vector3d::Zero(), dt2 = Eigen::Vector3d::Zero();
  for (int j = 0; j < ns; ++j) {
    const double cj = trig.c[j], sj = trig.s[j];
    const Eigen::Vector3d g = cj * c.t1.col(i) + sj * c.t2.col(i);
    const Eigen::Vector3d f = n + mu * g.cross(n);
    const Eigen::Vector3d gf = G.col(i * ns + j).head<3>();
    const Eigen::Vector3d gt = G.col(i * ns + j).tail<3>();
    // M depends on w = [f; r x f]: a.(r x f) = r.(f x a) = f.(a x r).
    dx += f.cross(gt);
    const Eigen::Vector3d h = gf + gt.cross(r);  // dM/df
    // f = n + mu g x n: h.(g x n) = n.(h x g) = g.(n x h).
    dn += h + mu * h.cross(g);
    const Eigen::Vector3d dg = mu * n.cross(h);
    dt1 += cj * dg;
    dt2 += sj * dg;
  }
  out.x.col(i) += dx / o.torque_scale;
  out.n.col(i) += dn;
  out.t1.col(i) += dt1;
  out.t2.col(i) += dt2;
}

void accumulate_column_wrench_gradient(const ContactSet& c, const PyramidOptions& o, const GeneratorTrig& trig,
                                       int column, const Vector6d& gw, ContactGradient& out) {
  const int i = column / o.n_s, j = column % o.n_s;
  const double mu = o.mu, cj = trig.c[j], sj = trig.s[j];
  const Eigen::Vector3d r = torque_arm(c.points.col(i), o);
  const Eigen::Vector3d n = c.normals.col(i);
  const Eigen::Vector3d g = cj * c.t1.col(i) + sj * c.t2.col(i);
  const Eigen::Vector3d f = n + mu * g.cross(n);
  const Eigen::Vector3d gf = gw.head<3>(), gt = gw.tail<3>();
  // As in accumulate_finger_wrench_gradient, for the one column.
  out.x.col(i) += f.cross(gt) / o.torque_scale;
  const Eigen::Vector3d h = gf + gt.cross(r);
  out.n.col(i) += h + mu * h.cross(g);
  const Eigen::Vector3d dg = mu * n.cross(h);
  out.t1.col(i) += cj * dg;
  out.t2.col(i) += sj * dg;
}

void accumulate_wrench_gradient(const ContactSet& c, const PyramidOptions& o, const Matrix6Xd& G,
                                ContactGradient& out) {
  const GeneratorTrig trig(o);
  for (int i = 0; i < c.size(); ++i) accumulate_finger_wrench_gradient(c, o, trig, G, i, out);
}

}  // namespace pong::grasp
