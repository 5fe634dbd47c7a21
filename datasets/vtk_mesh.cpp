#include "datasets/vtk_mesh.h"

#include <vtkCellArray.h>
#include <vtkIdList.h>
#include <vtkPoints.h>

namespace pong::datasets {

TriangleMesh from_polydata(vtkPolyData* pd) {
  TriangleMesh m;
  const vtkIdType nv = pd->GetNumberOfPoints();
  m.vertices.resize(nv, 3);
  for (vtkIdType i = 0; i < nv; ++i) {
    double x[3];
    pd->GetPoint(i, x);
    m.vertices.row(i) << x[0], x[1], x[2];
  }
  vtkCellArray* polys = pd->GetPolys();
  m.faces.resize(polys->GetNumberOfCells(), 3);
  auto ids = vtkSmartPointer<vtkIdList>::New();
  Eigen::Index f = 0;
  for (vtkIdType c = 0; c < polys->GetNumberOfCells(); ++c) {
    polys->GetCellAtId(c, ids);
    if (ids->GetNumberOfIds() != 3) continue;
    m.faces.row(f++) << static_cast<int>(ids->GetId(0)), static_cast<int>(ids->GetId(1)),
        static_cast<int>(ids->GetId(2));
  }
  m.faces.conservativeResize(f, 3);
  return m;
}

vtkSmartPointer<vtkPolyData> to_polydata(const TriangleMesh& m) {
  auto points = vtkSmartPointer<vtkPoints>::New();
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(m.num_vertices());
  for (Eigen::Index i = 0; i < m.num_vertices(); ++i) points->SetPoint(i, m.vertices(i, 0), m.vertices(i, 1), m.vertices(i, 2));
  auto polys = vtkSmartPointer<vtkCellArray>::New();
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    const vtkIdType ids[3] = {m.faces(f, 0), m.faces(f, 1), m.faces(f, 2)};
    polys->InsertNextCell(3, ids);
  }
  auto pd = vtkSmartPointer<vtkPolyData>::New();
  pd->SetPoints(points);
  pd->SetPolys(polys);
  return pd;
}

}  // namespace pong::datasets
