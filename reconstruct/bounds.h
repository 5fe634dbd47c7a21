// The region the grid covers, chosen from the capture:
//   1. the capture's workspace box (pong_workspace_min/max) when it has one, else
//   2. the region every camera sees (carving a box around the point nearest all optical axes by the
//      camera frusta); this is how a real capture in arbitrary units gets its box and scale: every
//      length of the fit (voxel, step, density scale) is derived from this box, not from metres;
//   3. with masks, tightened to the masks' visual hull (plus a margin).
// The visual hull also restricts where density may live during the fit (visual_hull()).
#pragma once

#include <Eigen/Geometry>
#include <string>

#include "reconstruct/data.h"
#include "reconstruct/grid.h"

namespace pong::reconstruct {

struct BoundsOptions {
  bool use_workspace = true;
  bool use_masks = true;
  int carve_cells = 64;          // resolution of the carving grid (longest side)
  double margin_cells = 2;       // margin added around the visual hull, in carving cells
  double frusta_coverage = 0.95; // without masks or workspace: keep what this fraction of cameras sees
};

struct Bounds {
  Eigen::AlignedBox3d box;
  std::string source;  // "workspace", "camera frusta", "+ visual hull"
};

// Throws InputError when no box can be found (cameras whose axes do not converge and no workspace)
// or when some training camera does not see the box (naming the frames).
Bounds choose_bounds(const Dataset& data, const BoundsOptions& options);

// Cells of `grid` whose centre is consistent with every mask: in each view where the centre
// projects into the image, it lies within (projected cell radius + dilate_px) pixels of a mask pixel.
// Views without masks do not carve.
Occupancy visual_hull(const Grid& grid, const std::vector<View>& views, double dilate_px);

// Throws InputError naming the frames whose camera does not see `box` at all.
void check_cameras_see_box(const std::vector<View>& views, const Eigen::AlignedBox3d& box, const std::string& where);

}  // namespace pong::reconstruct
