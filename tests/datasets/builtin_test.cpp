// Every builtin object at its default resolution: watertight, outward, in the object frame, of a
// realistic size and mass, 100k-300k triangles, textured. Plus determinism, decimation, bad options.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <map>
#include <set>

#include "datasets/builtin.h"
#include "datasets/core/error.h"
#include "datasets/mesh_check.h"
#include "datasets/object.h"

namespace pong::datasets {
namespace {

// Mean absolute luminance difference across mesh edges: high when the texture varies on the scale of
// a few vertices (a few millimetres), zero for a flat colour.
double edge_contrast(const TriangleMesh& m) {
  auto lum = [&](int v) { return 0.2126 * m.colors(v, 0) + 0.7152 * m.colors(v, 1) + 0.0722 * m.colors(v, 2); };
  double s = 0;
  for (Eigen::Index f = 0; f < m.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) s += std::abs(lum(m.faces(f, k)) - lum(m.faces(f, (k + 1) % 3)));
  return s / (3.0 * m.num_faces());
}

// Standard deviation of each channel over the vertices, summed.
double colour_spread(const TriangleMesh& m) {
  const Eigen::RowVector3f mean = m.colors.colwise().mean();
  return std::sqrt((m.colors.rowwise() - mean).array().square().colwise().sum().sum() / m.colors.rows());
}

// Distinct coarse colours covering at least 0.3% of the vertices each (4 levels per channel).
int colour_classes(const TriangleMesh& m) {
  std::map<int, int> bins;
  for (Eigen::Index i = 0; i < m.colors.rows(); ++i) {
    int key = 0;
    for (int c = 0; c < 3; ++c) key = key * 4 + std::min(3, static_cast<int>(std::sqrt(m.colors(i, c)) * 4));
    ++bins[key];
  }
  int n = 0;
  for (auto [k, c] : bins) n += c > 0.003 * m.colors.rows();
  return n;
}

struct Expect {
  double mass_lo, mass_hi;  // kg
  int min_colour_classes;
};

const std::map<std::string, Expect>& expectations() {
  static const std::map<std::string, Expect> e = {
      {"camera", {0.35, 0.7, 4}},      {"teacup", {0.1, 0.3, 3}},        {"rubiks_cube", {0.07, 0.12, 6}},
      {"tape_dispenser", {0.4, 0.9, 3}}, {"teddy_bear", {0.05, 0.2, 2}}, {"sphere", {0.5, 0.55, 1}},
      {"box", {0.18, 0.2, 1}},         {"rounded_box", {0.17, 0.2, 1}},  {"cylinder", {0.2, 0.25, 1}}};
  return e;
}

class BuiltinAtDefault : public ::testing::TestWithParam<std::string> {};

TEST_P(BuiltinAtDefault, IsWatertightRealisticAndTextured) {
  const std::string name = GetParam();
  const Object o = make_builtin_object(name);
  EXPECT_EQ(o.name, name);
  const MeshReport r = check_mesh(o.mesh);
  EXPECT_TRUE(r.ok()) << name << ": " << r.problem();
  EXPECT_TRUE(r.closed);
  EXPECT_TRUE(r.outward);
  EXPECT_GT(r.volume_m3, 0);
  EXPECT_GE(o.mesh.num_faces(), 100000) << name;
  EXPECT_LE(o.mesh.num_faces(), 300000) << name;
  // Object frame: resting on z = 0, centred in x and y.
  const Eigen::Vector3d lo = o.mesh.bbox_min(), hi = o.mesh.bbox_max(), size = hi - lo;
  EXPECT_EQ(lo.z(), 0.0);
  EXPECT_NEAR(lo.x() + hi.x(), 0.0, 1e-6);
  EXPECT_NEAR(lo.y() + hi.y(), 0.0, 1e-6);
  if (!is_test_shape(name)) {
    EXPECT_GE(size.maxCoeff(), 0.05) << name;
    EXPECT_LE(size.maxCoeff(), 0.1505) << name;
    EXPECT_GE(size.minCoeff(), 0.04) << name;
  }
  const Expect& e = expectations().at(name);
  EXPECT_GE(o.mass_kg, e.mass_lo) << name;
  EXPECT_LE(o.mass_kg, e.mass_hi) << name;
  EXPECT_NEAR(o.mass_kg, o.density_kg_m3 * r.volume_m3, 1e-9);
  // Texture: colours set, varying at the millimetre scale, parts in different colours.
  ASSERT_TRUE(o.mesh.has_colors());
  EXPECT_GE(o.mesh.colors.minCoeff(), 0.0f);
  EXPECT_LE(o.mesh.colors.maxCoeff(), 1.0f);
  EXPECT_GT(edge_contrast(o.mesh), 0.002) << name;
  EXPECT_GT(colour_spread(o.mesh), 0.02) << name;
  EXPECT_GE(colour_classes(o.mesh), e.min_colour_classes) << name;
  // Provenance records how it was made.
  EXPECT_EQ(o.provenance.at("source"), "procedural");
  EXPECT_TRUE(o.provenance.at("texture").contains("feature_size_m"));
  EXPECT_GT(o.provenance.at("voxel_size_m").get<double>(), 0.0);
  RecordProperty("triangles", std::to_string(o.mesh.num_faces()));
}

INSTANTIATE_TEST_SUITE_P(AllBuiltins, BuiltinAtDefault, ::testing::ValuesIn(builtin_object_names()),
                         [](const auto& info) { return info.param; });

TEST(Builtin, SameMeshTwice) {
  BuiltinOptions bo;
  bo.resolution = 48;
  for (const std::string name : {"teacup", "teddy_bear"}) {
    const Object a = make_builtin_object(name, bo), b = make_builtin_object(name, bo);
    EXPECT_TRUE(a.mesh.vertices == b.mesh.vertices) << name;
    EXPECT_TRUE(a.mesh.faces == b.mesh.faces) << name;
    EXPECT_TRUE(a.mesh.colors == b.mesh.colors) << name;
    EXPECT_EQ(a.mass_kg, b.mass_kg);
  }
}

TEST(Builtin, SameMeshWithOneThread) {
  BuiltinOptions bo;
  bo.resolution = 48;
  const Object a = make_builtin_object("camera", bo);
  Object b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    b = make_builtin_object("camera", bo);
  }
  EXPECT_TRUE(a.mesh.vertices == b.mesh.vertices);
  EXPECT_TRUE(a.mesh.faces == b.mesh.faces);
  EXPECT_TRUE(a.mesh.colors == b.mesh.colors);
}

TEST(Builtin, ResolutionControlsTriangleCount) {
  BuiltinOptions coarse, fine;
  coarse.resolution = 32;
  fine.resolution = 64;
  const auto nc = make_builtin_object("sphere", coarse).mesh.num_faces();
  const auto nf = make_builtin_object("sphere", fine).mesh.num_faces();
  EXPECT_NEAR(double(nf) / nc, 4.0, 0.6);
}

TEST(Builtin, DecimationKeepsWatertightness) {
  BuiltinOptions bo;
  bo.resolution = 96;
  bo.target_faces = 5000;
  for (const std::string name : {"sphere", "camera"}) {
    const Object o = make_builtin_object(name, bo);
    EXPECT_TRUE(check_mesh(o.mesh).ok()) << name << ": " << check_mesh(o.mesh).problem();
    EXPECT_NEAR(double(o.mesh.num_faces()), 5000.0, 600.0) << name;
    EXPECT_TRUE(o.mesh.has_colors());
  }
}

TEST(Builtin, BadNamesAndOptions) {
  try {
    make_builtin_object("teapot");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("teapot"), std::string::npos);
    for (const auto& n : builtin_object_names()) EXPECT_NE(m.find(n), std::string::npos) << m;
  }
  BuiltinOptions bo;
  bo.resolution = 4;
  EXPECT_THROW(make_builtin_object("sphere", bo), InputError);
  bo.resolution = 32;
  bo.target_faces = -3;
  EXPECT_THROW(make_builtin_object("sphere", bo), InputError);
  EXPECT_EQ(builtin_object_names().size(), 9u);
  for (const auto& n : builtin_object_names()) EXPECT_FALSE(builtin_object_description(n).empty());
}

}  // namespace
}  // namespace pong::datasets
