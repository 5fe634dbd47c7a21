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

#include "capture/image.h"
#include "capture/plan.h"
#include "capture/transforms.h"
#include "datasets/core/json_io.h"
#include "datasets/object.h"
#include "reconstruct/grid_io.h"
#include "surface/extract.h"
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

// `surface compare --capture`: the builtin sphere against its own mesh, seen by 8 views of a rendered
// capture from 20-50 deg above the table: the cap that faces away from every camera is unseen; the
// split's areas add up; bad flags and a folder without transforms.json are refused in one line.
TEST(SurfaceCli, CompareSplitsTheFiguresIntoTheSurfaceTheCaptureSees) {
  const fs::path dir = temp_dir("seen");
  CmdResult r = run_pong("capture render sphere -q --out " + (dir / "cap").string() +
                         " --views 8 --size 48x48 --elevations 20,50 --seed 0");
  ASSERT_EQ(r.code, 0) << r.out;
  datasets::write_ply(datasets::resolve_object("sphere").mesh, dir / "sphere.ply");
  r = run_pong("surface compare " + (dir / "sphere.ply").string() + " --reference sphere --samples 4000 --capture " +
               (dir / "cap").string() + " --out " + (dir / "c.json").string());
  ASSERT_EQ(r.code, 0) << r.out;
  const JsonReader c = JsonReader::from_file(dir / "c.json");
  const double seen = c.at("seen").at("reference_area_fraction").number();
  // A view 20 deg up sees (from afar) down to 70 deg below the equator on its side: the cap below that
  // is (1 - sin 70 deg) / 2 = 3% of the area; nearer views and 8 azimuths see less (measured 93%).
  EXPECT_GT(seen, 0.85);
  EXPECT_LT(seen, 0.97);
  EXPECT_LT(c.at("seen").at("chamfer_pct_diagonal").number(), 1e-9);  // the mesh against itself
  EXPECT_EQ(c.at("visibility").at("views").integer(), 8);
  EXPECT_EQ(c.at("visibility").at("table_z_m").number(), 0.0);  // the capture's table (synthetic.json)
  r = run_pong("surface compare " + (dir / "sphere.ply").string() + " --reference sphere --capture " + (dir / "nothing").string());
  EXPECT_NE(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("nothing"), std::string::npos) << r.out;
  EXPECT_EQ(lines(r.out), 1) << r.out;
  // Bad flags: named, one line, no output file.
  const std::string cap = " --capture " + (dir / "cap").string();
  for (const auto& [flags, named] : std::vector<std::pair<std::string, std::string>>{
           {cap + " --seen-views 0", "--seen-views"},
           {cap + " --seen-views 9", "--seen-views"},  // only 8 views
           {cap + " --seen-tolerance -0.001", "--seen-tolerance"},
           {" --seen-views 2", "--capture"},  // the split needs the capture
           {" --seen-tolerance 0.002", "--capture"}}) {
    r = run_pong("surface compare " + (dir / "sphere.ply").string() + " --reference sphere" + flags + " --out " +
                 (dir / "bad.json").string());
    EXPECT_EQ(r.code, 2) << flags << ": " << r.out;
    EXPECT_NE(r.out.find(named), std::string::npos) << flags << ": " << r.out;
    EXPECT_EQ(lines(r.out), 1) << r.out;
    EXPECT_FALSE(fs::exists(dir / "bad.json"));
  }
  fs::remove_all(dir);
}

