// A small signed-distance toolkit for building procedural objects by constructive solid geometry.
//
//   using namespace pong::datasets::sdf;
//   Sdf cup = subtract(cylinder(0.04, 0.035, kBody), cylinder(0.037, 0.035, kBody).translated({0, 0, 0.003}));
//   SdfSample s = cup({0.01, 0, 0.02});      // s.distance (m, negative inside), s.part (material id)
//
// Every value is a distance in metres with the project's sign convention (negative inside). Primitives
// are exact Euclidean distances except the ellipsoid (a bound-preserving approximation); CSG results
// are bounds on the true distance (exact outside unions, conservative elsewhere), which is all a
// zero-level-set mesher needs. Each sample also carries the part id of the primitive that defines the
// surface there, used to colour the object's parts differently.
//
// Formulas: I. Quilez, "Distance functions" (iquilezles.org/articles/distfunctions) for the
// primitives and the polynomial smooth minimum ("smooth minimum", iquilezles.org/articles/smin);
// J. C. Hart, "Sphere tracing", The Visual Computer 12, 1996, for the CSG bounds.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <functional>
#include <memory>
#include <vector>

namespace pong::datasets {

struct SdfSample {
  double distance = 0.0;  // metres, negative inside
  int part = 0;           // material / part id of the closest primitive
};

// One node of a CSG tree. Nodes are immutable and shared; build trees with the functions below.
class SdfNode {
 public:
  virtual ~SdfNode() = default;
  virtual SdfSample eval(const Eigen::Vector3d& p) const = 0;
  // A box that contains the whole solid (where distance <= 0).
  virtual Eigen::AlignedBox3d bounds() const = 0;
};

// A value handle on a CSG tree (cheap to copy).
class Sdf {
 public:
  Sdf() = default;
  explicit Sdf(std::shared_ptr<const SdfNode> node) : node_(std::move(node)) {}

  SdfSample operator()(const Eigen::Vector3d& p) const { return node_->eval(p); }
  double distance(const Eigen::Vector3d& p) const { return node_->eval(p).distance; }
  Eigen::AlignedBox3d bounds() const { return node_->bounds(); }
  bool empty() const { return !node_; }
  const std::shared_ptr<const SdfNode>& node() const { return node_; }

  // Rigid motions and uniform scaling of the solid.
  Sdf translated(const Eigen::Vector3d& t) const;
  Sdf rotated(const Eigen::Matrix3d& r) const;  // the solid is rotated by r about the origin
  Sdf rotated(double angle_rad, const Eigen::Vector3d& axis) const;
  Sdf scaled(double s) const;
  // Offsets: d - r (grows the solid by r, rounding its convex edges); |d| - t/2 (a shell of thickness
  // t centred on the surface).
  Sdf inflated(double r) const;
  Sdf shell(double thickness) const;
  // Relabels every sample with one part id.
  Sdf with_part(int part) const;
  // Relabels samples by a function of the point (in this solid's frame) and the current part id,
  // e.g. to paint the faces of a cube in different colours. Distances are unchanged.
  Sdf painted(std::function<int(const Eigen::Vector3d& p, int part)> paint) const;

 private:
  std::shared_ptr<const SdfNode> node_;
};

namespace sdf {

// Primitives, centred at the origin.
Sdf box(const Eigen::Vector3d& half_extents, int part = 0);
// A box with every edge and corner rounded by `radius` (outer size still 2 x half_extents).
Sdf rounded_box(const Eigen::Vector3d& half_extents, double radius, int part = 0);
Sdf sphere(double radius, int part = 0);
Sdf ellipsoid(const Eigen::Vector3d& radii, int part = 0);
Sdf capsule(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius, int part = 0);
// Axis along z, from z = -half_height to +half_height.
Sdf cylinder(double radius, double half_height, int part = 0);
// A cylinder along z with its two circular edges rounded by `edge_radius`.
Sdf rounded_cylinder(double radius, double half_height, double edge_radius, int part = 0);
// Truncated cone along z from z = -half_height (radius r_bottom) to +half_height (radius r_top).
Sdf capped_cone(double half_height, double r_bottom, double r_top, int part = 0);
// Ring around the z axis in the xy plane: major radius R (centre of the tube), tube radius r.
Sdf torus(double major_radius, double minor_radius, int part = 0);
// The half-space n.p <= offset (n normalised internally).
Sdf halfspace(const Eigen::Vector3d& normal, double offset, int part = 0);

// Boolean operations (exact min/max). The part id comes from the operand that defines the value.
Sdf unite(const Sdf& a, const Sdf& b);
Sdf unite(const std::vector<Sdf>& parts);
Sdf intersect(const Sdf& a, const Sdf& b);
Sdf subtract(const Sdf& a, const Sdf& b);  // a minus b; cut faces get b's part id

// Smooth variants with blend radius k (m): fillets of about k where the surfaces meet.
Sdf smooth_unite(const Sdf& a, const Sdf& b, double k);
Sdf smooth_intersect(const Sdf& a, const Sdf& b, double k);
Sdf smooth_subtract(const Sdf& a, const Sdf& b, double k);

// Polynomial smooth minimum and maximum (Quilez), exposed for tests.
double smooth_min(double a, double b, double k);
double smooth_max(double a, double b, double k);

}  // namespace sdf
}  // namespace pong::datasets
