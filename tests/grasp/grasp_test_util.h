// Shared fixtures for the grasp tests: the reference grasps of pong-math.md and random grasps.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "grasp/contact_model.h"
#include "grasp/min_weight.h"

namespace pong::grasp::testing {

// Case C: cube, off-centre contacts (generic), FRoGGeR frames.
inline ContactSet case_c() {
  Eigen::Matrix3Xd x(3, 4), n(3, 4);
  x << 0.03, -0.03, 0.008, -0.01,  //
      0.01, -0.005, 0.03, -0.03,   //
      0.005, 0.01, -0.01, 0.0;
  n << -1, 1, 0, 0,  //
      0, 0, -1, 1,   //
      0, 0, 0, 0;
  return make_contacts(x, n);
}

// Case A: sphere r = 0.05, contacts at r (+-1,+-1,+-1)/sqrt 3 (tetrahedron), inward normals.
inline ContactSet case_a() {
  Eigen::Matrix3Xd d(3, 4);
  d << 1, 1, -1, -1,  //
      1, -1, 1, -1,   //
      1, -1, -1, 1;
  d /= std::sqrt(3.0);
  return make_contacts(0.05 * d, -d);
}

// Case B: cube half-side 0.03, contacts at the centres of the +-x, +-y faces.
inline ContactSet case_b() {
  Eigen::Matrix3Xd x(3, 4), n(3, 4);
  x << 0.03, -0.03, 0, 0,  //
      0, 0, 0.03, -0.03,   //
      0, 0, 0, 0;
  n = -x / 0.03;
  return make_contacts(x, n);
}

inline Eigen::Vector3d random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> N(0.0, 1.0);
  Eigen::Vector3d v(N(rng), N(rng), N(rng));
  return v.normalized();
}

// A random grasp: n_f contacts on a sphere-like object of radius 2-6 cm (random centre offset), inward
// normals tilted by up to ~25 degrees, tangent frames rotated by a random angle about n.
inline ContactSet random_grasp(std::mt19937_64& rng, int nf) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const double R = 0.02 + 0.04 * U(rng);
  const Eigen::Vector3d centre = 0.02 * Eigen::Vector3d(U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5);
  Eigen::Matrix3Xd x(3, nf), n(3, nf), t1(3, nf), t2(3, nf);
  for (int i = 0; i < nf; ++i) {
    const Eigen::Vector3d d = random_unit(rng);
    x.col(i) = centre + R * d;
    Eigen::Vector3d nn = (-d + 0.45 * U(rng) * random_unit(rng)).normalized();
    n.col(i) = nn;
    Eigen::Vector3d a, b;
    frogger_frame(nn, a, b);
    const double beta = 6.283185307179586 * U(rng);
    t1.col(i) = std::cos(beta) * a + std::sin(beta) * b;
    t2.col(i) = nn.cross(Eigen::Vector3d(t1.col(i)));
  }
  ContactSet c;
  c.points = x;
  c.normals = n;
  c.t1 = t1;
  c.t2 = t2;
  return c;
}

// A random force-closure grasp with lbar* >= min_lbar.
inline ContactSet random_fc_grasp(std::mt19937_64& rng, int nf, const PyramidOptions& p, double min_lbar = 0.05) {
  for (;;) {
    ContactSet c = random_grasp(rng, nf);
    const MinWeightResult r = min_weight(c, p);
    if (r.force_closure && r.lbar_star >= min_lbar) return c;
  }
}

}  // namespace pong::grasp::testing
