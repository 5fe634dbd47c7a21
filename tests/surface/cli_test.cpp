// End to end through the `pong` binary: a density grid in a run folder -> surface extract (automatic
// level, reported) -> query -> decompose; bad inputs give one-line errors and no output folder.
#include <gtest/gtest.h>

#include "datasets/mesh_io.h"
#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <utility>
#include <vector>

#include "datasets/core/json_io.h"
#include "reconstruct/grid_io.h"
#include "surface_fixtures.h"

using namespace pong;
using namespace pong::surface::testing;
namespace fs = std::filesystem;

namespace {
struct CmdResult {
  int code;
  std::string out;
};
CmdResult run_pong(const std::string& args) {
  const std::string cmd = std::string(PONG_BINARY) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  const int st = pclose(p);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}
int lines(const std::string& s) { return int(std::count(s.begin(), s.end(), '\n')); }
}  // namespace

TEST(SurfaceCli, ExtractQueryDecompose) {
  const fs::path dir = temp_dir("cli");
  reconstruct::GridFile gf;
  gf.grid = density_grid([](const Eigen::Vector3d& x) { return sphere_sdf(x, 0.05); }, 0.08, 48);
  reconstruct::write_grid(dir / "run" / "reconstruct", gf);
  const fs::path out = dir / "run" / "surface";

  CmdResult r = run_pong("surface extract " + (dir / "run" / "reconstruct").string() + " --out " + out.string() + " --faces 400");
  ASSERT_EQ(r.code, 0) << r.out;
  const JsonReader j = JsonReader::from_file(out / "surface.json");
  EXPECT_EQ(j.at("level").at("method").string(), "gradient");  // no capture in this run folder
  EXPECT_EQ(j.at("field").string(), "raw");                    // the defaults, recorded
  EXPECT_EQ(j.at("void_radius_voxels").integer(), 0);
  EXPECT_TRUE(j.at("cavity_fill").at("enabled").boolean());        // on, but no table here: nothing enclosed
  EXPECT_EQ(j.at("cavity_fill").at("filled_points").integer(), 0);
  EXPECT_EQ(j.at("mesh").at("smoothing").at("method").string(), "windowed_sinc");
  EXPECT_EQ(j.at("mesh").at("smoothing").at("iterations").integer(), 10);
  EXPECT_EQ(j.at("support_plane").at("source").string(), "none");  // no capture: no table
  EXPECT_GT(j.at("level").at("value").number(), 0);
  EXPECT_TRUE(j.at("mesh").at("watertight").boolean());
  EXPECT_TRUE(fs::exists(out / "mesh.ply"));
  EXPECT_TRUE(fs::exists(out / "curvature.ply"));

  r = run_pong("surface query " + out.string() + " 0.05 0 0");
  ASSERT_EQ(r.code, 0) << r.out;
  const JsonReader q = JsonReader::from_string(r.out, "query output");
  EXPECT_NEAR(q.at("value").number(), 0, 1e-3);
  EXPECT_NEAR(q.at("kappa1").number(), 20, 2.0);  // 48 cells: measured 7% (density_surface.h)
  EXPECT_NEAR(q.at("normal").vector(3)[0], 1, 1e-3);

  r = run_pong("surface decompose " + out.string() + " --out " + (out / "hulls").string() + " --pieces 4");
  ASSERT_EQ(r.code, 0) << r.out;
  const JsonReader d = JsonReader::from_file(out / "hulls" / "decomposition.json");
  EXPECT_GE(d.at("pieces").integer(), 1);
  EXPECT_TRUE(fs::exists(out / "hulls" / "hull_00.obj"));

  // The mesh against itself (a file) is exact; against the builtin sphere (same radius, but resting
  // on the table: its centre 5 cm higher) it is about 5 cm off.
  r = run_pong("surface compare " + out.string() + " --reference " + (out / "mesh.ply").string() +
               " --samples 2000 --out " + (dir / "self.json").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_LT(JsonReader::from_file(dir / "self.json").at("chamfer_m").number(), 1e-9);
  r = run_pong("surface compare " + out.string() + " --reference sphere --samples 2000");
  ASSERT_EQ(r.code, 0) << r.out;
  const JsonReader cmp = JsonReader::from_string(r.out, "compare output");
  EXPECT_GT(cmp.at("chamfer_m").number(), 0.02);
  EXPECT_LT(cmp.at("chamfer_m").number(), 0.05);
  EXPECT_EQ(cmp.at("f_scores").items().size(), 2u);
  fs::remove_all(dir);
}

TEST(SurfaceCli, BadInputsFailWithOneLineAndNoOutput) {
  const fs::path dir = temp_dir("cli_bad");
  reconstruct::GridFile gf;
  gf.grid = density_grid([](const Eigen::Vector3d& x) { return sphere_sdf(x, 0.05); }, 0.08, 16);
  reconstruct::write_grid(dir / "grid", gf);
  // A level with no surface.
  CmdResult r = run_pong("surface extract " + (dir / "grid").string() + " --out " + (dir / "s1").string() + " --level 1e6");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("no surface at density level"), std::string::npos) << r.out;
  EXPECT_EQ(lines(r.out), 1) << r.out;
  EXPECT_FALSE(fs::exists(dir / "s1"));
  // An empty grid: no level crossing.
  reconstruct::GridFile empty;
  empty.grid = reconstruct::Grid::covering(Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-0.1), Eigen::Vector3d::Constant(0.1)), 8, 1.0, -5.0f);
  reconstruct::write_grid(dir / "empty", empty);
  r = run_pong("surface extract " + (dir / "empty").string() + " --out " + (dir / "s2").string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("no level crossing"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir / "s2"));
  // An unknown density field and a void radius below -1: refused by the parser before any work
  // (CLI11's own exit codes).
  r = run_pong("surface extract " + (dir / "grid").string() + " --out " + (dir / "s3").string() + " --field log");
  EXPECT_NE(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("--field"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir / "s3"));
  r = run_pong("surface extract " + (dir / "grid").string() + " --out " + (dir / "s4").string() + " --void-radius=-2");
  EXPECT_NE(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("--void-radius"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir / "s4"));
  // Bad mesh smoothing / support options: one line naming the flag, no output.
  const std::vector<std::pair<std::string, std::string>> bad_options = {
      {"--smooth taubin", "--smooth"},
      {"--smooth-passband 0", "--smooth-passband"},
      {"--smooth bilateral_normal --smooth-sigma-r 0", "--smooth-sigma-r"},
      {"--smooth-iterations 0", "--smooth-iterations"},
      {"--support-plane table", "--support-plane"},
      {"--support-fill=-1", "--support-fill"},
      {"--cavity-guide -1", "--cavity-guide"},
      {"--cavity-guide 2.5 --cavity-margin 40", "--cavity-margin"},
      {"--cavity-table-margin=-3", "--cavity-table-margin"}};
  for (const auto& [bad, flag] : bad_options) {
    r = run_pong("surface extract " + (dir / "grid").string() + " --out " + (dir / "s5").string() + " " + bad);
    EXPECT_EQ(r.code, 2) << bad << ": " << r.out;
    EXPECT_NE(r.out.find(flag), std::string::npos) << r.out;
    EXPECT_EQ(lines(r.out), 1) << r.out;
    EXPECT_FALSE(fs::exists(dir / "s5"));
  }
  // N = 0 pieces.
  r = run_pong("surface decompose sphere --out " + (dir / "h").string() + " --pieces 0");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--pieces"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir / "h"));
  r = run_pong("surface decompose sphere --out " + (dir / "h").string() + " --proxy-faces -5");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--proxy-faces"), std::string::npos) << r.out;
  EXPECT_EQ(lines(r.out), 1) << r.out;
  EXPECT_FALSE(fs::exists(dir / "h"));
  // compare: a missing mesh, an unknown reference, no samples.
  r = run_pong("surface compare " + (dir / "nomesh.ply").string() + " --reference sphere");
  EXPECT_EQ(r.code, 3) << r.out;  // IoError: the file is not there
  EXPECT_NE(r.out.find("nomesh.ply"), std::string::npos) << r.out;
  EXPECT_EQ(lines(r.out), 1) << r.out;
  TriangleMesh tet;
  tet.vertices.resize(4, 3);
  tet.vertices << 0, 0, 0, 0.01, 0, 0, 0, 0.01, 0, 0, 0, 0.01;
  tet.faces.resize(4, 3);
  tet.faces << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
  datasets::write_ply(tet, dir / "tet.ply");
  r = run_pong("surface compare " + (dir / "tet.ply").string() + " --reference no_such_object");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("no_such_object"), std::string::npos) << r.out;
  EXPECT_EQ(lines(r.out), 1) << r.out;
  r = run_pong("surface compare " + (dir / "tet.ply").string() + " --reference " + (dir / "tet.ply").string() + " --samples 0");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("samples"), std::string::npos) << r.out;
  EXPECT_EQ(lines(r.out), 1) << r.out;
  fs::remove_all(dir);
}
