// Filling what no camera saw (issue 5; README Surface, "Session 15").
//
// A radiance field is constrained only where rays go: in front of the first surface along each
// camera ray (where they pass through empty space) and at it. Behind it, in every view, the fit's
// density is whatever its prior left there. When that is below the level, the mesh follows an inner
// sheet: measured on the sphere's fit with the depth spread term at W >= 10 (reconstruct/fit.h), the
// inside came out hollow and open at the unseen bottom cap, a few mm above the table, so neither the
// enclosed-void filling nor the cavity filling closed by the table caught it (enclosed_voids.h).
//
// Space carving by the views' own first hits: for each view, the distance to the first point where
// the field exceeds the level along each pixel's ray (a depth map of the surface as it will be
// meshed). A grid point is seen empty when, in some view whose image it lies in, it is nearer than
// that first hit (minus a margin) at its pixel or at one of the pixel's neighbours (the largest of the
// 2 x 2 around its projection, so a point beside an occluding edge counts as seen). Empty points that
// lie in at least one view's image and are seen empty in none are what no camera can have seen: they
// take the solid's median value (as enclosed_voids.h fills), so they join the solid. Points outside
// every view's image are left alone. The margin (in grid spacings) keeps the empty points right in
// front of a visible surface as they are, whatever the depth map's resolution. The space under the
// object is unseen too, down to the grid's bottom: the extraction runs the fill only with a support
// plane, whose cut then removes what it filled below the table (extract.h).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "capture/camera.h"
#include "datasets/core/json_io.h"
#include "surface/bspline_grid.h"

namespace pong::surface {

// A pinhole view in metres (undistorted frames of a capture).
struct ViewCamera {
  int width = 0, height = 0;  // pixels
  double fx = 0, fy = 0, cx = 0, cy = 0;
  Eigen::Matrix4d c2w_cv = Eigen::Matrix4d::Identity();  // OpenCV camera axes to world, metres (capture/camera.h)
};

// A view's world-to-camera rotation and eye, taken once per view for projecting many points.
struct ViewFrame {
  Eigen::Matrix3d world_to_camera = Eigen::Matrix3d::Identity();
  Eigen::Vector3d eye = Eigen::Vector3d::Zero();
};
ViewFrame frame_of(const ViewCamera& view);

// Pinhole projection of the world point x: pixel coordinates (u, w) (top-left origin: pixel (i, j)
// spans [i, i + 1) x [j, j + 1), its centre at + 0.5) and depth z along the optical axis (m). False
// when x is not in front of the camera or falls outside the image (tested in floating point, so a
// far-off or non-finite point never overflows an integer pixel index).
bool project(const ViewCamera& view, const ViewFrame& frame, const Eigen::Vector3d& x, double* u, double* w, double* z);

// InputError "<what>: view <index>: needs a positive image size and focal lengths and a finite pose".
void check_view(const ViewCamera& view, size_t index, const std::string& what);

// The capture's undistorted frames as ViewCameras (metres_per_unit applied); distorted frames are
// skipped (the rays here are pinhole rays).
std::vector<ViewCamera> capture_views(const capture::Capture& capture);
// Recorded in surface.json so that load_surface rebuilds the same field without the capture.
Json views_to_json(const std::vector<ViewCamera>& views);
std::vector<ViewCamera> views_from_json(const JsonReader& array);  // InputError naming the field

struct UnseenFillOptions {
  bool enabled = true;
  int depth_stride = 2;       // depth map at every depth_stride-th pixel (each way) at least; >= 1
  int max_depth_samples = 16384;  // per view: the stride grows until the map has at most this many (a
                                  // large image costs no more than a 181 x 181 one); >= 1
  double margin_voxels = 0.0; // a point must be this much nearer than the first hit to be seen; >= 0
};
// The stride of a view's depth map: depth_stride, or more for an image of more than
// max_depth_samples blocks.
int depth_stride_of(const ViewCamera& view, const UnseenFillOptions& options);

struct UnseenFill {
  UnseenFillOptions options;
  int views = 0;
  int64_t empty_points = 0;    // {field <= level} before
  int64_t unseen_points = 0;   // of those, in some view's image and seen empty in none
  int64_t filled_points = 0;   // = unseen_points, unless nothing is solid (then 0)
  double fill_value = 0;
  double seconds = 0;
  Json to_json() const;
};

// Fills `field` (larger = more solid, surface at `level`) in place. InputError for bad options or
// grid (check_scalar_grid), a view with no pixels or non-positive focal lengths, a non-finite level;
// no views: nothing is filled. Deterministic: the same inputs give the same field, whatever the
// thread count.
UnseenFill fill_unseen_space(ScalarGrid& field, double level, const std::vector<ViewCamera>& views,
                             const UnseenFillOptions& options = {});

}  // namespace pong::surface
