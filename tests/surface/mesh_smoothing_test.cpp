// Mesh denoising (surface/mesh_smoothing.h) on meshes with known truth: a noisy marching-cubes
// sphere (smooth) and a noisy subdivided cube (sharp edges and corners). Noise: every vertex moves by
// an isotropic Gaussian of 0.3 mm per axis (a third of the reconstructions' 1 mm voxels; the fits'
// bumps are larger but longer), deterministic from the vertex index.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "datasets/core/error.h"
#include "datasets/core/random.h"
#include "datasets/mesh_check.h"
#include "surface/marching_cubes.h"
#include "surface/mesh_smoothing.h"

namespace pong::surface {
namespace {

using Eigen::Vector3d;
constexpr double kNoise = 3e-4, kRadius = 0.05, kHalf = 0.03;

double deg(double c) { return std::acos(std::clamp(c, -1.0, 1.0)) * 180 / std::numbers::pi; }

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}

void add_noise(TriangleMesh& m, uint64_t seed) {
  for (Eigen::Index i = 0; i < m.num_vertices(); ++i)
    for (int a = 0; a < 3; ++a) m.vertices(i, a) += kNoise * normal_from_key(mix64(seed + 3 * uint64_t(i) + uint64_t(a)));
}

Vector3d face_normal(const TriangleMesh& m, Eigen::Index f, Vector3d* centroid = nullptr) {
  const Vector3d a = m.vertices.row(m.faces(f, 0)), b = m.vertices.row(m.faces(f, 1)), c = m.vertices.row(m.faces(f, 2));
  if (centroid) *centroid = (a + b + c) / 3;
  return (b - a).cross(c - a).normalized();
}

// The distance to a sphere of radius 5 cm on a 2 mm grid, its radius modulated by `bump_m` at a
// wavelength of a few cells (0: the plain sphere).
ScalarGrid sphere_grid(double bump_m) {
  ScalarGrid g;
  g.spacing = 0.002;
  g.origin = Vector3d::Constant(-0.06);
  g.dims = Eigen::Vector3i::Constant(61);
  g.values.resize(g.num_points());
  for (int i = 0; i < 61; ++i)
    for (int j = 0; j < 61; ++j)
      for (int k = 0; k < 61; ++k) {
        const Vector3d p = g.position(i, j, k);
        g.values[g.index(i, j, k)] = p.norm() - kRadius - bump_m * std::sin(400 * p.x()) * std::sin(400 * p.y());
      }
  return g;
}

// The plain sphere meshed by marching cubes (~15k faces).
TriangleMesh sphere_mesh() { return extract_mesh(sphere_grid(0.0), 0.0, false); }

double sphere_normal_error(const TriangleMesh& m) {
  std::vector<double> e(m.num_faces());
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    Vector3d c;
    const Vector3d n = face_normal(m, f, &c);
    e[f] = deg(n.dot(c.normalized()));
  }
  return median(e);
}

// A cube of side 6 cm, each face an n x n grid of quads (two triangles each) sharing the edge
// vertices: closed, outward. `truth[f]` = the face's true normal.
TriangleMesh cube_mesh(int n, std::vector<Vector3d>* truth) {
  TriangleMesh m;
  std::vector<Vector3d> verts;
  std::vector<Eigen::Vector3i> faces;
  auto key = [&](const Vector3d& p) {
    for (size_t i = 0; i < verts.size(); ++i)
      if ((verts[i] - p).squaredNorm() < 1e-14) return int(i);
    verts.push_back(p);
    return int(verts.size() - 1);
  };
  for (int axis = 0; axis < 3; ++axis)
    for (int sign : {-1, 1}) {
      Vector3d nrm = Vector3d::Zero();
      nrm[axis] = sign;
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      std::vector<int> id((n + 1) * (n + 1));
      for (int i = 0; i <= n; ++i)
        for (int j = 0; j <= n; ++j) {
          Vector3d p;
          p[axis] = sign * kHalf;
          p[u] = -kHalf + 2 * kHalf * i / n;
          p[v] = -kHalf + 2 * kHalf * j / n;
          id[i * (n + 1) + j] = key(p);
        }
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          int a = id[i * (n + 1) + j], b = id[(i + 1) * (n + 1) + j], c = id[(i + 1) * (n + 1) + j + 1], d = id[i * (n + 1) + j + 1];
          // (u, v, axis) is right-handed: u x v = axis, so a-b-c is counter-clockwise seen from +axis.
          if (sign < 0) std::swap(b, d);
          faces.emplace_back(a, b, c);
          faces.emplace_back(a, c, d);
          truth->push_back(nrm);
          truth->push_back(nrm);
        }
    }
  m.vertices.resize(Eigen::Index(verts.size()), 3);
  for (size_t i = 0; i < verts.size(); ++i) m.vertices.row(Eigen::Index(i)) = verts[i].transpose();
  m.faces.resize(Eigen::Index(faces.size()), 3);
  for (size_t i = 0; i < faces.size(); ++i) m.faces.row(Eigen::Index(i)) = faces[i].transpose();
  return m;
}

