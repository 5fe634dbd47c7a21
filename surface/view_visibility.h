// Which parts of a reference surface a capture's views see (issue 5: the accuracy figures split into
// the surface the images constrain and the surface no view looks at: the underside of a camera body
// between its feet, the far side of a groove, the inside of a handle seen edge-on).
//
// A point p with outward normal n is seen by a view when it lies in front of the camera, faces it
// (n . (eye - p) > 0), projects inside the image, and nothing nearer hides it: its depth along the
// optical axis is within the tolerance of the reference mesh's own first-hit depth at the pixel its
// projection falls in, or that pixel's ray misses the mesh (p is on the silhouette's rim). The depth
// maps come from capture::Renderer (Embree), without the table: a capture's views look down at the
// object from above the table, so the table hides nothing above it from them.
//   tolerance = tolerance_m + slack_pixels * z / f   (z: p's depth, f: the smaller focal length)
// The pixel centre's depth differs from p's by up to half a pixel's footprint (z / f) times the tangent
// of the incidence angle; 2 footprints accept faces seen up to 76 degrees off their normal, and the
// fixed part covers the renderer's float depths. The facing test keeps the depth tolerance from
// letting a view see a strip of a face turned away from it (a bottom face next to a side it sees).
// Positions in metres, in the frame of the views (a synthetic capture's world frame is the object's).
// Deterministic; built once (one depth map per view), then queried from any number of threads.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "capture/image.h"
#include "datasets/core/mesh.h"
#include "surface/unseen_space.h"

namespace pong::surface {

struct VisibilityOptions {
  double tolerance_m = 1e-3;  // fixed part of the depth tolerance, >= 0
  double slack_pixels = 2;    // pixel footprints added to it, >= 0
  int min_views = 1;          // `seen` needs at least this many views, >= 1
  void validate() const;      // InputError naming the field
};

class ViewVisibility {
 public:
  // Renders the reference mesh's depth from every view. InputError for no views, an empty mesh or bad
  // options.
  ViewVisibility(const TriangleMesh& reference, std::vector<ViewCamera> views, const VisibilityOptions& options = {});

  // How many views see the point p of outward unit normal n.
  int views_seeing(const Eigen::Vector3d& p, const Eigen::Vector3d& n) const;
  bool seen(const Eigen::Vector3d& p, const Eigen::Vector3d& n) const { return views_seeing(p, n) >= options_.min_views; }
  int views() const { return static_cast<int>(views_.size()); }
  const VisibilityOptions& options() const { return options_; }

 private:
  std::vector<ViewCamera> views_;
  std::vector<capture::ImageF> depth_;  // per view, metres along the optical axis, 0 = no hit
  VisibilityOptions options_;
};

// The visibility of `reference` from the undistorted frames of the capture folder (its
// transforms.json, metres_per_unit applied). InputError naming the folder when it has no such frame.
ViewVisibility capture_visibility(const TriangleMesh& reference, const std::string& capture_dir,
                                  const VisibilityOptions& options = {});

}  // namespace pong::surface
