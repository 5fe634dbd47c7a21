// TriangleMesh <-> vtkPolyData, for the .cpp files that hand meshes to VTK filters (flying edges,
// decimation, windowed-sinc smoothing). Include it only from .cpp files: VTK stays out of the
// public headers of the stages.
#pragma once

#include <vtkPolyData.h>
#include <vtkSmartPointer.h>

#include "datasets/core/mesh.h"

namespace pong::datasets {

// Points in double precision, one triangle cell per face, in the mesh's order.
vtkSmartPointer<vtkPolyData> to_polydata(const TriangleMesh& m);

// The points and the triangle cells (other cells are skipped).
TriangleMesh from_polydata(vtkPolyData* pd);

}  // namespace pong::datasets
