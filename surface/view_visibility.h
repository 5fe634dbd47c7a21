// Which parts of a reference surface a capture's views see (issue 5: the accuracy figures split into
// the surface the images constrain and the surface no view looks at: the underside of a camera body
// between its feet, the far side of a groove, the inside of a handle seen edge-on).
//
// A point p with outward normal n is seen by a view when it lies in front of the camera, faces it
// (n . (eye - p) > 0), projects inside the image, and nothing nearer hides it: its depth along the
// optical axis is within the tolerance of the reference mesh's own first-hit depth at the pixel its
// projection falls in, or that pixel's ray misses the mesh (p is on the silhouette's rim). The depth
// maps come from capture::Renderer (Embree). With a table (the capture's, when it records one), taken
// as an opaque plane: a view whose eye is not above it sees nothing, and nothing below it is seen
// (from above, the table hides nothing that is above it).
//   tolerance = tolerance_m + slack_pixels * z / f   (z: p's depth, f: the smaller focal length)
// The slack: the depth at the pixel centre differs from p's by up to the offset between p's
// projection and that centre (half a pixel along an image axis, sqrt(2)/2 along the diagonal) times
// the footprint z / f and the tangent of the incidence angle; 2 footprints accept faces seen up to 76
// degrees off their normal (70.5 along the diagonal). It grows with coarse images: 200 px at
// f = 317 px and 0.33 m give 2.1 mm of slack, a 48 px test capture about 9 mm. The fixed part is a
// choice, not derived: it keeps a point within 1 mm behind the visible surface counted as seen when
// the footprint is small (fine images), about the accuracy the surface targets ask for.
// The facing test keeps the depth tolerance from letting a view see a strip of a face turned away
// from it (a bottom face next to a side it sees).
// Positions in metres, in the frame of the views (a synthetic capture's world frame is the object's).
// Deterministic; built once (one depth map per view), then queried from any number of threads.
#pragma once

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "capture/image.h"
#include "datasets/core/mesh.h"
#include "surface/unseen_space.h"

namespace pong::surface {

struct VisibilityOptions {
  double tolerance_m = 1e-3;  // fixed part of the depth tolerance, >= 0 (`surface compare --seen-tolerance`)
  double slack_pixels = 2;    // pixel footprints added to it, >= 0
  int min_views = 1;          // `seen` needs at least this many views, >= 1 (`--seen-views`)
  double table_z_m = NAN;     // an opaque table plane at this height (NaN: none)
  void validate() const;      // InputError naming the field (and its flag)
};

class ViewVisibility {
 public:
  // Renders the reference mesh's depth from every view. InputError for no views, a view that cannot
  // project (named by index), more min_views than views, an empty mesh or bad options.
  ViewVisibility(const TriangleMesh& reference, std::vector<ViewCamera> views, const VisibilityOptions& options = {});

  // How many views see the point p of outward unit normal n.
  int views_seeing(const Eigen::Vector3d& p, const Eigen::Vector3d& n) const;
  bool seen(const Eigen::Vector3d& p, const Eigen::Vector3d& n) const { return views_seeing(p, n) >= options_.min_views; }
  // `seen` as a predicate for MeshCompareOptions::seen; it refers to this object, which must outlive it.
  std::function<bool(const Eigen::Vector3d&, const Eigen::Vector3d&)> seen_test() const;
  int views() const { return static_cast<int>(views_.size()); }
  const VisibilityOptions& options() const { return options_; }

 private:
  std::vector<ViewCamera> views_;
  std::vector<ViewFrame> frames_;
  std::vector<char> above_table_;  // per view: no table, or the eye above it
  std::vector<capture::ImageF> depth_;  // per view, metres along the optical axis, 0 = no hit (empty: under the table)
  VisibilityOptions options_;
};

// The visibility of `reference` from the undistorted frames of the capture folder (its
// transforms.json, metres_per_unit applied), with the table its synthetic.json records, if any.
// InputError naming the folder when it has no such frame.
ViewVisibility capture_visibility(const TriangleMesh& reference, const std::string& capture_dir,
                                  VisibilityOptions options = {});

}  // namespace pong::surface
