// Mesh I/O and import: every format, units and scale, up axis, colours, and the refusals.
#include "datasets/import.h"

#include <gtest/gtest.h>

#include <cstring>

#include "datasets/core/error.h"
#include "datasets/mesh_check.h"
#include "datasets/mesh_io.h"
#include "test_util.h"

namespace pong::datasets {
namespace {

using test::fresh_dir;
using test::write_text;

std::string base64(const std::string& in) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const uint32_t v = uint8_t(in[i]) << 16 | uint8_t(in[i + 1]) << 8 | uint8_t(in[i + 2]);
    for (int k = 3; k >= 0; --k) out += t[(v >> (6 * k)) & 63];
  }
  if (i + 1 == in.size()) {
    const uint32_t v = uint8_t(in[i]) << 16;
    out += t[v >> 18], out += t[(v >> 12) & 63], out += "==";
  } else if (i + 2 == in.size()) {
    const uint32_t v = uint8_t(in[i]) << 16 | uint8_t(in[i + 1]) << 8;
    out += t[v >> 18], out += t[(v >> 12) & 63], out += t[(v >> 6) & 63], out += '=';
  }
  return out;
}

// A box of size (sx, sy, sz) as a glTF 2.0 file with an embedded buffer.
std::string gltf_box(double sx, double sy, double sz) {
  const TriangleMesh c = test::cube_mesh(1.0);
  std::string buf;
  for (int i = 0; i < 8; ++i)
    for (int k = 0; k < 3; ++k) {
      const float v = static_cast<float>(c.vertices(i, k) * (k == 0 ? sx : k == 1 ? sy : sz));
      buf.append(reinterpret_cast<const char*>(&v), 4);
    }
  for (int f = 0; f < 12; ++f)
    for (int k = 0; k < 3; ++k) {
      const uint16_t idx = static_cast<uint16_t>(c.faces(f, k));
      buf.append(reinterpret_cast<const char*>(&idx), 2);
    }
  char json[2048];
  std::snprintf(json, sizeof json, R"({
  "asset": {"version": "2.0"},
  "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
  "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "mode": 4}]}],
  "buffers": [{"byteLength": %zu, "uri": "data:application/octet-stream;base64,%s"}],
  "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 96},
                  {"buffer": 0, "byteOffset": 96, "byteLength": 72}],
  "accessors": [{"bufferView": 0, "componentType": 5126, "count": 8, "type": "VEC3",
                 "min": [0, 0, 0], "max": [%g, %g, %g]},
                {"bufferView": 1, "componentType": 5123, "count": 36, "type": "SCALAR"}]
})",
                buf.size(), base64(buf).c_str(), sx, sy, sz);
  return json;
}

Eigen::Vector3d size_of(const Object& o) { return o.mesh.bbox_max() - o.mesh.bbox_min(); }

ImportOptions with_units(const std::string& u) {
  ImportOptions o;
  o.units = u;
  return o;
}

void expect_refused(const fs::path& file, const ImportOptions& o, const std::string& what) {
  try {
    import_mesh(file, o);
    ADD_FAILURE() << file << ": expected InputError containing '" << what << "'";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(file.string()), std::string::npos) << m;
    EXPECT_NE(m.find(what), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << "one line: " << m;
  }
}

TEST(MeshIo, PlyRoundTripKeepsColoursAndScalars) {
  const fs::path d = fresh_dir("ply");
  TriangleMesh m = test::cube_mesh(0.05);
  m.colors = Eigen::MatrixXf::Constant(8, 3, 0.0f);
  for (int i = 0; i < 8; ++i) m.colors.row(i) << i / 7.0f, 1.0f - i / 7.0f, 0.5f;
  m.colors = ((m.colors.array() * 255).round() / 255).matrix();
  m.vertex_scalars["mean_curvature"] = Eigen::VectorXf::LinSpaced(8, -1, 1);
  write_ply(m, d / "c.ply");
  const TriangleMesh r = read_mesh(d / "c.ply");
  EXPECT_TRUE(r.vertices.isApprox(m.vertices, 1e-7));  // float in the file
  EXPECT_TRUE(r.faces == m.faces);
  EXPECT_TRUE(r.colors == m.colors);
  ASSERT_EQ(r.vertex_scalars.count("mean_curvature"), 1u);
  EXPECT_TRUE(r.vertex_scalars.at("mean_curvature") == m.vertex_scalars.at("mean_curvature"));
  fs::remove_all(d);
}

