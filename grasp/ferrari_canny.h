// Ferrari-Canny epsilon metric for the L1 grasp wrench space (sum of unit contact forces <= 1):
//   epsilon = radius of the largest origin-centred ball inside conv{ [u_j; r_i x u_j / rho] },
//   u_j = f_j / |f_j| the unit pyramid edges (FRoGGeR's unit primitive forces), r_i = x_i - p, rho the
// torque scale (PyramidOptions::torque_scale, default 1 = unscaled torques; GraspIt uses the object's
// max radius). Unlike l* and L_fc it depends on the torque origin and scale.
// Computed from the facets of the 6-D convex hull (qhull, "Qt"): epsilon = min over facets of the
// distance from the origin. Not force closure (origin outside or on the hull) gives 0; a hull that is
// not full-dimensional (rank < 6) gives 0 with a reason.
#pragma once

#include <string>

#include "grasp/contact_model.h"

namespace pong::grasp {

struct FerrariCannyResult {
  double epsilon = 0.0;   // >= 0
  bool force_closure = false;
  int num_facets = 0;
  std::string reason;     // empty when epsilon > 0
};

// Validates the inputs (InputError naming the field).
FerrariCannyResult ferrari_canny_l1(const ContactSet& contacts, const PyramidOptions& pyramid);

// On explicit wrenches (6 x n, columns are points), no validation.
FerrariCannyResult ferrari_canny_of_wrenches(const Matrix6Xd& W);

}  // namespace pong::grasp
