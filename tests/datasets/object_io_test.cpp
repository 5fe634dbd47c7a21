// Object folders: save/load round trip, atomic replacement, resolve_object, bad folders.
#include <gtest/gtest.h>

#include "datasets/core/error.h"
#include "datasets/core/json_io.h"
#include "datasets/mesh_check.h"
#include "datasets/mesh_io.h"
#include "datasets/object.h"
#include "test_util.h"

namespace pong::datasets {
namespace {

using test::fresh_dir;

Object coarse(const std::string& name, int resolution = 40) {
  BuiltinOptions bo;
  bo.resolution = resolution;
  return make_builtin_object(name, bo);
}

TEST(ObjectIo, SaveLoadRoundTripIsExact) {
  const fs::path d = fresh_dir("roundtrip");
  const Object o = coarse("camera");
  save_object(o, d / "camera");
  ASSERT_TRUE(fs::exists(d / "camera" / "object.json"));
  ASSERT_TRUE(fs::exists(d / "camera" / "mesh.ply"));
  const Object l = load_object(d / "camera");
  EXPECT_EQ(l.name, o.name);
  EXPECT_EQ(l.description, o.description);
  EXPECT_TRUE(l.mesh.vertices == o.mesh.vertices);
  EXPECT_TRUE(l.mesh.faces == o.mesh.faces);
  EXPECT_TRUE(l.mesh.colors == o.mesh.colors);
  EXPECT_DOUBLE_EQ(l.mass_kg, o.mass_kg);
  EXPECT_DOUBLE_EQ(l.density_kg_m3, o.density_kg_m3);
  EXPECT_EQ(l.provenance, o.provenance);
  const JsonReader j = JsonReader::from_file(d / "camera" / "object.json");
  EXPECT_EQ(j.at("units").string(), "m");
  EXPECT_TRUE(j.at("stats").at("watertight").boolean());
  EXPECT_EQ(j.at("stats").at("triangles").integer(), o.mesh.num_faces());
  // Nothing but the two files (no temporaries left).
  int n = 0;
  for (auto& e : fs::directory_iterator(d)) (void)e, ++n;
  EXPECT_EQ(n, 1);
  fs::remove_all(d);
}

TEST(ObjectIo, FailedSaveLeavesEarlierFolder) {
  const fs::path d = fresh_dir("atomic");
  const Object good = coarse("sphere", 24);
  save_object(good, d / "obj");
  Object bad = good;
  bad.mesh.faces.conservativeResize(bad.mesh.faces.rows() - 1, 3);  // a hole
  try {
    save_object(bad, d / "obj");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("open boundary edges"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(load_object(d / "obj").mesh.faces == good.mesh.faces);
  fs::remove_all(d);
}

TEST(ObjectIo, ResolveBuiltinOrFolder) {
  const fs::path d = fresh_dir("resolve");
  BuiltinOptions bo;
  bo.resolution = 24;
  EXPECT_EQ(resolve_object("box", bo).name, "box");
  save_object(coarse("box", 24), d / "mybox");
  EXPECT_EQ(resolve_object((d / "mybox").string()).name, "box");
  for (const std::string spec : {std::string("no_such_thing"), (d / "missing").string()}) {
    try {
      resolve_object(spec);
      FAIL() << "expected InputError for " << spec;
    } catch (const InputError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(spec), std::string::npos) << m;
      EXPECT_NE(m.find("camera, teacup, rubiks_cube"), std::string::npos) << m;
    }
  }
  fs::create_directories(d / "empty");
  EXPECT_THROW(resolve_object((d / "empty").string()), InputError);
  fs::remove_all(d);
}

TEST(ObjectIo, BadFoldersNameTheFile) {
  const fs::path d = fresh_dir("bad");
  EXPECT_THROW(load_object(d / "nothing"), IoError);
  // Malformed JSON.
  test::write_text(d / "a" / "object.json", "{\"name\": ");
  try {
    load_object(d / "a");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find((d / "a" / "object.json").string()), std::string::npos) << e.what();
  }
  // Missing mesh file.
  test::write_text(d / "b" / "object.json", R"({"name": "b", "mesh": "mesh.ply", "mass_kg": 0.1})");
  try {
    load_object(d / "b");
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("mesh.ply"), std::string::npos) << e.what();
  }
  // A mesh that is not watertight.
  test::write_text(d / "c" / "object.json", R"({"name": "c", "mesh": "mesh.ply", "density_kg_m3": 1000})");
  write_ply(test::open_box_mesh(0.05), d / "c" / "mesh.ply");
  try {
    load_object(d / "c");
    FAIL();
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find((d / "c" / "mesh.ply").string()), std::string::npos) << m;
    EXPECT_NE(m.find("4 open boundary edges"), std::string::npos) << m;
  }
  // No mass and no density.
  test::write_text(d / "e" / "object.json", R"({"name": "e", "mesh": "mesh.ply"})");
  write_ply(test::cube_mesh(0.05), d / "e" / "mesh.ply");
  try {
    load_object(d / "e");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("mass_kg or density_kg_m3"), std::string::npos) << e.what();
  }
  // A hand-made folder without colours gets the procedural texture and a mass from the density.
  test::write_text(d / "f" / "object.json", R"({"name": "f", "mesh": "mesh.ply", "density_kg_m3": 1000})");
  write_ply(test::cube_mesh(0.05), d / "f" / "mesh.ply");
  const Object f = load_object(d / "f");
  EXPECT_TRUE(f.mesh.has_colors());
  EXPECT_NEAR(f.mass_kg, 0.125, 1e-6);
  fs::remove_all(d);
}