TEST(SurfaceCli, TheUnseenFillClosesAHollowShellAndTheGraspStagesLoadSeesItToo) {
  // A fit-like hollow ball (solid between r = 28 and 40 mm, empty inside) open at its bottom (cut
  // at z = -25 mm), so the enclosed-void filling does not close it, in a run folder with a capture
  // of 8 masked views from above beside it (no ray can enter the opening): --unseen-fill on fills
  // the inside, records the cameras, and `surface query` (load_surface, as the grasp stage loads a
  // surface) rebuilds the filled field without the capture.
  const fs::path dir = temp_dir("unseen");
  const auto bowl = [](const Eigen::Vector3d& x) { return std::max(std::abs(x.norm() - 0.034) - 0.006, -(x.z() + 0.025)); };
  reconstruct::GridFile gf;
  gf.grid = density_grid(bowl, 0.06, 48);
  reconstruct::write_grid(dir / "run" / "reconstruct", gf);
  capture::Capture cap;
  cap.root = dir / "run" / "capture";
  fs::create_directories(cap.root);
  capture::Intrinsics in;
  in.width = in.height = 64, in.fx = in.fy = 90, in.cx = in.cy = 32;
  for (int i = 0; i < 8; ++i) {
    const double az = 2 * M_PI * i / 8, el = (i % 2 ? 50 : 20) * M_PI / 180;
    capture::Frame f;
    f.intrinsics = in;
    f.c2w_gl = capture::look_at(0.3 * Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)),
                                Eigen::Vector3d::Zero());
    f.file_path = "images/frame_" + std::to_string(i) + ".png";
    f.image_path = cap.root / f.file_path;
    f.mask_path = cap.root / ("masks/frame_" + std::to_string(i) + ".png");
    capture::ImageU8 img(64, 64, 3, 128), mask(64, 64, 1, 0);
    const Eigen::Matrix4d cv = f.c2w_cv();
    const Eigen::Vector3d eye = cv.block<3, 1>(0, 3);
    for (int v = 0; v < 64; ++v)
      for (int u = 0; u < 64; ++u) {
        const Eigen::Vector3d ray = (cv.block<3, 3>(0, 0) * Eigen::Vector3d((u + 0.5 - 32) / 90, (v + 0.5 - 32) / 90, 1)).normalized();
        for (double t = 0.2; t < 0.4 && !mask.at(u, v); t += 5e-4) mask.at(u, v) = bowl(eye + t * ray) < 0 ? 255 : 0;
      }
    fs::create_directories(f.image_path.parent_path());
    fs::create_directories(f.mask_path->parent_path());
    capture::write_image_atomic(f.image_path, img);
    capture::write_image_atomic(*f.mask_path, mask);
    cap.frames.push_back(f);
  }
  capture::write_capture(cap, cap.root / "transforms.json");
  const std::string grid = (dir / "run" / "reconstruct").string();
  for (const std::string mode : {"off", "on"}) {
    const fs::path out = dir / "run" / ("surface_" + mode);
    // A table 25 mm under the opening: the fill runs only with a support plane, and this one is far
    // enough below that the cavity filling's table slab does not close the hollow by itself. Stride 3:
    // the replay must use the recorded one.
    CmdResult r = run_pong("surface extract " + grid + " --out " + out.string() + " --support-plane -0.05 --smooth none" +
                           (mode == "on" ? " --unseen-depth-stride 3" : "") + " --unseen-fill " + mode);
    ASSERT_EQ(r.code, 0) << r.out;
    const JsonReader j = JsonReader::from_file(out / "surface.json");
    EXPECT_EQ(j.at("level").at("method").string(), "silhouettes");
    r = run_pong("surface query " + out.string() + " 0 0 0");  // the ball's centre, inside the hollow
    ASSERT_EQ(r.code, 0) << r.out;
    const double centre = JsonReader::from_string(r.out, "query").at("value").number();
    if (mode == "off") {
      EXPECT_FALSE(j.has("unseen_fill"));
      EXPECT_GT(centre, 0) << "the hollow is outside without the fill";
    } else {
      EXPECT_GT(j.at("unseen_fill").at("filled_points").integer(), 1000);
      EXPECT_EQ(j.at("unseen_fill").at("cameras").items().size(), 8u);
      EXPECT_LT(centre, 0) << "replayed by load_surface: the centre is inside";
      EXPECT_EQ(j.at("unseen_fill").at("depth_stride").integer(), 3);
      // The mesh (not smoothed: its vertices are on the extraction's level set) lies on the replayed
      // surface too: the grasp stage sees the field the mesh was made from.
      const auto s = surface::load_surface(out.string(), {}, nullptr);
      const TriangleMesh mesh = datasets::read_mesh(out / "mesh.ply");
      double worst = 0;
      for (Eigen::Index v = 0; v < mesh.num_vertices(); v += 7)
        worst = std::max(worst, std::abs(s->point(mesh.vertices.row(v).transpose()).value));
      EXPECT_LT(worst, 2e-4) << "m";
    }
  }
  // Bad values are refused by the parser with the flag named, before any work.
  for (const std::string bad : {"--unseen-fill maybe", "--unseen-depth-stride 0", "--unseen-depth-stride 3 --unseen-fill off"}) {
    const CmdResult r = run_pong("surface extract " + grid + " --out " + (dir / "bad").string() + " " + bad);
    EXPECT_NE(r.code, 0) << bad;
    EXPECT_NE(r.out.find(bad.substr(0, bad.find(' '))), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(dir / "bad"));
  }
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
