// Contact model: point contacts with Coulomb friction, tangent frames, friction pyramids and the
// basis wrenches of the PONG paper (eqs. 5-6).
//
// Conventions (used by every file in grasp/):
//  - SI units. Everything is expressed in the object frame (the frame of the surface function s).
//  - Normals are INWARD (pointing into the object), unit length.
//  - Wrenches are w = [f; tau] with tau = (x - p) x f / torque_scale, p = torque_origin (default the
//    object-frame origin, scale 1). l* and L_fc do not depend on p or the scale (any invertible linear
//    map of wrench space leaves them unchanged); Ferrari-Canny does.
//  - Tangent frame (t1, t2) at each contact: orthonormal and orthogonal to n. For curvature-based
//    uncertainty it is the principal frame (sigma1 along t1, sigma2 along t2). FRoGGeR's default frame:
//    t1 = normalize(z - (n.z) n), z = (1.2, 2.3, 3.4), t2 = n x t1 (so (t1, t2, n) is right-handed).
//  - Generators (eq. 5): g_j = cos(2 pi j/n_s) t1 + sin(2 pi j/n_s) t2, j = 0..n_s-1 (an optional phase,
//    PyramidOptions::generator_phase, rotates them; pi/2 reproduces FRoGGeR's primitive forces).
//    Pyramid edges: f_j = n + mu (g_j x n) (|f_j| = sqrt(1 + mu^2) for unit n).
//  - Basis map (eq. 6): T_j = [I + mu [g_j]x ; [x]x (I + mu [g_j]x)], so w_j = T_j n. Random wrenches reuse
//    the MEAN generators, so w_j(n) = T_j n is linear in the random normal n.
//  - The wrench matrix W (6 x n_f n_s) is finger-major: finger i, edge j -> column i*n_s + j.
//  - Search directions (Sec. III-C, OPEN): d_k = cos(2 pi k/K) t1 + sin(2 pi k/K) t2, k = 0..K-1.
//
// Gradients are returned as partial derivatives with respect to the raw vectors x_i, n_i, t1_i, t2_i
// (treated as independent 3-vectors, no renormalisation) and sigma_i, ready for the chain rule to the
// robot configuration.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <string>

namespace pong::grasp {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6Xd = Eigen::Matrix<double, 6, Eigen::Dynamic>;

// The mean grasp: n_f contacts, each a column of the matrices below.
struct ContactSet {
  Eigen::Matrix3Xd points;   // x_i, metres, object frame
  Eigen::Matrix3Xd normals;  // nbar_i, inward, unit
  Eigen::Matrix3Xd t1;       // tangent frame, first axis (sigma1 direction)
  Eigen::Matrix3Xd t2;       // tangent frame, second axis (sigma2 direction)

  int size() const { return static_cast<int>(points.cols()); }
  // Throws pong::InputError naming the field ("normals[2]: not unit length (|n| = 0.5)") when: fewer
  // than 2 contacts, mismatched column counts, NaN/inf entries, normals or frame axes not unit within
  // `unit_tolerance`, or frame axes not orthogonal to n / each other within `unit_tolerance`.
  void check(double unit_tolerance = 1e-6) const;
};

// Builds a ContactSet with FRoGGeR's tangent frames (see above). Normals must be non-zero (they are
// used as given, not normalised, so check() still catches non-unit input).
ContactSet make_contacts(const Eigen::Matrix3Xd& points, const Eigen::Matrix3Xd& normals);

// FRoGGeR's frame for a unit normal n: t1 = normalize(z - (n.z) n), z = (1.2, 2.3, 3.4), t2 = n x t1.
// When n is (anti)parallel to z (within 1e-6), z = (3.4, -1.2, 2.3) is used instead.
void frogger_frame(const Eigen::Vector3d& n, Eigen::Vector3d& t1, Eigen::Vector3d& t2);

// Friction pyramid and wrench options shared by all metrics.
struct PyramidOptions {
  double mu = 0.7;   // Coulomb friction coefficient (FRoGGeR main value; its IROS paper used 0.5)
  int n_s = 4;       // pyramid sides (basis forces per contact), >= 3
  Eigen::Vector3d torque_origin = Eigen::Vector3d::Zero();  // p: torques about p (object frame)
  double torque_scale = 1.0;  // torques divided by this length (m); Ferrari-Canny only is affected
  double unit_tolerance = 1e-6;  // accepted deviation of |n|, |t1|, |t2| from 1 and of dot products from 0
  // Angle offset of the generators (rad): g_j = cos(2 pi j/n_s + phase) t1 + sin(2 pi j/n_s + phase) t2.
  // 0 is the convention above (the paper's eq. 5). pi/2 gives FRoGGeR's primitive forces
  // [mu cos(2 pi j/n_s), mu sin(2 pi j/n_s), 1] in the frame (t1, t2, n) (f_j = n + mu (cos t1 + sin t2)),
  // which is how pong-math.md's Case C min-weight / Ferrari-Canny table was computed. The two give the
  // same edge set (so the same l*, Ferrari-Canny and L_fc) whenever n_s is a multiple of 4.
  double generator_phase = 0.0;

