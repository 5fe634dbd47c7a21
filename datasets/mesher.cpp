#include "datasets/mesher.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <vtkCellArray.h>
#include <vtkFlyingEdges3D.h>
#include <vtkFloatArray.h>
#include <vtkIdList.h>
#include <vtkImageData.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkQuadricDecimation.h>
#include <vtkSmartPointer.h>

#include <algorithm>
#include <atomic>
#include <vector>
#include <chrono>
#include <cmath>
#include <string>

#include "datasets/core/error.h"
#include "datasets/mesh_check.h"
#include "datasets/vtk_mesh.h"

namespace pong::datasets {
namespace {

constexpr int kBlock = 8;
constexpr int kPad = 3;  // grid cells of margin around the solid's bounds

}  // namespace

Eigen::AlignedBox3d tight_bounds(const Sdf& sdf, int probes) {
  const Eigen::AlignedBox3d loose = sdf.bounds();
  if (loose.isEmpty()) throw NumericalError("mesh_sdf: the solid is empty (empty bounds)");
  const Eigen::Vector3d extent = loose.max() - loose.min();
  if (extent.maxCoeff() > 100.0) throw NumericalError("mesh_sdf: the solid is unbounded (intersect half-spaces with a bounded solid)");
  const double s = extent.maxCoeff() / std::max(probes, 8);
  Eigen::Vector3i n;
  for (int k = 0; k < 3; ++k) n[k] = static_cast<int>(std::ceil(extent[k] / s)) + 1;
  const double near = 0.5 * std::sqrt(3.0) * s;
  // Per z-slice boxes, merged in order (deterministic).
  std::vector<Eigen::AlignedBox3d> slices(n.z());
  tbb::parallel_for(0, n.z(), [&](int z) {
    for (int y = 0; y < n.y(); ++y)
      for (int x = 0; x < n.x(); ++x) {
        const Eigen::Vector3d p = loose.min() + s * Eigen::Vector3d(x, y, z);
        if (sdf.distance(p) <= near) slices[z].extend(p);
      }
  });
  Eigen::AlignedBox3d b;
  for (const auto& sb : slices)
    if (!sb.isEmpty()) b.extend(sb);
  if (b.isEmpty()) throw NumericalError("mesh_sdf: the solid is empty (no sample inside it)");
  b.min().array() -= s;
  b.max().array() += s;
  return b.intersection(loose);
}

TriangleMesh mesh_sdf(const Sdf& sdf, double h, MeshingStats* stats) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!(h > 0) || !std::isfinite(h)) throw InputError("mesh_sdf: voxel size must be positive");
  const Eigen::AlignedBox3d b = tight_bounds(sdf);
  const Eigen::Vector3d origin = b.min().array() - kPad * h;
  Eigen::Vector3i dims;
  for (int k = 0; k < 3; ++k) dims[k] = static_cast<int>(std::ceil((b.max()[k] - b.min()[k]) / h)) + 2 * kPad + 1;
  const double total = double(dims[0]) * dims[1] * dims[2];
  if (total > 1.5e8)
    throw ResourceError("mesh_sdf: grid of " + std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" +
                        std::to_string(dims[2]) + " samples is too large (limit 150 M); use a coarser resolution");

  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetDimensions(dims[0], dims[1], dims[2]);
  image->SetOrigin(origin.x(), origin.y(), origin.z());
  image->SetSpacing(h, h, h);
  auto values = vtkSmartPointer<vtkFloatArray>::New();
  values->SetName("sdf");
  values->SetNumberOfTuples(static_cast<vtkIdType>(total));
  float* v = values->GetPointer(0);

  const Eigen::Vector3i nb = (dims.array() + kBlock - 1) / kBlock;
  const double half_diag = 0.5 * std::sqrt(3.0) * kBlock * h;
  // Values closer to zero than this are pushed away from it so that no vertex lands exactly on a
  // grid point (which would make zero-area triangles).
  const float tiny = static_cast<float>(1e-3 * h);
  std::atomic<int64_t> evaluations{0};
  tbb::parallel_for(tbb::blocked_range<int>(0, nb[0] * nb[1] * nb[2]), [&](const tbb::blocked_range<int>& r) {
    int64_t evals = 0;
    for (int blk = r.begin(); blk != r.end(); ++blk) {
      const int bx = blk % nb[0], by = (blk / nb[0]) % nb[1], bz = blk / (nb[0] * nb[1]);
      const int x0 = bx * kBlock, y0 = by * kBlock, z0 = bz * kBlock;
      const int x1 = std::min(x0 + kBlock, dims[0]), y1 = std::min(y0 + kBlock, dims[1]), z1 = std::min(z0 + kBlock, dims[2]);
      const Eigen::Vector3d centre = origin + h * Eigen::Vector3d(0.5 * (x0 + x1 - 1), 0.5 * (y0 + y1 - 1), 0.5 * (z0 + z1 - 1));
      const double dc = sdf.distance(centre);
      ++evals;
      const bool far = std::abs(dc) > 2.0 * half_diag;
      for (int z = z0; z < z1; ++z)
        for (int y = y0; y < y1; ++y)
          for (int x = x0; x < x1; ++x) {
            double d = dc;
            if (!far) {
              d = sdf.distance(origin + h * Eigen::Vector3d(x, y, z));
              ++evals;
            }
            float f = static_cast<float>(d);
            if (std::abs(f) < tiny) f = f < 0 ? -tiny : tiny;
            v[(static_cast<int64_t>(z) * dims[1] + y) * dims[0] + x] = f;
          }
    }
    evaluations += evals;
  });
  image->GetPointData()->SetScalars(values);

  auto fe = vtkSmartPointer<vtkFlyingEdges3D>::New();
  fe->SetInputData(image);
  fe->SetValue(0, 0.0);
  fe->ComputeNormalsOff();
  fe->ComputeGradientsOff();
  fe->ComputeScalarsOff();
  fe->InterpolateAttributesOff();
  fe->Update();
  TriangleMesh mesh = from_polydata(fe->GetOutput());
  if (mesh.num_faces() == 0) throw NumericalError("mesh_sdf: the zero level set is empty (voxel too coarse?)");
  if (signed_volume(mesh) < 0) mesh.faces.col(1).swap(mesh.faces.col(2));

  if (stats) {
    stats->dims = dims;
    stats->voxel_size_m = h;
    stats->evaluations = evaluations.load();
    stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  return mesh;
}

