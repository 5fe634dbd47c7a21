#include "surface/mesh_sdf_surface.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <cmath>
#include <cstdio>

#include "datasets/core/error.h"
#include "datasets/mesh_check.h"
#include "datasets/object.h"

namespace pong::surface {

MeshSdfSurface::~MeshSdfSurface() = default;

MeshSdfSurface::MeshSdfSurface(const TriangleMesh& mesh, const MeshSdfOptions& o) {
  if (mesh.num_faces() == 0) throw InputError("mesh SDF: the mesh has no triangles");
  datasets::require_watertight(mesh, "mesh SDF");
  exact_ = std::make_unique<datasets::GroundTruthSurface>(mesh);
  faces_ = mesh.num_faces();
  const Eigen::Vector3d lo = mesh.bbox_min(), hi = mesh.bbox_max();
  bounds_ = Eigen::AlignedBox3d(lo, hi);
  const double diag = (hi - lo).norm();
  const double h = o.spacing_m > 0 ? o.spacing_m : diag / 160;
  if (!std::isfinite(h) || !(h > 0)) throw InputError("mesh SDF: spacing must be positive");
  const double margin = o.margin_m > 0 ? o.margin_m : 0.1 * diag + 4 * h;
  constexpr int B = 4;  // block size in cells
  Eigen::Vector3i cells;
  for (int a = 0; a < 3; ++a) {
    cells[a] = int(std::ceil((hi[a] - lo[a] + 2 * margin) / h));
    cells[a] = ((cells[a] + B - 1) / B) * B;
  }
  samples_.dims = cells + Eigen::Vector3i::Ones();
  samples_.spacing = h;
  samples_.origin = 0.5 * (lo + hi) - 0.5 * h * cells.cast<double>();
  if (samples_.num_points() > o.max_points)
    throw ResourceError("mesh SDF: grid of " + std::to_string(samples_.num_points()) + " points exceeds the limit of " +
                        std::to_string(o.max_points) + "; use a coarser spacing");
  samples_.values.assign(samples_.num_points(), 0.0);
  const Eigen::Vector3i nb = cells / B;
  std::atomic<int64_t> evals{0};
  const double block_diag = std::sqrt(3.0) * B * h;
  // Pass 1: exact values at block corners.
  const Eigen::Vector3i nc = nb + Eigen::Vector3i::Ones();
  std::vector<double> corner(int64_t(nc.x()) * nc.y() * nc.z());
  tbb::parallel_for(tbb::blocked_range<int64_t>(0, int64_t(corner.size())), [&](const tbb::blocked_range<int64_t>& r) {
    for (int64_t c = r.begin(); c != r.end(); ++c) {
      const int k = int(c % nc.z()), j = int((c / nc.z()) % nc.y()), i = int(c / (int64_t(nc.y()) * nc.z()));
      corner[c] = exact_->signed_distance(samples_.position(i * B, j * B, k * B));
    }
  });
  evals += int64_t(corner.size());
  auto cidx = [&](int i, int j, int k) { return (int64_t(i) * nc.y() + j) * nc.z() + k; };
  // Pass 2: blocks.
  tbb::parallel_for(tbb::blocked_range<int64_t>(0, int64_t(nb.x()) * nb.y() * nb.z()), [&](const tbb::blocked_range<int64_t>& r) {
    int64_t local = 0;
    for (int64_t b = r.begin(); b != r.end(); ++b) {
      const int bk = int(b % nb.z()), bj = int((b / nb.z()) % nb.y()), bi = int(b / (int64_t(nb.y()) * nb.z()));
      double c[2][2][2];
      double mn = 1e300;
      for (int a = 0; a < 2; ++a)
        for (int e = 0; e < 2; ++e)
          for (int f = 0; f < 2; ++f) {
            c[a][e][f] = corner[cidx(bi + a, bj + e, bk + f)];
            mn = std::min(mn, std::abs(c[a][e][f]));
          }
      const bool far = mn > 1.5 * block_diag;
      // Each block writes the points it owns: [0, B) per axis, plus the last layer at the grid's
      // upper faces, so every point is written by exactly one block (deterministic).
      const int ea = bi == nb.x() - 1 ? B : B - 1, ee = bj == nb.y() - 1 ? B : B - 1, ef = bk == nb.z() - 1 ? B : B - 1;
      for (int a = 0; a <= ea; ++a)
        for (int e = 0; e <= ee; ++e)
          for (int f = 0; f <= ef; ++f) {
            const int i = bi * B + a, j = bj * B + e, k = bk * B + f;
            double v;
            if ((a == 0 || a == B) && (e == 0 || e == B) && (f == 0 || f == B)) {
              v = c[a / B][e / B][f / B];
            } else if (far) {
              const double u = double(a) / B, w = double(e) / B, t = double(f) / B;
              v = 0;
              for (int p = 0; p < 2; ++p)
                for (int q = 0; q < 2; ++q)
                  for (int s = 0; s < 2; ++s)
                    v += c[p][q][s] * (p ? u : 1 - u) * (q ? w : 1 - w) * (s ? t : 1 - t);
            } else {
              v = exact_->signed_distance(samples_.position(i, j, k));
              ++local;
            }
            samples_.values[samples_.index(i, j, k)] = v;
          }
    }
    evals += local;
  });
  exact_evaluations_ = evals.load();
  smoothing_m_ = o.smoothing_m < 0 ? h : o.smoothing_m;
  samples_ = gaussian_smoothed(samples_, smoothing_m_);
  spline_ = BSplineGrid(samples_);
}

void MeshSdfSurface::evaluate(const Eigen::Vector3d& x, double* v, Eigen::Vector3d* g, Eigen::Matrix3d* h) const {
  const Eigen::AlignedBox3d box = samples_.box();
  if (!x.allFinite() || box.contains(x)) return spline_.evaluate(x, v, g, h);
  // Outside the sampled box: s(p) + |x - p| with p the box's closest point. The spline's own linear
  // continuation is not a distance: across an edge or corner of the box its bilinear terms can bring
  // it down to zero far from the object (phantom surface: the grasp stage returned fingertips on it,
  // 0.3-0.6 m off the camera and the tape dispenser). The true distance is >= the box's margin there,
  // and this continuation is > s(p) > 0, continuous, and increases away from the box.
  const Eigen::Vector3d p = x.cwiseMax(box.min()).cwiseMin(box.max());
  const Eigen::Vector3d d = x - p;
  const double r = d.norm();
  const Eigen::Vector3d u = d / r;
  double vp = 0;
  Eigen::Vector3d gp;
  Eigen::Matrix3d hp;
  spline_.evaluate(p, &vp, g || h ? &gp : nullptr, h ? &hp : nullptr);
  // p moves with x only along the axes that are not clamped.
  Eigen::Vector3d free = Eigen::Vector3d::Ones();
  for (int k = 0; k < 3; ++k)
    if (x[k] < box.min()[k] || x[k] > box.max()[k]) free[k] = 0;
  if (v) *v = vp + r;
  if (g) *g = free.cwiseProduct(gp) + u;
  if (h) {
    const Eigen::Matrix3d clamped = (Eigen::Vector3d::Ones() - free).asDiagonal();
    *h = free.asDiagonal() * hp * free.asDiagonal() + (clamped - u * u.transpose()) / r;
  }
}

double MeshSdfSurface::exact_signed_distance(const Eigen::Vector3d& x) const { return exact_->signed_distance(x); }

std::string MeshSdfSurface::description() const {
  char buf[200];
  std::snprintf(buf, sizeof buf, "mesh signed distance (%lld triangles) on a %dx%dx%d grid, spacing %.3g mm, smoothing %.3g mm",
                static_cast<long long>(faces_), samples_.dims.x(), samples_.dims.y(), samples_.dims.z(), 1e3 * samples_.spacing, 1e3 * smoothing_m_);
  return buf;
}

}  // namespace pong::surface