TEST(Import, EveryFormatAndUnits) {
  const fs::path d = fresh_dir("formats");
  write_obj(test::cube_mesh(5.0), d / "cube.obj");    // 5 cm
  write_stl(test::cube_mesh(50.0), d / "cube.stl");   // 50 mm, a triangle soup
  write_ply(test::cube_mesh(0.05), d / "cube.ply");   // metres
  write_text(d / "cube.off",
             "OFF\n8 6 0\n0 0 0\n2 0 0\n0 2 0\n2 2 0\n0 0 2\n2 0 2\n0 2 2\n2 2 2\n"
             "4 0 2 3 1\n4 4 5 7 6\n4 0 1 5 4\n4 2 6 7 3\n4 0 4 6 2\n4 1 3 7 5\n");  // 2 in, quads
  write_text(d / "quads.ply",
             "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\n"
             "element face 6\nproperty list uchar int vertex_indices\nend_header\n"
             "0 0 0\n1 0 0\n0 1 0\n1 1 0\n0 0 1\n1 0 1\n0 1 1\n1 1 1\n"
             "4 0 2 3 1\n4 4 5 7 6\n4 0 1 5 4\n4 2 6 7 3\n4 0 4 6 2\n4 1 3 7 5\n");
  write_text(d / "box.gltf", gltf_box(0.02, 0.06, 0.04));

  const struct {
    std::string file, units;
    double side_m;
  } cases[] = {{"cube.obj", "cm", 0.05}, {"cube.stl", "mm", 0.05}, {"cube.ply", "m", 0.05},
               {"cube.off", "in", 0.0508}, {"quads.ply", "cm", 0.01}};
  for (const auto& c : cases) {
    const Object o = import_mesh(d / c.file, with_units(c.units));
    SCOPED_TRACE(c.file);
    EXPECT_TRUE(check_mesh(o.mesh).ok()) << check_mesh(o.mesh).problem();
    EXPECT_EQ(o.mesh.num_vertices(), 8);  // STL soup welded
    EXPECT_EQ(o.mesh.num_faces(), 12);
    EXPECT_TRUE(size_of(o).isApprox(Eigen::Vector3d::Constant(c.side_m), 1e-6)) << size_of(o).transpose();
    EXPECT_NEAR(o.mass_kg, 1000.0 * std::pow(c.side_m, 3), 1e-6 * o.mass_kg);
    EXPECT_EQ(o.mesh.bbox_min().z(), 0.0);
    EXPECT_NEAR(o.mesh.bbox_min().x(), -0.5 * c.side_m, 1e-9);
    EXPECT_TRUE(o.mesh.has_colors());  // baked
    EXPECT_EQ(o.provenance.at("colors"), "procedural texture");
    EXPECT_EQ(o.provenance.at("units"), c.units);
    EXPECT_EQ(o.name, fs::path(c.file).stem().string());
  }
  // glTF is y-up: with --up y the file's y (0.06) becomes the height.
  ImportOptions g;
  g.scale = 1.0;
  g.up = "+y";
  const Object box = import_mesh(d / "box.gltf", g);
  EXPECT_TRUE(check_mesh(box.mesh).ok()) << check_mesh(box.mesh).problem();
  EXPECT_TRUE(size_of(box).isApprox(Eigen::Vector3d(0.02, 0.04, 0.06), 1e-6)) << size_of(box).transpose();
  g.up = "+z";
  EXPECT_TRUE(size_of(import_mesh(d / "box.gltf", g)).isApprox(Eigen::Vector3d(0.02, 0.06, 0.04), 1e-6));
  // Scale and target size; explicit mass.
  ImportOptions s;
  s.target_size_m = 0.12;
  s.mass_kg = 0.3;
  s.name = "big";
  const Object big = import_mesh(d / "cube.obj", s);
  EXPECT_NEAR(size_of(big).maxCoeff(), 0.12, 1e-9);
  EXPECT_DOUBLE_EQ(big.mass_kg, 0.3);
  EXPECT_EQ(big.name, "big");
  ImportOptions sc;
  sc.scale = 0.002;
  EXPECT_NEAR(size_of(import_mesh(d / "cube.obj", sc)).x(), 0.01, 1e-9);
  fs::remove_all(d);
}

TEST(Import, KeepsFileColours) {
  const fs::path d = fresh_dir("colours");
  TriangleMesh m = test::cube_mesh(0.04);
  m.colors = Eigen::MatrixXf::Constant(8, 3, 0.0f);
  m.colors.col(0).setConstant(1.0f);  // red
  write_ply(m, d / "red.ply");
  write_obj(m, d / "red.obj");
  for (const char* f : {"red.ply", "red.obj"}) {
    const Object o = import_mesh(d / f, with_units("m"));
    ASSERT_TRUE(o.mesh.has_colors()) << f;
    EXPECT_FLOAT_EQ(o.mesh.colors.col(0).minCoeff(), 1.0f) << f;
    EXPECT_FLOAT_EQ(o.mesh.colors.col(1).maxCoeff(), 0.0f) << f;
    EXPECT_EQ(o.provenance.at("colors"), "from file");
  }
  ImportOptions no;
  no.units = "m";
  no.keep_colors = false;
  EXPECT_GT(import_mesh(d / "red.ply", no).mesh.colors.col(1).maxCoeff(), 0.0f);
  fs::remove_all(d);
}

