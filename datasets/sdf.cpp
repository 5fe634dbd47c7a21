#include "datasets/sdf.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace pong::datasets {
namespace {

using Eigen::AlignedBox3d;
using Eigen::Vector2d;
using Eigen::Vector3d;

// A box standing for "unbounded" (half-spaces): far larger than any object here.
AlignedBox3d huge_box() { return AlignedBox3d(Vector3d::Constant(-1e3), Vector3d::Constant(1e3)); }

AlignedBox3d expanded(AlignedBox3d b, double r) {
  if (b.isEmpty()) return b;
  b.min().array() -= r;
  b.max().array() += r;
  return b;
}

double box_distance(const Vector3d& p, const Vector3d& h) {
  const Vector3d q = p.cwiseAbs() - h;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

// Lower bound of the distance from p to an axis-aligned box (0 inside).
double outside_distance(const AlignedBox3d& b, const Vector3d& p) {
  const Vector3d d = (b.min() - p).cwiseMax(p - b.max()).cwiseMax(0.0);
  return d.norm();
}

class Box final : public SdfNode {
 public:
  Box(Vector3d h, double r, int part) : h_(h.array() - r), r_(r), part_(part) {}
  SdfSample eval(const Vector3d& p) const override { return {box_distance(p, h_) - r_, part_}; }
  AlignedBox3d bounds() const override {
    const Vector3d e = h_.array() + r_;
    return AlignedBox3d(-e, e);
  }

 private:
  Vector3d h_;
  double r_;
  int part_;
};

class Sphere final : public SdfNode {
 public:
  Sphere(double r, int part) : r_(r), part_(part) {}
  SdfSample eval(const Vector3d& p) const override { return {p.norm() - r_, part_}; }
  AlignedBox3d bounds() const override { return AlignedBox3d(Vector3d::Constant(-r_), Vector3d::Constant(r_)); }

 private:
  double r_;
  int part_;
};

// Quilez's ellipsoid bound: k0 (k0 - 1) / k1 with k0 = |p / r|, k1 = |p / r^2|; exact on the
// surface and on the axes, a close approximation elsewhere.
class Ellipsoid final : public SdfNode {
 public:
  Ellipsoid(Vector3d r, int part) : r_(r), part_(part) {}
  SdfSample eval(const Vector3d& p) const override {
    const double k0 = p.cwiseQuotient(r_).norm();
    const double k1 = p.cwiseQuotient(r_.cwiseProduct(r_)).norm();
    if (k1 < 1e-300) return {-r_.minCoeff(), part_};
    return {k0 * (k0 - 1.0) / k1, part_};
  }
  AlignedBox3d bounds() const override { return AlignedBox3d(-r_, r_); }

 private:
  Vector3d r_;
  int part_;
};

class Capsule final : public SdfNode {
 public:
  Capsule(Vector3d a, Vector3d b, double r, int part) : a_(a), b_(b), r_(r), part_(part) {}
  SdfSample eval(const Vector3d& p) const override {
    const Vector3d pa = p - a_, ba = b_ - a_;
    const double den = ba.squaredNorm();
    const double h = den > 0 ? std::clamp(pa.dot(ba) / den, 0.0, 1.0) : 0.0;
    return {(pa - ba * h).norm() - r_, part_};
  }
  AlignedBox3d bounds() const override {
    AlignedBox3d b(a_);
    b.extend(b_);
    return expanded(b, r_);
  }

 private:
  Vector3d a_, b_;
  double r_;
  int part_;
};

// Capped cylinder along z with its profile rounded by `e` (e = 0: sharp edges).
class Cylinder final : public SdfNode {
 public:
  Cylinder(double r, double h, double e, int part) : r_(r - e), h_(h - e), e_(e), part_(part) {}
  SdfSample eval(const Vector3d& p) const override {
    const Vector2d d(std::hypot(p.x(), p.y()) - r_, std::abs(p.z()) - h_);
    return {std::min(d.maxCoeff(), 0.0) + d.cwiseMax(0.0).norm() - e_, part_};
  }
  AlignedBox3d bounds() const override {
    const double R = r_ + e_, H = h_ + e_;
    return AlignedBox3d(Vector3d(-R, -R, -H), Vector3d(R, R, H));
  }

 private:
  double r_, h_, e_;
  int part_;
};

// Quilez's exact capped cone, axis z.
class CappedCone final : public SdfNode {
 public:
  CappedCone(double h, double r1, double r2, int part) : h_(h), r1_(r1), r2_(r2), part_(part) {}
  SdfSample eval(const Vector3d& p) const override {
    const Vector2d q(std::hypot(p.x(), p.y()), p.z());
    const Vector2d k1(r2_, h_), k2(r2_ - r1_, 2.0 * h_);
    const Vector2d ca(q.x() - std::min(q.x(), q.y() < 0 ? r1_ : r2_), std::abs(q.y()) - h_);
    const Vector2d cb = q - k1 + k2 * std::clamp((k1 - q).dot(k2) / k2.squaredNorm(), 0.0, 1.0);
    const double s = (cb.x() < 0 && ca.y() < 0) ? -1.0 : 1.0;
    return {s * std::sqrt(std::min(ca.squaredNorm(), cb.squaredNorm())), part_};
  }
  AlignedBox3d bounds() const override {
    const double r = std::max(r1_, r2_);
    return AlignedBox3d(Vector3d(-r, -r, -h_), Vector3d(r, r, h_));
  }

 private:
  double h_, r1_, r2_;
  int part_;
};

class Torus final : public SdfNode {
 public:
  Torus(double R, double r, int part) : R_(R), r_(r), part_(part) {}
  SdfSample eval(const Vector3d& p) const override {
    return {std::hypot(std::hypot(p.x(), p.y()) - R_, p.z()) - r_, part_};
  }
  AlignedBox3d bounds() const override {
    const double e = R_ + r_;
    return AlignedBox3d(Vector3d(-e, -e, -r_), Vector3d(e, e, r_));
  }

 private:
  double R_, r_;
  int part_;
};

class HalfSpace final : public SdfNode {
 public:
  HalfSpace(Vector3d n, double offset, int part) : n_(n.normalized()), offset_(offset), part_(part) {}
  SdfSample eval(const Vector3d& p) const override { return {n_.dot(p) - offset_, part_}; }
  AlignedBox3d bounds() const override { return huge_box(); }

 private:
  Vector3d n_;
  double offset_;
  int part_;
};

// ---- Transforms and offsets ----

class Rigid final : public SdfNode {
 public:
  // The solid is moved by x -> r x + t; samples are pulled back by r^T (p - t).
  Rigid(Sdf child, Eigen::Matrix3d r, Vector3d t) : child_(std::move(child)), rt_(r.transpose()), r_(r), t_(t) {}
  SdfSample eval(const Vector3d& p) const override { return child_(rt_ * (p - t_)); }
  AlignedBox3d bounds() const override {
    const AlignedBox3d b = child_.bounds();
    AlignedBox3d out;
    for (int c = 0; c < 8; ++c) out.extend(r_ * b.corner(static_cast<AlignedBox3d::CornerType>(c)) + t_);
    return out;
  }

 private:
  Sdf child_;
  Eigen::Matrix3d rt_, r_;
  Vector3d t_;
};

class Scale final : public SdfNode {
 public:
  Scale(Sdf child, double s) : child_(std::move(child)), s_(s) {}
  SdfSample eval(const Vector3d& p) const override {
    SdfSample v = child_(p / s_);
    v.distance *= s_;
    return v;
  }
  AlignedBox3d bounds() const override {
    const AlignedBox3d b = child_.bounds();
    return AlignedBox3d(b.min() * s_, b.max() * s_);
  }

 private:
  Sdf child_;
  double s_;
};

class Inflate final : public SdfNode {
 public:
  Inflate(Sdf child, double r) : child_(std::move(child)), r_(r) {}
  SdfSample eval(const Vector3d& p) const override {
    SdfSample v = child_(p);
    v.distance -= r_;
    return v;
  }
  AlignedBox3d bounds() const override { return expanded(child_.bounds(), std::max(r_, 0.0)); }

 private:
  Sdf child_;
  double r_;
};

class Shell final : public SdfNode {
 public:
  Shell(Sdf child, double t) : child_(std::move(child)), half_(0.5 * t) {}
  SdfSample eval(const Vector3d& p) const override {
    SdfSample v = child_(p);
    v.distance = std::abs(v.distance) - half_;
    return v;
  }
  AlignedBox3d bounds() const override { return expanded(child_.bounds(), half_); }

 private:
  Sdf child_;
  double half_;
};

class Relabel final : public SdfNode {
 public:
  Relabel(Sdf child, int part) : child_(std::move(child)), part_(part) {}
  SdfSample eval(const Vector3d& p) const override { return {child_(p).distance, part_}; }
  AlignedBox3d bounds() const override { return child_.bounds(); }

 private:
  Sdf child_;
  int part_;
};

class Paint final : public SdfNode {
 public:
  Paint(Sdf child, std::function<int(const Vector3d&, int)> f) : child_(std::move(child)), f_(std::move(f)) {}
  SdfSample eval(const Vector3d& p) const override {
    SdfSample v = child_(p);
    v.part = f_(p, v.part);
    return v;
  }
  AlignedBox3d bounds() const override { return child_.bounds(); }

 private:
  Sdf child_;
  std::function<int(const Vector3d&, int)> f_;
};

// ---- Booleans ----

// n-ary union. Children whose bounding box is farther than the best value so far are skipped: they
// are positive there (outside their solid), so the sign, and the value wherever the surface is
// closer than their box, are unchanged.
class Union final : public SdfNode {
 public:
  explicit Union(std::vector<Sdf> children) : children_(std::move(children)) {
    for (const Sdf& c : children_) {
      boxes_.push_back(c.bounds());
      box_.extend(boxes_.back());
    }
  }
  SdfSample eval(const Vector3d& p) const override {
    SdfSample best{std::numeric_limits<double>::infinity(), 0};
    for (size_t i = 0; i < children_.size(); ++i) {
      if (i > 0 && outside_distance(boxes_[i], p) > best.distance) continue;
      const SdfSample v = children_[i](p);
      if (v.distance < best.distance) best = v;
    }
    return best;
  }
  AlignedBox3d bounds() const override { return box_; }

 private:
  std::vector<Sdf> children_;
  std::vector<AlignedBox3d> boxes_;
  AlignedBox3d box_;
};

enum class Op { kIntersect, kSubtract, kSmoothUnion, kSmoothIntersect, kSmoothSubtract };

class Binary final : public SdfNode {
 public:
  Binary(Op op, Sdf a, Sdf b, double k) : op_(op), a_(std::move(a)), b_(std::move(b)), k_(k) {}
  SdfSample eval(const Vector3d& p) const override {
    const SdfSample a = a_(p);
    SdfSample b = b_(p);
    switch (op_) {
      case Op::kIntersect:
        return a.distance >= b.distance ? a : b;
      case Op::kSubtract:
        b.distance = -b.distance;
        return a.distance >= b.distance ? a : b;
      case Op::kSmoothUnion:
        return {sdf::smooth_min(a.distance, b.distance, k_), a.distance <= b.distance ? a.part : b.part};
      case Op::kSmoothIntersect:
        return {sdf::smooth_max(a.distance, b.distance, k_), a.distance >= b.distance ? a.part : b.part};
      case Op::kSmoothSubtract:
        return {sdf::smooth_max(a.distance, -b.distance, k_), a.distance >= -b.distance ? a.part : b.part};
    }
    return a;
  }
  AlignedBox3d bounds() const override {
    switch (op_) {
      case Op::kIntersect:
      case Op::kSmoothIntersect:
        return a_.bounds().intersection(b_.bounds());
      case Op::kSubtract:
      case Op::kSmoothSubtract:
        return a_.bounds();
      case Op::kSmoothUnion:
        return expanded(a_.bounds().merged(b_.bounds()), k_);
    }
    return a_.bounds();
  }

 private:
  Op op_;
  Sdf a_, b_;
  double k_;
};

template <class T, class... Args>
Sdf make(Args&&... args) {
  return Sdf(std::make_shared<const T>(std::forward<Args>(args)...));
}

}  // namespace

Sdf Sdf::translated(const Vector3d& t) const { return make<Rigid>(*this, Eigen::Matrix3d::Identity(), t); }
Sdf Sdf::rotated(const Eigen::Matrix3d& r) const { return make<Rigid>(*this, r, Vector3d::Zero()); }
Sdf Sdf::rotated(double angle, const Vector3d& axis) const {
  return rotated(Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix());
}
Sdf Sdf::scaled(double s) const { return make<Scale>(*this, s); }
Sdf Sdf::inflated(double r) const { return make<Inflate>(*this, r); }
Sdf Sdf::shell(double t) const { return make<Shell>(*this, t); }
Sdf Sdf::with_part(int part) const { return make<Relabel>(*this, part); }
Sdf Sdf::painted(std::function<int(const Vector3d&, int)> paint) const { return make<Paint>(*this, std::move(paint)); }

namespace sdf {

Sdf box(const Vector3d& h, int part) { return make<Box>(h, 0.0, part); }
Sdf rounded_box(const Vector3d& h, double r, int part) {
  return make<Box>(h, std::clamp(r, 0.0, h.minCoeff()), part);
}
Sdf sphere(double r, int part) { return make<Sphere>(r, part); }
Sdf ellipsoid(const Vector3d& r, int part) { return make<Ellipsoid>(r, part); }
Sdf capsule(const Vector3d& a, const Vector3d& b, double r, int part) { return make<Capsule>(a, b, r, part); }
Sdf cylinder(double r, double h, int part) { return make<Cylinder>(r, h, 0.0, part); }
Sdf rounded_cylinder(double r, double h, double e, int part) {
  return make<Cylinder>(r, h, std::clamp(e, 0.0, std::min(r, h)), part);
}
Sdf capped_cone(double h, double r1, double r2, int part) { return make<CappedCone>(h, r1, r2, part); }
Sdf torus(double R, double r, int part) { return make<Torus>(R, r, part); }
Sdf halfspace(const Vector3d& n, double offset, int part) { return make<HalfSpace>(n, offset, part); }

Sdf unite(const Sdf& a, const Sdf& b) { return make<Union>(std::vector<Sdf>{a, b}); }
Sdf unite(const std::vector<Sdf>& parts) { return make<Union>(parts); }
Sdf intersect(const Sdf& a, const Sdf& b) { return make<Binary>(Op::kIntersect, a, b, 0.0); }
Sdf subtract(const Sdf& a, const Sdf& b) { return make<Binary>(Op::kSubtract, a, b, 0.0); }
Sdf smooth_unite(const Sdf& a, const Sdf& b, double k) { return make<Binary>(Op::kSmoothUnion, a, b, k); }
Sdf smooth_intersect(const Sdf& a, const Sdf& b, double k) {
  return make<Binary>(Op::kSmoothIntersect, a, b, k);
}
Sdf smooth_subtract(const Sdf& a, const Sdf& b, double k) {
  return make<Binary>(Op::kSmoothSubtract, a, b, k);
}

// Quadratic polynomial smooth minimum: equals min(a, b) when |a - b| >= k, and is at most k/4 below
// it where the two are within k.
double smooth_min(double a, double b, double k) {
  if (k <= 0) return std::min(a, b);
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k * 0.25;
}
double smooth_max(double a, double b, double k) { return -smooth_min(-a, -b, k); }

}  // namespace sdf
}  // namespace pong::datasets