struct CubeErrors {
  double all = 0, edge_band = 0;  // median normal error (deg): all faces, faces with a vertex on a cube edge
};

CubeErrors cube_errors(const TriangleMesh& m, const TriangleMesh& clean, const std::vector<Vector3d>& truth) {
  std::vector<double> all, band;
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    const double e = deg(face_normal(m, f).dot(truth[size_t(f)]));
    all.push_back(e);
    bool on_edge = false;
    for (int k = 0; k < 3; ++k) {
      const Vector3d p = clean.vertices.row(m.faces(f, k));
      int at_limit = 0;
      for (int a = 0; a < 3; ++a) at_limit += std::abs(std::abs(p[a]) - kHalf) < 1e-9;
      on_edge = on_edge || at_limit >= 2;
    }
    if (on_edge) band.push_back(e);
  }
  return {median(all), median(band)};
}

MeshSmoothingOptions bilateral() {
  MeshSmoothingOptions o;
  o.method = MeshSmoothing::kBilateralNormal;
  o.normal_iterations = 10;
  o.iterations = 20;
  return o;
}

MeshSmoothingOptions sinc(bool features) {
  MeshSmoothingOptions o;
  o.method = MeshSmoothing::kWindowedSinc;
  o.iterations = 20;
  o.passband = 0.01;
  o.feature_edges = features;
  o.feature_angle_deg = 60;
  return o;
}

TEST(MeshSmoothing, DenoisesNoisySphereAndKeepsItsVolume) {
  const TriangleMesh clean = sphere_mesh();
  const double v0 = datasets::signed_volume(clean);
  for (const MeshSmoothingOptions& o : {bilateral(), sinc(false), sinc(true)}) {
    SCOPED_TRACE(mesh_smoothing_name(o.method) + (o.feature_edges ? " features" : ""));
    TriangleMesh m = clean;
    add_noise(m, 1);
    const double noisy = sphere_normal_error(m);
    const MeshSmoothingStats st = smooth_mesh(m, o);
    const double smoothed = sphere_normal_error(m);
    EXPECT_GT(noisy, 8.0);                 // the noise is visible in the normals
    // and mostly gone; with feature edges, the noise's own creases steeper than 60 degrees are kept
    // as features (smoothed along themselves only), so less of it goes (measured 19.1 -> 9.8 deg).
    EXPECT_LT(smoothed, (o.feature_edges ? 0.6 : 0.35) * noisy);
    EXPECT_NEAR(datasets::signed_volume(m) / v0, 1.0, 0.01);  // no shrinkage (Laplacian smoothing loses more)
    EXPECT_TRUE(datasets::check_mesh(m).ok());
    EXPECT_EQ(m.faces, clean.faces);       // vertices move, the face list stays
    EXPECT_GT(st.max_displacement_m, 0.0);
  }
}

