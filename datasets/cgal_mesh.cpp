#include "datasets/cgal_mesh.h"

#include <CGAL/boost/graph/iterator.h>

#include <vector>

namespace pong::datasets {

Eigen::Index to_surface_mesh(const TriangleMesh& m, CgalMesh& sm) {
  using Point = CGAL::Exact_predicates_inexact_constructions_kernel::Point_3;
  sm.clear();
  sm.reserve(CgalMesh::size_type(m.num_vertices()), CgalMesh::size_type(3 * m.num_faces() / 2),
             CgalMesh::size_type(m.num_faces()));
  for (Eigen::Index i = 0; i < m.num_vertices(); ++i) sm.add_vertex(Point(m.vertices(i, 0), m.vertices(i, 1), m.vertices(i, 2)));
  for (Eigen::Index f = 0; f < m.num_faces(); ++f)
    if (sm.add_face(CgalMesh::Vertex_index(CgalMesh::size_type(m.faces(f, 0))), CgalMesh::Vertex_index(CgalMesh::size_type(m.faces(f, 1))),
                    CgalMesh::Vertex_index(CgalMesh::size_type(m.faces(f, 2)))) == CgalMesh::null_face())
      return f;
  return -1;
}

TriangleMesh from_surface_mesh(const CgalMesh& sm) {
  TriangleMesh m;
  std::vector<int> row(sm.number_of_vertices() + sm.number_of_removed_vertices(), -1);
  m.vertices.resize(Eigen::Index(sm.number_of_vertices()), 3);
  int nv = 0;
  for (auto v : sm.vertices()) {
    const auto& p = sm.point(v);
    m.vertices.row(nv) << p.x(), p.y(), p.z();
    row[v.idx()] = nv++;
  }
  m.faces.resize(Eigen::Index(sm.number_of_faces()), 3);
  int nf = 0;
  for (auto f : sm.faces()) {
    int k = 0;
    for (auto v : CGAL::vertices_around_face(sm.halfedge(f), sm))
      if (k < 3) m.faces(nf, k++) = row[v.idx()];
    ++nf;
  }
  return m;
}

}  // namespace pong::datasets