TEST(Import, RefusesBadMeshesNamingTheFile) {
  const fs::path d = fresh_dir("refuse");
  write_obj(test::open_box_mesh(0.05), d / "open_box.obj");
  write_obj(test::flipped_cube_mesh(0.05), d / "flipped.obj");
  TriangleMesh fin = test::cube_mesh(0.05);
  fin.vertices.conservativeResize(9, 3);
  fin.vertices.row(8) << 0.025, -0.05, 0;
  fin.faces.conservativeResize(13, 3);
  fin.faces.row(12) << 0, 1, 8;
  write_ply(fin, d / "fin.ply");
  TriangleMesh flat;  // two triangles back to back: closed, but encloses nothing
  flat.vertices.resize(3, 3);
  flat.vertices << 0, 0, 0, 0.05, 0, 0, 0, 0.05, 0;
  flat.faces.resize(2, 3);
  flat.faces << 0, 1, 2, 0, 2, 1;
  write_ply(flat, d / "flat.ply");
  write_text(d / "garbage.obj", "this is not an obj file\nf 1 2 x\n");
  write_text(d / "points.ply",
             "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
             "end_header\n0 0 0\n1 1 1\n");
  write_text(d / "truncated.ply",
             "ply\nformat binary_little_endian 1.0\nelement vertex 8\nproperty float x\nproperty float y\n"
             "property float z\nelement face 12\nproperty list uchar int vertex_indices\nend_header\nabc");
  const ImportOptions m = with_units("m");
  expect_refused(d / "open_box.obj", m, "not watertight: 4 open boundary edges");
  expect_refused(d / "flipped.obj", m, "inward-oriented faces");
  expect_refused(d / "fin.ply", m, "1 non-manifold edges");
  expect_refused(d / "flat.ply", m, "");
  expect_refused(d / "garbage.obj", m, "");
  expect_refused(d / "points.ply", m, "no faces");
  expect_refused(d / "truncated.ply", m, "truncated");
  expect_refused(d / "open_box.obj", ImportOptions{}, "scale must be given explicitly");
  ImportOptions two = m;
  two.scale = 2.0;
  expect_refused(d / "flipped.obj", two, "only one of");
  expect_refused(d / "flipped.obj", with_units("ft"), "units 'ft'");
  ImportOptions up = m;
  up.up = "sideways";
  expect_refused(d / "flipped.obj", up, "up axis");
  EXPECT_THROW(import_mesh(d / "missing.obj", m), IoError);
  // --orient repairs the inward cube, not the open box.
  ImportOptions orient = m;
  orient.orient = true;
  const Object fixed = import_mesh(d / "flipped.obj", orient);
  EXPECT_TRUE(check_mesh(fixed.mesh).ok());
  EXPECT_EQ(fixed.provenance.at("faces_flipped"), 12);
  expect_refused(d / "open_box.obj", orient, "open boundary edges");
  fs::remove_all(d);
}

// Real meshes from Debian packages (libcgal-demo, assimp-testmodels); skipped when not installed.
TEST(Import, RealMeshesFromDebianPackages) {
  const fs::path cgal_data = "/usr/share/doc/libcgal-dev/data.tar.gz";
  const fs::path assimp = "/usr/share/assimp/models";
  if (!fs::exists(cgal_data) && !fs::exists(assimp))
    GTEST_SKIP() << "neither libcgal-demo nor assimp-testmodels is installed";
  const fs::path d = fresh_dir("real");
  if (fs::exists(cgal_data)) {
    std::string out;
    ASSERT_EQ(test::run("tar -xzf " + cgal_data.string() + " -C " + d.string() +
                            " data/meshes/bear.off data/meshes/elephant-with-holes.off data/meshes/cube-ouvert.off",
                        &out),
              0)
        << out;
    ImportOptions o;
    o.target_size_m = 0.15;
    const Object bear = import_mesh(d / "data/meshes/bear.off", o);
    EXPECT_TRUE(check_mesh(bear.mesh).ok());
    EXPECT_NEAR(size_of(bear).maxCoeff(), 0.15, 1e-9);
    EXPECT_GT(bear.mesh.num_faces(), 20000);
    expect_refused(d / "data/meshes/elephant-with-holes.off", o, "open boundary edges");
    expect_refused(d / "data/meshes/cube-ouvert.off", o, "open boundary edges");
  }
  if (fs::exists(assimp)) {
    ImportOptions o;
    o.target_size_m = 0.08;
    for (const char* f : {"OBJ/box.obj", "OFF/Cube.off", "PLY/cube.ply", "glTF2/BoxTextured-glTF-Binary/BoxTextured.glb"}) {
      if (!fs::exists(assimp / f)) continue;
      SCOPED_TRACE(f);
      o.up = std::string(f).find("glTF") != std::string::npos ? "+y" : "+z";
      const Object b = import_mesh(assimp / f, o);
      EXPECT_TRUE(check_mesh(b.mesh).ok());
      EXPECT_NEAR(size_of(b).maxCoeff(), 0.08, 1e-9);
    }
    if (fs::exists(assimp / "STL/sphereWithHole.stl")) expect_refused(assimp / "STL/sphereWithHole.stl", o, "open boundary edges");
  }
  fs::remove_all(d);
}

}  // namespace
}  // namespace pong::datasets