TEST(MeshSmoothing, BilateralKeepsCubeEdges) {
  std::vector<Vector3d> truth;
  const TriangleMesh clean = cube_mesh(20, &truth);
  ASSERT_TRUE(datasets::check_mesh(clean).ok());
  TriangleMesh noisy = clean;
  add_noise(noisy, 2);
  const CubeErrors before = cube_errors(noisy, clean, truth);
  TriangleMesh b = noisy;
  smooth_mesh(b, bilateral());
  const CubeErrors after = cube_errors(b, clean, truth);
  TriangleMesh s = noisy;
  smooth_mesh(s, sinc(false));
  const CubeErrors rounded = cube_errors(s, clean, truth);
  EXPECT_LT(after.all, 0.3 * before.all);
  // The faces touching an edge keep their own side's normal: a filter that rounds the edge tilts them
  // (windowed sinc without feature edges, for comparison).
  EXPECT_LT(after.edge_band, 0.5 * before.edge_band);
  EXPECT_LT(after.edge_band, 0.5 * rounded.edge_band);
  // Corners stay within the noise of where they were.
  for (Eigen::Index i = 0; i < clean.num_vertices(); ++i) {
    if ((clean.vertices.row(i).cwiseAbs().array() > kHalf - 1e-9).all()) {
      EXPECT_LT((b.vertices.row(i) - clean.vertices.row(i)).norm(), 4 * kNoise) << "corner " << i;
    }
  }
  EXPECT_NEAR(datasets::signed_volume(b) / datasets::signed_volume(clean), 1.0, 0.01);
  EXPECT_TRUE(datasets::check_mesh(b).ok());
}

TEST(MeshSmoothing, IsDeterministicAcrossThreadCounts) {
  TriangleMesh a = sphere_mesh();
  add_noise(a, 3);
  TriangleMesh b = a;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    smooth_mesh(a, bilateral());
  }
  smooth_mesh(b, bilateral());
  EXPECT_EQ(a.vertices, b.vertices);
}

TEST(MeshSmoothing, RejectsBadOptions) {
  TriangleMesh m = sphere_mesh();
  auto expect_bad = [&](MeshSmoothingOptions o, const std::string& flag) {
    try {
      smooth_mesh(m, o);
      ADD_FAILURE() << "accepted a bad " << flag;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(flag), std::string::npos) << e.what();
    }
  };
  MeshSmoothingOptions o = bilateral();
  o.iterations = 0;
  expect_bad(o, "--smooth-iterations");
  o = sinc(false);
  o.passband = 0;
  expect_bad(o, "--smooth-passband");
  o.passband = 2;
  expect_bad(o, "--smooth-passband");
  o = bilateral();
  o.sigma_r = 0;
  expect_bad(o, "--smooth-sigma-r");
  o = bilateral();
  o.radius_m = -1;
  expect_bad(o, "--smooth-radius");
  o = bilateral();
  o.normal_iterations = 0;
  expect_bad(o, "--smooth-normal-iterations");
  o = sinc(true);
  o.feature_angle_deg = 180;
  expect_bad(o, "--smooth-feature-angle");
  o = bilateral();
  o.radius_m = std::nan("");
  expect_bad(o, "--smooth-radius");
  EXPECT_THROW(parse_mesh_smoothing("taubin"), InputError);
  EXPECT_EQ(parse_mesh_smoothing("bilateral_normal"), MeshSmoothing::kBilateralNormal);
  TriangleMesh empty;
  EXPECT_THROW(smooth_mesh(empty, bilateral()), InputError);
  // Method none: the mesh is untouched whatever the other fields say.
  MeshSmoothingOptions none;
  none.iterations = -5;
  const TriangleMesh before = m;
  EXPECT_NO_THROW(smooth_mesh(m, none));
  EXPECT_EQ(m.vertices, before.vertices);
}

TEST(MeshSmoothing, ExtractMeshAppliesAndReportsIt) {
  // A bumpy sphere: radius modulated by 0.6 mm.
  const ScalarGrid g = sphere_grid(6e-4);
  MeshOptions o;
  MeshStats plain, smoothed;
  const TriangleMesh a = extract_mesh(g, 0.0, false, o, nullptr, &plain);
  o.smoothing = bilateral();
  const TriangleMesh b = extract_mesh(g, 0.0, false, o, nullptr, &smoothed);
  EXPECT_EQ(plain.smoothing.max_displacement_m, 0.0);
  EXPECT_GT(smoothed.smoothing.max_displacement_m, 0.0);
  EXPECT_GT(smoothed.smoothing.radius_m, 0.0);
  EXPECT_TRUE(smoothed.watertight);
  EXPECT_EQ(a.faces.rows(), b.faces.rows());
  o.smoothing.passband = 3;  // validated even though the method does not use it
  EXPECT_THROW(extract_mesh(g, 0.0, false, o), InputError);
}

}  // namespace
}  // namespace pong::surface
