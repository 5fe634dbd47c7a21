#include "grasp/robot_scene.h"

#include <cmath>
#include <numbers>
#include <vector>

namespace pong::grasp {

namespace {

struct Builder {
  std::vector<Eigen::Vector3d> v;
  std::vector<Eigen::Vector3i> f;
  std::vector<Eigen::Vector3f> c;

  int vertex(const Eigen::Vector3d& p, const Eigen::Vector3f& colour) {
    v.push_back(p);
    c.push_back(colour);
    return static_cast<int>(v.size()) - 1;
  }
  // A latitude-longitude surface of revolution around the local z axis: radius(t), z(t) for t in
  // [0, 1] from the bottom pole to the top pole (used for spheres, capsules and cylinders).
  template <class Radius, class Height>
  void revolve(const Eigen::Isometry3d& T, Radius radius, Height height, int rings, int segments,
               const Eigen::Vector3f& colour) {
    const int base = static_cast<int>(v.size());
    for (int i = 0; i <= rings; ++i) {
      const double t = static_cast<double>(i) / rings;
      for (int j = 0; j < segments; ++j) {
        const double a = 2 * std::numbers::pi * j / segments;
        vertex(T * Eigen::Vector3d(radius(t) * std::cos(a), radius(t) * std::sin(a), height(t)), colour);
      }
    }
    for (int i = 0; i < rings; ++i)
      for (int j = 0; j < segments; ++j) {
        const int a = base + i * segments + j, b = base + i * segments + (j + 1) % segments;
        const int c2 = a + segments, d = b + segments;
        f.emplace_back(a, b, d);
        f.emplace_back(a, d, c2);
      }
  }
  // Four vertices per face (not shared), so smooth-shading renderers keep the box's edges sharp.
  void box(const Eigen::Isometry3d& T, const Eigen::Vector3d& size, const Eigen::Vector3f& colour) {
    auto corner = [&](int k) {
      return T * Eigen::Vector3d((k & 1 ? 0.5 : -0.5) * size[0], (k & 2 ? 0.5 : -0.5) * size[1],
                                 (k & 4 ? 0.5 : -0.5) * size[2]);
    };
    static const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& face : q) {
      const int base = static_cast<int>(v.size());
      for (int k = 0; k < 4; ++k) vertex(corner(face[k]), colour);
      f.emplace_back(base, base + 1, base + 2);
      f.emplace_back(base, base + 2, base + 3);
    }
  }
};

}  // namespace

TriangleMesh robot_mesh(const Kinematics& kin, const Eigen::Isometry3d& frame_from_world, const SceneOptions& o) {
  Builder b;
  const RobotModel& m = kin.model();
  for (size_t s = 0; s < m.shapes().size(); ++s) {
    const CollisionShape& sh = m.shapes()[s];
    if (o.hand_only && !sh.hand) continue;
    const Eigen::Isometry3d T = frame_from_world * kin.shape_pose(static_cast<int>(s));
    const Eigen::Vector3f colour = sh.fingertip ? o.fingertip_colour : o.hand_colour;
    const double r = sh.size[0], len = sh.size[1];
    constexpr double pi = std::numbers::pi;
    switch (sh.type) {
      case ShapeType::Box: b.box(T, sh.size, colour); break;
      case ShapeType::Sphere:
        b.revolve(T, [&](double t) { return r * std::sin(pi * t); }, [&](double t) { return -r * std::cos(pi * t); }, 12,
                  18, colour);
        break;
      case ShapeType::Capsule:
        // Bottom hemisphere, the cylinder, top hemisphere, as one profile.
        b.revolve(
            T,
            [&](double t) {
              if (t < 1.0 / 3) return r * std::sin(1.5 * pi * t);
              if (t > 2.0 / 3) return r * std::sin(1.5 * pi * (1 - t));
              return r;
            },
            [&](double t) {
              if (t < 1.0 / 3) return -0.5 * len - r * std::cos(1.5 * pi * t);
              if (t > 2.0 / 3) return 0.5 * len + r * std::cos(1.5 * pi * (1 - t));
              return -0.5 * len + len * (t - 1.0 / 3) * 3;
            },
            18, 18, colour);
        break;
      case ShapeType::Cylinder:
        b.revolve(
            T, [&](double t) { return (t == 0 || t == 1) ? 0.0 : r; },
            [&](double t) { return t < 0.5 ? -0.5 * len : 0.5 * len; }, 3, 18, colour);
        break;
    }
  }
  TriangleMesh mesh;
  mesh.vertices.resize(static_cast<Eigen::Index>(b.v.size()), 3);
  mesh.colors.resize(static_cast<Eigen::Index>(b.v.size()), 3);
  mesh.faces.resize(static_cast<Eigen::Index>(b.f.size()), 3);
  for (size_t i = 0; i < b.v.size(); ++i) {
    mesh.vertices.row(static_cast<Eigen::Index>(i)) = b.v[i].transpose();
    mesh.colors.row(static_cast<Eigen::Index>(i)) = b.c[i].transpose();
  }
  for (size_t i = 0; i < b.f.size(); ++i) mesh.faces.row(static_cast<Eigen::Index>(i)) = b.f[i].transpose();
  return mesh;
}

TriangleMesh merge_meshes(const std::vector<const TriangleMesh*>& meshes, const Eigen::Vector3f& fill) {
  Eigen::Index nv = 0, nf = 0;
  for (const TriangleMesh* m : meshes) {
    nv += m->num_vertices();
    nf += m->num_faces();
  }
  TriangleMesh out;
  out.vertices.resize(nv, 3);
  out.colors.resize(nv, 3);
  out.faces.resize(nf, 3);
  Eigen::Index v0 = 0, f0 = 0;
  for (const TriangleMesh* m : meshes) {
    out.vertices.middleRows(v0, m->num_vertices()) = m->vertices;
    if (m->has_colors())
      out.colors.middleRows(v0, m->num_vertices()) = m->colors;
    else
      out.colors.middleRows(v0, m->num_vertices()).rowwise() = fill.transpose();
    out.faces.middleRows(f0, m->num_faces()) = m->faces.array() + static_cast<int>(v0);
    v0 += m->num_vertices();
    f0 += m->num_faces();
  }
  return out;
}

}  // namespace pong::grasp
