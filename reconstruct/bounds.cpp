#include "reconstruct/bounds.h"

#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "datasets/core/error.h"

namespace pong::reconstruct {

namespace {

struct Projector {
  Eigen::Matrix3d R;  // world -> OpenCV camera
  Eigen::Vector3d t;
  Eigen::Matrix3d K;
  int w, h;
  explicit Projector(const View& v) : K(v.K), w(v.width), h(v.height) {
    Eigen::Matrix4d flip = Eigen::Vector4d(1, -1, -1, 1).asDiagonal();
    const Eigen::Matrix4d c2w_cv = v.c2w_gl * flip;
    R = c2w_cv.topLeftCorner<3, 3>().transpose();
    t = -R * c2w_cv.block<3, 1>(0, 3);
  }
  // false when behind the camera; (u, v) in pixels, z depth.
  bool project(const Eigen::Vector3d& p, double* u, double* v, double* z) const {
    const Eigen::Vector3d q = R * p + t;
    if (q.z() <= 1e-9) return false;
    *u = K(0, 0) * q.x() / q.z() + K(0, 2);
    *v = K(1, 1) * q.y() / q.z() + K(1, 2);
    *z = q.z();
    return true;
  }
};

Eigen::AlignedBox3d occupied_bbox(const Grid& g, const Occupancy& occ, double margin) {
  if (occ.empty()) return {};
  Eigen::AlignedBox3d b = occ.occupied_box;
  b.min().array() -= margin;
  b.max().array() += margin;
  return b;
}

// Cells seen by at least `coverage` of the cameras (centre in front and inside the image).
Occupancy frusta_cells(const Grid& grid, const std::vector<View>& views, double coverage) {
  std::vector<Projector> proj;
  for (const auto& v : views) proj.emplace_back(v);
  Occupancy occ;
  occ.cell_dims = grid.cells();
  occ.cells.assign(grid.num_cells(), 0);
  const int need = int(std::ceil(coverage * views.size()));
  tbb::parallel_for(0, occ.cell_dims.x(), [&](int i) {
    for (int j = 0; j < occ.cell_dims.y(); ++j)
      for (int k = 0; k < occ.cell_dims.z(); ++k) {
        const Eigen::Vector3d c = grid.point_position(i, j, k) + Eigen::Vector3d::Constant(0.5 * grid.voxel);
        int seen = 0;
        for (const auto& p : proj) {
          double u, v, z;
          seen += p.project(c, &u, &v, &z) && u >= 0 && v >= 0 && u < p.w && v < p.h;
        }
        occ.cells[grid.cell_index(i, j, k)] = seen >= need;
      }
  });
  occ.finish(grid);
  return occ;
}

}  // namespace

Occupancy visual_hull(const Grid& grid, const std::vector<View>& views, double dilate_px) {
  std::vector<Projector> proj;
  std::vector<cv::Mat> dist;  // per view: distance (px) to the nearest mask pixel
  for (const auto& v : views) {
    if (v.mask.empty()) continue;
    proj.emplace_back(v);
    cv::Mat bg(v.height, v.width, CV_8U);
    for (int y = 0; y < v.height; ++y)
      for (int x = 0; x < v.width; ++x) bg.at<uint8_t>(y, x) = v.mask[size_t(y) * v.width + x] > 0 ? 0 : 255;
    cv::Mat d;
    cv::distanceTransform(bg, d, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    dist.push_back(d);
  }
  Occupancy occ;
  occ.cell_dims = grid.cells();
  occ.cells.assign(grid.num_cells(), 1);
  const double half_diag = 0.5 * std::sqrt(3.0) * grid.voxel;
  tbb::parallel_for(0, occ.cell_dims.x(), [&](int i) {
    for (int j = 0; j < occ.cell_dims.y(); ++j)
      for (int k = 0; k < occ.cell_dims.z(); ++k) {
        const Eigen::Vector3d c = grid.point_position(i, j, k) + Eigen::Vector3d::Constant(0.5 * grid.voxel);
        bool keep = true;
        for (size_t vi = 0; vi < proj.size() && keep; ++vi) {
          double u, v, z;
          if (!proj[vi].project(c, &u, &v, &z)) continue;
          const int x = int(std::floor(u)), y = int(std::floor(v));
          if (x < 0 || y < 0 || x >= proj[vi].w || y >= proj[vi].h) continue;
          const double radius = proj[vi].K(0, 0) * half_diag / z + dilate_px;
          keep = dist[vi].at<float>(y, x) <= radius;
        }
        occ.cells[grid.cell_index(i, j, k)] = keep;
      }
  });
  occ.finish(grid);
  return occ;
}

void check_cameras_see_box(const std::vector<View>& views, const Eigen::AlignedBox3d& box, const std::string& where) {
  std::vector<int> blind;
  for (const auto& v : views) {
    const Projector p(v);
    bool sees = false;
    // A box is seen when some sample of it (corners, centre, a 5^3 lattice) projects into the image.
    for (int a = 0; a <= 4 && !sees; ++a)
      for (int b = 0; b <= 4 && !sees; ++b)
        for (int c = 0; c <= 4 && !sees; ++c) {
          const Eigen::Vector3d q = box.min() + box.sizes().cwiseProduct(Eigen::Vector3d(a, b, c) / 4.0);
          double u, vv, z;
          sees = p.project(q, &u, &vv, &z) && u >= 0 && vv >= 0 && u < v.width && vv < v.height;
        }
    if (!sees) blind.push_back(v.frame);
  }
  if (blind.empty()) return;
  std::string list;
  for (size_t i = 0; i < blind.size() && i < 8; ++i) list += (i ? ", " : "") + std::to_string(blind[i]);
  if (blind.size() > 8) list += ", ...";
  char box_text[200];
  std::snprintf(box_text, sizeof box_text, "[%.3g %.3g %.3g]..[%.3g %.3g %.3g]", box.min().x(), box.min().y(),
                box.min().z(), box.max().x(), box.max().y(), box.max().z());
  throw InputError(where + ": frames " + list + ": camera does not see the bounding box " + box_text + " (" +
                   std::to_string(blind.size()) + " of " + std::to_string(views.size()) + " views)");
}

Bounds choose_bounds(const Dataset& data, const BoundsOptions& o) {
  const std::string where = (data.capture_root / "transforms.json").string();
  Bounds b;
  if (o.use_workspace && data.workspace) {
    b.box = *data.workspace;
    b.source = "workspace";
  } else {
    // The point nearest every optical axis (least squares), then what (nearly) all cameras see.
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
    for (const auto& v : data.train) {
      const Eigen::Vector3d d = -v.c2w_gl.block<3, 1>(0, 2).normalized();
      const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - d * d.transpose();
      A += P;
      rhs += P * v.c2w_gl.block<3, 1>(0, 3);
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(A);
    if (es.eigenvalues().minCoeff() < 0.02 * data.train.size())
      throw InputError(where + ": cannot choose a bounding box: the camera axes do not converge on a region "
                               "(forward-facing capture?); give pong_workspace_min/max");
    const Eigen::Vector3d centre = A.ldlt().solve(rhs);
    std::vector<double> dist;
    for (const auto& v : data.train) dist.push_back((v.c2w_gl.block<3, 1>(0, 3) - centre).norm());
    std::nth_element(dist.begin(), dist.begin() + dist.size() / 2, dist.end());
    const double r = dist[dist.size() / 2];
    const Eigen::AlignedBox3d start(centre - Eigen::Vector3d::Constant(r), centre + Eigen::Vector3d::Constant(r));
    const Grid g = Grid::covering(start, o.carve_cells, 1, 0);
    const Occupancy seen = frusta_cells(g, data.train, o.frusta_coverage);
    if (seen.empty())
      throw InputError(where + ": cannot choose a bounding box: no region is seen by " +
                       std::to_string(int(o.frusta_coverage * 100)) + "% of the cameras");
    b.box = occupied_bbox(g, seen, g.voxel);
    b.source = "camera frusta";
  }
  check_cameras_see_box(data.train, b.box, where);
  if (o.use_masks && data.has_masks) {
    const Grid g = Grid::covering(b.box, o.carve_cells, 1, 0);
    const Occupancy hull = visual_hull(g, data.train, 1.0);
    if (hull.empty())
      throw InputError(where + ": the masks' visual hull is empty inside the bounding box (masks do not agree "
                               "with the camera poses, or the box misses the object)");
    Eigen::AlignedBox3d tight = occupied_bbox(g, hull, o.margin_cells * g.voxel);
    b.box = tight.intersection(b.box.isEmpty() ? tight : b.box);
    if (b.box.isEmpty()) b.box = tight;
    b.source += " + visual hull";
  }
  return b;
}

}  // namespace pong::reconstruct