TriangleMesh decimate_mesh(const TriangleMesh& mesh, int64_t target_faces) {
  if (target_faces <= 0 || target_faces >= mesh.num_faces()) {
    TriangleMesh m;
    m.vertices = mesh.vertices;
    m.faces = mesh.faces;
    return m;
  }
  auto pd = to_polydata(mesh);
  auto dec = vtkSmartPointer<vtkQuadricDecimation>::New();
  dec->SetInputData(pd);
  dec->SetTargetReduction(1.0 - double(target_faces) / double(mesh.num_faces()));
  dec->VolumePreservationOn();
  dec->AttributeErrorMetricOff();
  dec->Update();
  TriangleMesh out = from_polydata(dec->GetOutput());
  // Drop points no face uses (decimation leaves them in place).
  std::vector<int> remap(out.num_vertices(), -1);
  int n = 0;
  for (Eigen::Index f = 0; f < out.num_faces(); ++f)
    for (int k = 0; k < 3; ++k)
      if (remap[out.faces(f, k)] < 0) remap[out.faces(f, k)] = n++;
  TriangleMesh compact;
  compact.vertices.resize(n, 3);
  for (Eigen::Index i = 0; i < out.num_vertices(); ++i)
    if (remap[i] >= 0) compact.vertices.row(remap[i]) = out.vertices.row(i);
  compact.faces.resize(out.num_faces(), 3);
  for (Eigen::Index f = 0; f < out.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) compact.faces(f, k) = remap[out.faces(f, k)];
  return compact;
}

}  // namespace pong::datasets
