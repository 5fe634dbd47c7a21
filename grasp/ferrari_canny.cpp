#include "grasp/ferrari_canny.h"

#include <cstdio>
#include <limits>
#include <vector>

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

namespace pong::grasp {

FerrariCannyResult ferrari_canny_of_wrenches(const Matrix6Xd& W) {
  FerrariCannyResult out;
  const int n = static_cast<int>(W.cols());
  if (n < 7) {
    out.reason = "fewer than 7 wrenches: hull not full-dimensional";
    return out;
  }
  std::vector<coordT> pts(static_cast<size_t>(6) * n);
  for (int c = 0; c < n; ++c)
    for (int r = 0; r < 6; ++r) pts[static_cast<size_t>(c) * 6 + r] = W(r, c);
  // qhull prints diagnostics to errfile; send them to /dev/null, we report our own reason.
  FILE* devnull = std::fopen("/dev/null", "w");
  qhT qh_qh;
  qhT* qh = &qh_qh;
  qh_zero(qh, devnull);
  char cmd[] = "qhull Qt";
  const int exitcode = qh_new_qhull(qh, 6, n, pts.data(), False, cmd, nullptr, devnull);
  if (exitcode != 0) {
    out.reason = "qhull failed (exit code " + std::to_string(exitcode) +
                 "): the wrenches are not full-dimensional (rank < 6) or are degenerate";
  } else {
    double eps = std::numeric_limits<double>::infinity();
    facetT* facet;
    int count = 0;
    FORALLfacets {
      // Hyperplane normal . w + offset = 0 with inside points at normal . w + offset < 0, so the
      // origin's signed distance is offset (negative inside).
      eps = std::min(eps, -facet->offset);
      ++count;
    }
    out.num_facets = count;
    if (count == 0) {
      out.reason = "qhull returned no facets";
    } else if (eps > 0.0) {
      out.epsilon = eps;
      out.force_closure = true;
    } else {
      out.reason = "not force closure: the origin is not inside the wrench hull";
    }
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong = 0, totlong = 0;
  qh_memfreeshort(qh, &curlong, &totlong);
  if (devnull) std::fclose(devnull);
  return out;
}

FerrariCannyResult ferrari_canny_l1(const ContactSet& contacts, const PyramidOptions& pyramid) {
  pyramid.check();
  contacts.check(pyramid.unit_tolerance);
  return ferrari_canny_of_wrenches(unit_wrench_matrix(contacts, pyramid));
}

}  // namespace pong::grasp