  // Throws pong::InputError naming the field: mu <= 0 or not finite, n_s < 3 or > 64,
  // torque_scale <= 0, non-finite torque_origin, unit_tolerance outside (0, 0.1).
  void check() const;
};

// cos(2 pi j/n) t1 + sin(2 pi j/n) t2: the search directions d_k (n = K).
inline Eigen::Vector3d frame_direction(const Eigen::Vector3d& t1, const Eigen::Vector3d& t2, int j, int n);

// Angle of generator j: 2 pi j / n_s + generator_phase.
inline double generator_angle(int j, const PyramidOptions& o) {
  return 2.0 * 3.14159265358979323846 * j / o.n_s + o.generator_phase;
}
inline Eigen::Vector3d generator(const Eigen::Vector3d& t1, const Eigen::Vector3d& t2, int j, const PyramidOptions& o) {
  const double a = generator_angle(j, o);
  return std::cos(a) * t1 + std::sin(a) * t2;
}

// cos and sin of every generator angle (generator_angle(j, o), j < n_s), computed once per call instead of
// once per (finger, edge): the same values as generator(). Throws InputError unless 1 <= n_s <= 64.
struct GeneratorTrig {
  std::array<double, 64> c{}, s{};
  explicit GeneratorTrig(const PyramidOptions& o);
};

// Effective torque arm (x - p) / torque_scale used in the torque rows.
inline Eigen::Vector3d torque_arm(const Eigen::Vector3d& x, const PyramidOptions& o) {
  return (x - o.torque_origin) / o.torque_scale;
}

// T_j of eq. 6 for arm r = torque_arm(x) and generator g: a 6 x 3 matrix, w_j = T_j n.
Eigen::Matrix<double, 6, 3> basis_map(const Eigen::Vector3d& r, const Eigen::Vector3d& g, double mu);

// The mean wrench matrix W (6 x n_f n_s, finger-major). No validation (call check() first).
Matrix6Xd wrench_matrix(const ContactSet& c, const PyramidOptions& o);
void wrench_matrix(const ContactSet& c, const PyramidOptions& o, Matrix6Xd& W);  // reuses W's storage

// Like wrench_matrix but with unit forces f_j / |f_j| (Ferrari-Canny's primitive forces).
Matrix6Xd unit_wrench_matrix(const ContactSet& c, const PyramidOptions& o);

// Structural affine dependencies among basis wrenches. The n_s wrenches of one finger are
// w_j = C + cos(phi_j) A + sin(phi_j) B (C = [n; r x n], A, B from t1 x n, t2 x n), so they lie on a 2-D
// affine plane and any s >= 3 of them satisfy s - 3 affine dependencies that every perturbation of
// (x, n, t1, t2) preserves. Optimal LP weights that differ only along these dependencies give the same
// gradient. Returns sum over fingers of max(0, s_i - 3) for the given column set (columns finger-major).
int structural_dependencies(const int* columns, int count, int n_s);

// Partial derivatives of a scalar metric, one column per finger (same layout as ContactSet).
struct ContactGradient {
  Eigen::Matrix3Xd x;      // dM/dx_i
  Eigen::Matrix3Xd n;      // dM/dn_i
  Eigen::Matrix3Xd t1;     // dM/dt1_i
  Eigen::Matrix3Xd t2;     // dM/dt2_i
  Eigen::Matrix2Xd sigma;  // dM/dsigma1_i, dM/dsigma2_i (zero for metrics without uncertainty)

  void resize_zero(int n_f);
};

// Chain rule through W: given G = dM/dW (6 x n_f n_s, same layout as W), adds dM/dx, dM/dn, dM/dt1,
// dM/dt2 to `out` (which must be sized). Uses w_j = [f_j; r x f_j], f_j = n + mu (g_j x n).
void accumulate_wrench_gradient(const ContactSet& c, const PyramidOptions& o, const Matrix6Xd& G,
                                ContactGradient& out);
// The same for finger i only (columns i n_s .. i n_s + n_s - 1 of G), with the generators' trig table.
void accumulate_finger_wrench_gradient(const ContactSet& c, const PyramidOptions& o, const GeneratorTrig& trig,
                                       const Matrix6Xd& G, int i, ContactGradient& out);
// The same for one column of W (finger column / n_s, edge column % n_s) with dM/dw = gw: for a G
// that is zero outside a few columns (the support of one LP solution), cheaper than whole fingers.
void accumulate_column_wrench_gradient(const ContactSet& c, const PyramidOptions& o, const GeneratorTrig& trig,
                                       int column, const Vector6d& gw, ContactGradient& out);

// ---- inline definitions ----
inline Eigen::Vector3d frame_direction(const Eigen::Vector3d& t1, const Eigen::Vector3d& t2, int j, int n) {
  const double a = 2.0 * 3.14159265358979323846 * j / n;
  return std::cos(a) * t1 + std::sin(a) * t2;
}

}  // namespace pong::grasp