TEST(MeshCheck, CountsWhatIsWrong) {
  EXPECT_TRUE(check_mesh(test::cube_mesh()).ok());
  EXPECT_NEAR(check_mesh(test::cube_mesh(2)).volume_m3, 8.0, 1e-12);
  EXPECT_NEAR(mesh_volume(test::cube_mesh(2)), 8.0, 1e-12);
  EXPECT_NEAR(mesh_area(test::cube_mesh(2)), 24.0, 1e-12);
  const MeshReport open = check_mesh(test::open_box_mesh());
  EXPECT_EQ(open.boundary_edges, 4);
  EXPECT_FALSE(open.ok());
  const MeshReport flipped = check_mesh(test::flipped_cube_mesh());
  EXPECT_TRUE(flipped.inward_only());
  EXPECT_NE(flipped.problem().find("inward"), std::string::npos);
  // One face reversed: inconsistent orientation.
  TriangleMesh one = test::cube_mesh();
  std::swap(one.faces(3, 1), one.faces(3, 2));
  const MeshReport inc = check_mesh(one);
  EXPECT_EQ(inc.inconsistent_edges, 3);
  EXPECT_NE(inc.problem().find("inconsistent"), std::string::npos);
  // orient_outward repairs both.
  TriangleMesh f = test::flipped_cube_mesh();
  EXPECT_EQ(orient_outward(f), 12);
  EXPECT_TRUE(check_mesh(f).ok());
  EXPECT_EQ(orient_outward(one), 1);
  EXPECT_TRUE(check_mesh(one).ok());
  // A fin: a 13th triangle on an existing edge makes it non-manifold.
  TriangleMesh fin = test::cube_mesh();
  fin.vertices.conservativeResize(9, 3);
  fin.vertices.row(8) << 0.5, -1, 0;
  fin.faces.conservativeResize(13, 3);
  fin.faces.row(12) << 0, 1, 8;
  const MeshReport nm = check_mesh(fin);
  EXPECT_EQ(nm.non_manifold_edges, 1);
  EXPECT_NE(nm.problem().find("non-manifold"), std::string::npos);
  // Two cubes sharing only a corner vertex: non-manifold vertex.
  TriangleMesh two = test::cube_mesh();
  TriangleMesh b = test::cube_mesh();
  b.vertices.rowwise() += Eigen::RowVector3d(1, 1, 1);
  two.vertices.conservativeResize(15, 3);
  two.vertices.bottomRows(7) = b.vertices.bottomRows(7);  // b's vertex 0 is a's vertex 7
  two.faces.conservativeResize(24, 3);
  for (int f2 = 0; f2 < 12; ++f2)
    for (int k = 0; k < 3; ++k) two.faces(12 + f2, k) = b.faces(f2, k) == 0 ? 7 : b.faces(f2, k) + 7;
  EXPECT_EQ(check_mesh(two).non_manifold_vertices, 1);
  EXPECT_FALSE(check_mesh(two).ok());
  TriangleMesh empty;
  EXPECT_EQ(check_mesh(empty).problem(), "no triangles");
}

}  // namespace
}  // namespace pong::datasets
